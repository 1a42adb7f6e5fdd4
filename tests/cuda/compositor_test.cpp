// The CUDA compositor kernel against the CPU launcher on random sources, LOD maps and
// settings: identical colour, source map, source-colour view and counts (outputs are
// poisoned before the kernel runs, so unwritten pixels fail).
#include "cuda/compositor/compositor.cuh"

#include <random>

#include <gtest/gtest.h>

#include "tests/cuda/gpu_test_support.h"

namespace lfc {
namespace {

TEST(CudaCompositor, MatchesCpuOnRandomFrames) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(42);
  for (int trial = 0; trial < 12; ++trial) {
    const int w = 1 + int(rng() % 700), h = 1 + int(rng() % 300);
    ImageRGBA8 full = test::structured_rgba(w, h, rng()), lf = test::structured_rgba(w, h, rng()),
               prev = test::structured_rgba(w, h, rng());
    ImageGray8 lod(w, h), spread(w, h);
    for (auto& v : lod.pixels) v = std::uint8_t(rng() % 3);
    for (auto& v : spread.pixels) v = std::uint8_t(rng() % 24);  // across the blend's ramp
    CompositorFrame f;
    f.full_volume = (trial % 3 == 0) ? nullptr : &full;
    f.full_volume_valid = trial % 2 == 0;
    f.light_field = (trial % 5 == 4) ? nullptr : &lf;
    f.light_field_lod = f.light_field ? &lod : nullptr;
    f.preview = (trial % 4 == 3) ? nullptr : &prev;
    f.lods = make_source_lods(double(1 << (rng() % 5)), double(1 << (rng() % 4)));
    f.light_field_spread = f.light_field && trial % 3 != 1 ? &spread : nullptr;
    ImageRGBA8 c_cpu, c_gpu, v_cpu, v_gpu;
    ImageGray8 s_cpu, s_gpu;
    const CompositorCounts n_cpu = composite_cpu(f, w, h, c_cpu, s_cpu, &v_cpu);
    const CompositorCounts n_gpu = cuda::composite(f, w, h, c_gpu, s_gpu, &v_gpu);
    ASSERT_EQ(c_gpu.pixels, c_cpu.pixels) << "trial " << trial;
    ASSERT_EQ(s_gpu.pixels, s_cpu.pixels) << "trial " << trial;
    ASSERT_EQ(v_gpu.pixels, v_cpu.pixels) << "trial " << trial;
    EXPECT_EQ(n_gpu.pixels, n_cpu.pixels) << "trial " << trial;
    EXPECT_EQ(n_gpu.total(), std::uint64_t(w) * h);
  }
}

}  // namespace
}  // namespace lfc
