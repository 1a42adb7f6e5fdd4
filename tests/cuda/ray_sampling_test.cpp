// The CUDA light-field render against the CPU reference (core/lightfield/ray_sampling_cpu)
// on random camera parameters, viewports, apertures and residency patterns, for both
// parameterizations, with and without a fallback light field: Exact colours bit-identical,
// per-pixel and frame missing contribution within 1e-5, identical LOD and identical page
// sets. The tile candidate lists built on the device equal the host's,
// and renders through them are bit-identical to the CPU's. Outputs are poisoned before
// each render. Then the whole pipeline: the device page cache driven by the cache state
// machine with the real page test, renders waiting on its events, against the CPU backend
// frame by frame.
#include "cuda/lightfield/ray_sampling.cuh"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "cuda/cache/page_cache.cuh"
#include "tests/core/lf_test_scene.h"
#include "tests/cuda/gpu_test_support.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc {
namespace {

using testing::RenderedLightField;

LightField spherical_lf(std::uint32_t n, double texel, std::uint32_t page) {
  LightFieldSpec spec;
  spec.camera_count = n;
  spec.texel_size = texel;
  spec.page_size = page;
  spec.surface_distance = 3.0;
  return build_light_field(testing::cube_grid(33), spec);
}

LightField two_plane_lf(std::uint32_t n, double texel, std::uint32_t page) {
  LightFieldSpec spec;
  spec.parameterization = Parameterization::TwoPlane;
  spec.camera_count = n;
  spec.texel_size = texel;
  spec.page_size = page;
  spec.surface_distance = 3.0;
  spec.plane_extent = 0.8;
  VolumeGrid g;
  g.nx = g.ny = 33;
  g.nz = 9;
  return build_light_field(g, spec);
}

testing::SpheresScene balls_around(const LightField& lf) {
  testing::SpheresScene scene;
  const glm::dvec3 c = lf.bounds().center();
  scene.balls = {{c, 8.0, {0.9, 0.3, 0.2}},
                 {c + glm::dvec3(9, 4, 3), 4.0, {0.2, 0.8, 0.3}},
                 {c + glm::dvec3(-6, -7, 1), 5.0, {0.3, 0.4, 0.9}}};
  return scene;
}

RenderedLightField rendered(LightField lf) {
  RenderedLightField r{std::move(lf), {}, {}, {}};
  testing::render_all(r, balls_around(r.lf));
  return r;
}

struct Diff {
  int colour = 0;         // largest channel difference
  double missing = 0.0;   // largest per-pixel difference
  std::size_t lod = 0;    // pixels with another LOD
  std::size_t spread = 0;  // pixels with another spread code
  std::size_t exact = 0;  // pixels identical in colour
  std::size_t pixels = 0;
};

Diff compare(const LightFieldFrame& cpu, const LightFieldFrame& gpu) {
  Diff d;
  d.pixels = cpu.lod.pixels.size();
  for (std::size_t i = 0; i < d.pixels; ++i) {
    bool same = true;
    for (int c = 0; c < 4; ++c) {
      const int e = std::abs(int(cpu.colour.pixels[4 * i + c]) - int(gpu.colour.pixels[4 * i + c]));
      d.colour = std::max(d.colour, e);
      same = same && e == 0;
    }
    d.exact += same;
    const float m = gpu.missing.pixels[i];
    d.missing = std::max(d.missing, std::isfinite(m) ? double(std::fabs(m - cpu.missing.pixels[i]))
                                                     : 1e30);  // NaN: the poison survived
    d.lod += cpu.lod.pixels[i] != gpu.lod.pixels[i];
    d.spread += cpu.spread.pixels[i] != gpu.spread.pixels[i];
  }
  return d;
}

// The kernel computes the per-pixel float weights bit for bit as the host does; only the
// order of the double sums differs, hence the relative 1e-9 on the frame's weight sum.
void expect_close(const LightFieldFrame& cpu, const LightFieldFrame& gpu, const std::string& what) {
  const double weight_rel = 1e-9;
  const Diff d = compare(cpu, gpu);
  EXPECT_LE(d.colour, 1) << what;
  EXPECT_LE(d.missing, 1e-5) << what;
  EXPECT_EQ(d.lod, 0u) << what;
  EXPECT_EQ(d.spread, 0u) << what;  // the same floats: the same codes
  EXPECT_EQ(gpu.uncertain_pixels, cpu.uncertain_pixels) << what;
  EXPECT_NEAR(gpu.missing_fraction(), cpu.missing_fraction(), 1e-5) << what;
  EXPECT_NEAR(gpu.weight_required, cpu.weight_required, weight_rel * (1.0 + cpu.weight_required))
      << what;
}

/// Makes each stored page of `table` non-resident with probability 1 - keep.
void drop_residency(std::vector<std::int32_t>& table, double keep, std::mt19937& rng) {
  for (std::int32_t& e : table)
    if (e >= 0 && std::uniform_real_distribution<double>(0, 1)(rng) >= keep) e = kNotResident;
}

/// expect_close, and every pixel's colour exactly the host's floats; adds to the counts.
void expect_bit_identical(const LightFieldFrame& cpu, const LightFieldFrame& gpu,
                          const std::string& what, std::size_t& exact, std::size_t& pixels) {
  expect_close(cpu, gpu, what);
  const Diff d = compare(cpu, gpu);
  EXPECT_EQ(d.exact, d.pixels) << what;
  exact += d.exact;
  pixels += d.pixels;
}

/// A light field's stored pages on the device, and per view a residency drawn as the render
/// tests draw it (every page on even views, a random 10-90 % on odd ones), as host and
/// device page tables.
struct DeviceResidency {
  const RenderedLightField& r;
  cuda::Stream& stream;
  cuda::DeviceBuffer<std::uint8_t> slots;
  cuda::DeviceBuffer<std::int32_t> d_table;
  std::vector<std::int32_t> table;
  double keep = 1.0;

