// The engine's CUDA backend against its CPU backend: the same session (analytic scene,
// model clock, pages rendered at idle time, the full frame at rest) gives the same frames,
// pixel for pixel, and the same sources and reports.
#include <gtest/gtest.h>

#include "tests/cuda/gpu_test_support.h"
#include "tests/engine/analytic_renderer.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/session.h"

namespace lfc::testing {
namespace {

struct Frames {
  std::vector<ImageRGBA8> colour;
  std::vector<ImageGray8> sources;
  std::vector<double> missing;
  std::vector<std::uint32_t> loaded;
};

// slabs > 1: each camera imaged as that many depth slabs, each with its depth layers.
Frames run(const std::string& backend, double aperture, std::uint32_t slabs = 1) {
  const LightField whole = cube_light_field(Parameterization::Spherical, 64, 0.5, 16);
  const LightField lf = slabs > 1 ? whole.with_slabs(slabs) : whole;
  const DiscScene scene = engine_test_scene(lf);
  AnalyticRenderer renderer(lf, scene);
  renderer.depth = slabs > 1;
  engine::EngineSettings s = engine_test_settings(96, 64, backend);
  s.cache_bytes = 300ull * 16 * 16 * 4;  // small: evictions happen
  s.upload_budget = Budget::pages(24);
  engine::Engine e(lf, renderer, s);
  EXPECT_EQ(e.backend().name(), backend);
  EXPECT_EQ(e.light_field().slab_count(), lf.slab_count());
  Trace trace = engine::default_session_trace(45, 25.0, 0.4);
  for (TraceFrame& f : trace.frames) f.view.aperture = aperture;
  engine::ModelClock clock(256.0, 0.0);
  Frames out;
  for (std::size_t i = 0; i < trace.frames.size(); ++i) {
    const engine::FrameResult& r = e.frame(trace.frames[i].view, trace.frames[i].time_s);
    out.colour.push_back(e.composed().colour);
    out.sources.push_back(e.composed().sources);
    out.missing.push_back(r.missing_fraction);
    out.loaded.push_back(r.cache.loaded);
    const bool rest = i + 1 < trace.frames.size() &&
                      same_view(trace.frames[i + 1].view, trace.frames[i].view);
    e.idle(clock, clock.now_ms() + 20.0, rest);
  }
  return out;
}

// The same loads, missing contributions, sources and colours, frame by frame: the exact
// kernel computes the host's floats, so colours agree to the last bit.
void expect_same_frames(std::uint32_t slabs) {
  for (double aperture : {0.0, 1.5}) {
    const Frames cpu = run("cpu", aperture, slabs), gpu = run("cuda", aperture, slabs);
    ASSERT_EQ(cpu.colour.size(), gpu.colour.size());
    for (std::size_t i = 0; i < cpu.colour.size(); ++i) {
      const std::string what = "frame " + std::to_string(i) + " aperture " +
                               std::to_string(aperture) + ", " + std::to_string(slabs) + " slab(s)";
      EXPECT_EQ(cpu.loaded[i], gpu.loaded[i]) << what;
      EXPECT_NEAR(cpu.missing[i], gpu.missing[i], 1e-9) << what;
      EXPECT_EQ(cpu.sources[i].pixels, gpu.sources[i].pixels) << what;
      EXPECT_EQ(cpu.colour[i].pixels, gpu.colour[i].pixels) << what;
    }
  }
}

TEST(EngineBackend, CudaFramesEqualCpuFrames) {
  LFC_REQUIRE_GPU();
  expect_same_frames(1);
}

// Depth slabs with their depth layers: the CUDA backend composites each candidate's slabs
// as the CPU does, frame for frame.
TEST(EngineBackend, CudaFramesEqualCpuFramesWithDepthSlabs) {
  LFC_REQUIRE_GPU();
  expect_same_frames(2);
}

}  // namespace
}  // namespace lfc::testing