  DeviceResidency(const RenderedLightField& rendered, cuda::Stream& s)
      : r(rendered),
        stream(s),
        slots(rendered.store.slot_data().size(), "slots"),
        d_table(rendered.lf.layout().page_count(), "table") {
    slots.upload(r.store.slot_data().data(), r.store.slot_data().size(), stream);
  }
  void draw(int view, std::mt19937& rng) {
    table = r.store.slots();
    keep = view % 2 ? std::uniform_real_distribution<double>(0.1, 0.9)(rng) : 1.0;
    drop_residency(table, keep, rng);
    d_table.upload(table.data(), table.size(), stream);
  }
  PageTableView host() const {
    return {table.data(), r.store.slot_data().data(), r.lf.page_size()};
  }
  PageTableView device() const { return {d_table.data(), slots.data(), r.lf.page_size()}; }
};

TEST(CudaRaySampling, MatchesCpuOnRandomViewsAperturesAndResidency) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(2024);
  for (int param = 0; param < 2; ++param) {
    const RenderedLightField r =
        rendered(param == 0 ? spherical_lf(60, 0.7, 16) : two_plane_lf(25, 0.6, 16));
    const cuda::DeviceLightField with_fb(r.lf, &r.fallback), without_fb(r.lf, nullptr);
    const std::uint64_t page_bytes = std::uint64_t(r.lf.page_size()) * r.lf.page_size() * 4;
    const std::uint64_t slots = r.store.slot_data().size() / page_bytes;
    std::size_t exact = 0, pixels = 0;
    for (int view = 0; view < 24; ++view) {
      ViewParams v = testing::random_view(rng);
      if (param == 1)
        v.elevation_deg = 40.0 + 50.0 * std::uniform_real_distribution<double>(0, 1)(rng);
      const int w = 17 + int(rng() % 100), h = 9 + int(rng() % 80);
      // Residency: all, none, or a random fraction of the stored pages.
      std::vector<std::int32_t> table = r.store.slots();
      const int mode = view % 3;
      const double keep =
          mode == 0 ? 1.0
                    : (mode == 1 ? 0.0 : std::uniform_real_distribution<double>(0.1, 0.9)(rng));
      drop_residency(table, keep, rng);
      const PageTableView h_table{table.data(), r.store.slot_data().data(), r.lf.page_size()};
      const bool use_fb = view % 4 != 3;
      const RenderParams p = make_render_params(v, r.lf, w, h);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      LightFieldFrame cpu, gpu;
      render_light_field_cpu(r.lf, p, tiles, h_table, use_fb ? r.fallback.view() : FallbackView{},
                             cpu);
      cuda::render_light_field(use_fb ? with_fb : without_fb, p, tiles, h_table, slots, gpu);
      const std::string what = (param ? "two-plane" : "spherical") + std::string(" view ") +
                               std::to_string(view) + " aperture " + std::to_string(v.aperture) +
                               " keep " + std::to_string(keep) + (use_fb ? "" : " no fallback");
      expect_bit_identical(cpu, gpu, what, exact, pixels);
    }
    std::printf("    %s: %zu of %zu pixels bit-identical in colour\n",
                param ? "two-plane" : "spherical", exact, pixels);
  }
}

// Depth-aware sampling is the shared body too: with the fallback's depth layers on the
// device, the same floats as the host, on random views, apertures and residency.
TEST(CudaRaySampling, DepthAwareSamplingMatchesCpuBitForBit) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(4242);
  for (int param = 0; param < 2; ++param) {
    RenderedLightField r =
        rendered(param == 0 ? spherical_lf(60, 0.7, 16) : two_plane_lf(25, 0.6, 16));
    DepthField depth(r.lf, param == 0 ? 4u : 3u);
    testing::render_depth_layers(r.lf, balls_around(r.lf), depth);
    r.fallback.set_depth(std::move(depth));
    const cuda::DeviceLightField dlf(r.lf, &r.fallback);
    ASSERT_TRUE(dlf.has_depth());
    const std::uint64_t page_bytes = std::uint64_t(r.lf.page_size()) * r.lf.page_size() * 4;
    const std::uint64_t slots = r.store.slot_data().size() / page_bytes;
    std::size_t exact = 0, pixels = 0;
    for (int view = 0; view < 16; ++view) {
      ViewParams v = testing::random_view(rng);
      if (param == 1)
        v.elevation_deg = 40.0 + 50.0 * std::uniform_real_distribution<double>(0, 1)(rng);
      const int w = 17 + int(rng() % 100), h = 9 + int(rng() % 80);
      std::vector<std::int32_t> table = r.store.slots();
      const double keep = view % 2 ? std::uniform_real_distribution<double>(0.1, 0.9)(rng) : 1.0;
      drop_residency(table, keep, rng);
      const PageTableView h_table{table.data(), r.store.slot_data().data(), r.lf.page_size()};
      const RenderParams p = make_render_params(v, r.lf, w, h);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      LightFieldFrame cpu, gpu;
      render_light_field_cpu(r.lf, p, tiles, h_table, r.fallback.view(), cpu);
      cuda::render_light_field(dlf, p, tiles, h_table, slots, gpu);
      const std::string what = (param ? "two-plane" : "spherical") + std::string(" view ") +
                               std::to_string(view) + " keep " + std::to_string(keep);
      expect_bit_identical(cpu, gpu, what, exact, pixels);
    }
    std::printf("    depth-aware, %s: %zu of %zu pixels bit-identical in colour\n",
                param ? "two-plane" : "spherical", exact, pixels);
  }
}

// Random views as the tests above draw them (both parameterizations, eye inside and
// outside U, every aperture, focus, fov 10-90 degrees, odd viewports).
struct ViewCase {
  ViewParams view;
  int w, h;
};
ViewCase random_case(std::mt19937& rng, int param) {
  ViewCase c;
  c.view = testing::random_view(rng);
  if (param == 1)
    c.view.elevation_deg = 40.0 + 50.0 * std::uniform_real_distribution<double>(0, 1)(rng);
  c.w = 17 + int(rng() % 150);
  c.h = 9 + int(rng() % 110);
  return c;
}

// Depth slabs (a multi-plane image, README "Depth slabs"): each candidate's slab images
// composited front to back in the shared body, on the device as on the host. 2 and 3 slabs,
// sampled at the focal point (no depth layers) and on each slab's own depth layers (with
// the quartile planes, which the spread reads); host lists and device lists; random views,
// apertures and residency: colours bit-identical, and the same pages read.
TEST(CudaRaySampling, DepthSlabsMatchCpuBitForBit) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(5150);
  for (const std::uint32_t slabs : {2u, 3u}) {
    RenderedLightField r = rendered(spherical_lf(60, 0.7, 16).with_slabs(slabs));
    ASSERT_EQ(r.lf.image_count(), 60u * slabs);
    const RenderedLightField flat = r;  // no depth layers: every slab at the focal point
    DepthField depth(r.lf, 4u, DepthField::kPlanesWithQuartiles);
    testing::render_depth_layers(r.lf, balls_around(r.lf), depth);
    r.fallback.set_depth(std::move(depth));
    cuda::Stream s;
    for (int layers = 0; layers < 2; ++layers) {
      const RenderedLightField& lf = layers ? r : flat;
      const cuda::DeviceLightField dlf(lf.lf, &lf.fallback);
      ASSERT_EQ(dlf.has_depth(), layers == 1);
      DeviceResidency res(lf, s);
      std::size_t exact = 0, pixels = 0, pages = 0;
      for (int view = 0; view < 16; ++view) {
        const ViewCase c = random_case(rng, 0);
        res.draw(view, rng);
        const PageTableView h_table = res.host(), dv = res.device();
        const RenderParams p = make_render_params(c.view, lf.lf, c.w, c.h);
        TileCandidates tiles;
        build_tile_candidates(lf.lf, p, 16, tiles);
        LightFieldFrame cpu, host_lists, device_lists;
        render_light_field_cpu(lf.lf, p, tiles, h_table, lf.fallback.view(), cpu);
        cuda::LightFieldRenderer renderer(dlf, c.w, c.h);
        renderer.poison(s);
        renderer.render(p, tiles, dv, s);
        renderer.download(host_lists, s);
        renderer.poison(s);
        renderer.render(p, dv, s);
        renderer.download(device_lists, s);
        const std::string what = std::to_string(slabs) + " slabs" +
                                 (layers ? " on depth layers" : " at the focal point") +
                                 ", view " + std::to_string(view) + " aperture " +
                                 std::to_string(c.view.aperture) + " keep " +
                                 std::to_string(res.keep);
        expect_bit_identical(cpu, host_lists, what + " (host lists)", exact, pixels);
        expect_bit_identical(cpu, device_lists, what + " (device lists)", exact, pixels);
        std::vector<PageIndex> read_cpu, read_gpu;
        pages_read_exact(lf.lf, p, tiles, read_cpu, lf.fallback.view().depth);
        renderer.pages_read(p, tiles, read_gpu, s);
        ASSERT_EQ(read_gpu, read_cpu) << what;
        pages += read_cpu.size();
      }
      std::printf("    %u slabs %s: %zu of %zu pixels bit-identical, %zu pages read\n", slabs,
                  layers ? "on depth layers" : "at the focal point", exact, pixels, pages);
      EXPECT_GT(pages, 0u);
    }
  }
}

TEST(CudaRaySampling, DeviceTileListsEqualTheHostLists) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(4711);
  for (int param = 0; param < 2; ++param) {
    const LightField lf = param == 0 ? spherical_lf(200, 0.7, 16) : two_plane_lf(49, 0.6, 16);
    const cuda::DeviceLightField dlf(lf, nullptr);
    cuda::Stream s;
    std::size_t entries = 0, tiles = 0;
    for (int view = 0; view < 60; ++view) {
      const ViewCase c = random_case(rng, param);
      const RenderParams p = make_render_params(c.view, lf, c.w, c.h);
      TileCandidates host, dev;
      build_tile_candidates(lf, p, 16, host);
      cuda::LightFieldRenderer r(dlf, c.w, c.h);
      r.device_tile_lists(p, dev, s);
      const std::string what = (param ? "two-plane" : "spherical") + std::string(" view ") +
                               std::to_string(view) + " aperture " +
                               std::to_string(c.view.aperture);
      ASSERT_EQ(dev.tiles_x, host.tiles_x) << what;
      ASSERT_EQ(dev.tiles_y, host.tiles_y) << what;
      ASSERT_EQ(dev.offsets, host.offsets) << what;
      ASSERT_EQ(dev.cameras, host.cameras) << what;
      entries += host.cameras.size();
      tiles += host.offsets.size() - 1;
    }
    EXPECT_GT(entries, 0u);
    std::printf("    %s: identical lists, %zu tiles, %.1f cameras per tile\n",
                param ? "two-plane" : "spherical", tiles, double(entries) / double(tiles));
  }
}

TEST(CudaRaySampling, RendersThroughDeviceListsAreBitIdenticalToTheCpu) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(31337);
  for (int param = 0; param < 2; ++param) {
    const RenderedLightField r =
        rendered(param == 0 ? spherical_lf(60, 0.7, 16) : two_plane_lf(25, 0.6, 16));
    const cuda::DeviceLightField dlf(r.lf, &r.fallback);
    cuda::Stream s;
    DeviceResidency res(r, s);
    std::size_t exact = 0, pixels = 0;
    for (int view = 0; view < 16; ++view) {
      const ViewCase c = random_case(rng, param);
      res.draw(view, rng);
      const PageTableView h_table = res.host(), dv = res.device();
      const RenderParams p = make_render_params(c.view, r.lf, c.w, c.h);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      LightFieldFrame cpu, gpu;
      render_light_field_cpu(r.lf, p, tiles, h_table, r.fallback.view(), cpu);
      cuda::LightFieldRenderer renderer(dlf, c.w, c.h);
      renderer.poison(s);
      renderer.render(p, dv, s);
      renderer.download(gpu, s);
      const std::string what = (param ? "two-plane" : "spherical") + std::string(" view ") +
                               std::to_string(view) + " keep " + std::to_string(res.keep);
      expect_bit_identical(cpu, gpu, what, exact, pixels);
    }
    std::printf("    device lists, %s: %zu of %zu pixels bit-identical in colour\n",
                param ? "two-plane" : "spherical", exact, pixels);
  }
}

TEST(CudaRaySampling, PageSetsAreIdentical) {
  LFC_REQUIRE_GPU();
  std::mt19937 rng(77);
  for (int param = 0; param < 2; ++param) {
    const LightField lf = param == 0 ? spherical_lf(80, 0.6, 8) : two_plane_lf(36, 0.5, 8);
    const cuda::DeviceLightField dlf(lf, nullptr);
    cuda::Stream s;
    for (int view = 0; view < 30; ++view) {
      ViewParams v = testing::random_view(rng);
      if (param == 1)
        v.elevation_deg = 40.0 + 50.0 * std::uniform_real_distribution<double>(0, 1)(rng);
      const int w = 24 + int(rng() % 90), h = 16 + int(rng() % 70);
      const RenderParams p = make_render_params(v, lf, w, h);
      TileCandidates tiles;
      build_tile_candidates(lf, p, 16, tiles);
      std::vector<PageIndex> cpu, gpu;
      pages_read_exact(lf, p, tiles, cpu);
      cuda::LightFieldRenderer renderer(dlf, w, h);
      renderer.pages_read(p, tiles, gpu, s);
      ASSERT_EQ(gpu, cpu) << (param ? "two-plane" : "spherical") << " view " << view;
    }
  }
}

// Page texels from a PageStore, for the cache (EMPTY pages as the store marks them).
class StoreSource : public PageSource {
 public:
  explicit StoreSource(const PageStore& s) : s_(s) {}
  const PageLayout& layout() const override { return s_.layout(); }
  bool page_is_empty(PageIndex p) const override { return s_.state(p) == PageState::Empty; }
  void read_page(PageIndex p, std::uint8_t* dst) const override {
    const std::uint8_t* t = s_.texels(p);
    if (!t) throw Error("page " + std::to_string(p) + " was never rendered");
    std::memcpy(dst, t, s_.page_bytes());
  }

 private:
  const PageStore& s_;
};

TEST(CudaRaySampling, DevicePageCachePipelineMatchesCpuBackendFrameByFrame) {
  LFC_REQUIRE_GPU();
  for (int param = 0; param < 2; ++param) {
    const RenderedLightField r =
        rendered(param == 0 ? spherical_lf(60, 0.7, 16) : two_plane_lf(25, 0.6, 16));
    const int w = 80, h = 56;
    const StoreSource source(r.store);
    const LightFieldPageQuery query(r.lf, w, h, 64);
    const PageIndex pages = r.lf.layout().page_count();
    const std::uint32_t P = r.lf.page_size();
    cuda::DeviceCacheSettings ds;
    ds.request_bytes = std::uint64_t(pages / 3) * P * P * 4;
    ds.staging_bytes = 40ull * P * P * 4;
    cuda::DevicePageCache dev(pages, P, ds);
    PageCache host_gpu(pages, P, dev.capacity_bytes()), host_cpu(pages, P, dev.capacity_bytes());
    dev.attach(host_gpu, source);
    CpuSlotPool cpu_pool(host_cpu, source);
    auto s_gpu = make_strategy("probability"), s_cpu = make_strategy("probability");
    CacheFrameDriver d_gpu(host_gpu, query, *s_gpu, Budget::pages(25), 25.0, &dev);
    CacheFrameDriver d_cpu(host_cpu, query, *s_cpu, Budget::pages(25), 25.0, &cpu_pool);
    const cuda::DeviceLightField dlf(r.lf, &r.fallback);
    cuda::LightFieldRenderer renderer(dlf, w, h);
    cuda::Stream render;
    TraceSpec ts;
    ts.kind = param == 0 ? "session" : "zigzag";
    ts.frames = 40;
    ts.start.aperture = 1.0;
    if (param == 1) ts.start.elevation_deg = 70.0;
    const Trace trace = generate_trace(ts);
    double worst_missing = 0.0;
    for (std::size_t f = 0; f < trace.frames.size(); ++f) {
      const TraceFrame& tf = trace.frames[f];
      d_gpu.step(tf.time_s, tf.view);
      d_cpu.step(tf.time_s, tf.view);
      ASSERT_EQ(host_gpu.index_table(), host_cpu.index_table()) << "frame " << f;
      dev.publish();
      const RenderParams p = make_render_params(tf.view, r.lf, w, h);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      renderer.poison(render);
      dev.wait_ready(render);
      renderer.render(p, tiles, dev.view(), render);
      dev.reader_enqueued(render, d_gpu.current_pages());
      LightFieldFrame gpu, cpu;
      renderer.download(gpu, render);
      render_light_field_cpu(r.lf, p, tiles, cpu_pool.view(), r.fallback.view(), cpu);
      expect_close(
          cpu, gpu,
          (param ? "two-plane" : "spherical") + std::string(" frame ") + std::to_string(f));
      worst_missing = std::max(worst_missing, cpu.missing_fraction());
    }
    EXPECT_GT(dev.stats().pages_uploaded, 0u);
    std::printf("    %s: worst frame missing %.3f, %llu pages uploaded, %llu reader waits\n",
                param ? "two-plane" : "spherical", worst_missing,
                (unsigned long long)dev.stats().pages_uploaded,
                (unsigned long long)dev.stats().reader_waits);
  }
}

}  // namespace
}  // namespace lfc
