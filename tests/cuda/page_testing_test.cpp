// Page testing on the device (cuda/lightfield/page_testing.cuh) against the host PageTester: the same
// sorted page lists, element for element, on many random views of both parameterizations
// (apertures 0..3, focus offsets, fields of view 5-90 degrees, the eye inside and outside
// U, zoomed far in and out), at tile sizes 16 (grouped lists) and 64, in batches and one
// by one; and the probability strategy makes the same plans over a trace with
// DevicePageQuery as with LightFieldPageQuery.
#include "cuda/lightfield/page_testing.cuh"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "tests/core/lf_test_scene.h"
#include "tests/cuda/gpu_test_support.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc {
namespace {

LightField make_lf(Parameterization kind, std::uint32_t n, double texel, std::uint32_t page) {
  return testing::cube_light_field(kind, n, texel, page,
                                   kind == Parameterization::TwoPlane ? 0.8 : 1.0);
}

/// Random views: half as testing::random_view (eye 0.4-7 radii, inside and outside U),
/// half zoomed (distance 1.05-20 radii log-uniform, fov 5-90 degrees); apertures 0..3.
std::vector<ViewParams> random_views(std::mt19937& rng, int n, bool top_down) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<ViewParams> views;
  for (int i = 0; i < n; ++i) {
    ViewParams v = testing::random_view(rng);
    if (top_down) v.elevation_deg = 60.0 + 30.0 * uni(rng);
    if (i % 2 == 1) {
      v.distance = 1.05 * std::pow(20.0 / 1.05, uni(rng));
      v.fov_deg = 5.0 * std::pow(18.0, uni(rng));
      v.focus = (uni(rng) - 0.3) * 1.5 * std::min(v.distance, 3.0);
    }
    const double a = uni(rng);
    v.aperture = a < 0.2 ? 0.0 : (a < 0.3 ? 3.0 : 3.0 * uni(rng));
    views.push_back(v);
  }
  return views;
}

struct Case {
  const char* name;
  Parameterization kind;
  std::uint32_t cameras;
  double texel;
  std::uint32_t page;
  bool top_down;
};

void check_identical(const LightField& lf, const char* name, bool top_down, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const int viewports[][2] = {{64, 48}, {97, 61}, {23, 90}, {160, 90}};
  std::uint64_t pages = 0, views_nonempty = 0, views_total = 0;
  for (const std::uint32_t tile : {16u, 64u})
    for (const auto& vp : viewports) {
      const int w = vp[0], h = vp[1];
      const std::vector<ViewParams> views = random_views(rng, tile == 16 ? 40 : 60, top_down);
      std::vector<RenderParams> params;
      for (const ViewParams& v : views) params.push_back(make_render_params(v, lf, w, h));
      cuda::DevicePageTester dev(lf, w, h, tile);
      std::vector<std::vector<PageIndex>> got(views.size(), std::vector<PageIndex>{kNoPage});
      dev.run(params.data(), params.size(), got.data());
      PageTester host;
      std::vector<PageIndex> expect;
      for (std::size_t i = 0; i < views.size(); ++i) {
        host.run(lf, params[i], tile, expect);
        const ViewParams& v = views[i];
        ASSERT_EQ(got[i], expect) << name << " T=" << tile << " " << w << "x" << h << " view " << i
                                  << ": az " << v.azimuth_deg << " el " << v.elevation_deg
                                  << " dist " << v.distance << " fov " << v.fov_deg << " focus "
                                  << v.focus << " aperture " << v.aperture << " (device "
                                  << got[i].size() << " pages, host " << expect.size() << ")";
        pages += expect.size();
        views_nonempty += !expect.empty();
        ++views_total;
      }
      // One by one (a batch of one) gives the same lists.
      for (std::size_t i = 0; i < views.size(); i += 7) {
        std::vector<PageIndex> one;
        dev.run(&params[i], 1, &one);
        ASSERT_EQ(one, got[i]) << name << " T=" << tile << " view " << i << " alone";
      }
    }
  std::printf("%s: %llu views (%llu reading pages), %llu pages, identical\n", name,
              (unsigned long long)views_total, (unsigned long long)views_nonempty,
              (unsigned long long)pages);
  EXPECT_GT(views_nonempty, views_total / 2);
}

TEST(DevicePageTesting, SpheresGiveTheHostPages) {
  LFC_REQUIRE_GPU();
  check_identical(make_lf(Parameterization::Spherical, 60, 0.9, 8), "spherical", false, 11);
  check_identical(make_lf(Parameterization::Spherical, 200, 0.5, 16), "spherical 200", false, 12);
}

TEST(DevicePageTesting, TwoPlaneGivesTheHostPages) {
  LFC_REQUIRE_GPU();
  check_identical(make_lf(Parameterization::TwoPlane, 25, 0.7, 8), "two-plane", true, 21);
  check_identical(make_lf(Parameterization::TwoPlane, 64, 0.4, 16), "two-plane any", false, 22);
}

/// Depth ranges as depth layers give them (page testing reads only the ranges): image k
/// of slab s of S a random range within the s-th of S equal parts of the box's depth in
/// its camera (the whole depth without slabs).
LightField with_depth_ranges(LightField lf, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double S = double(lf.slab_count()), r = lf.bounding_radius();
  std::vector<float> near(lf.image_count()), far(lf.image_count());
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    const LFCamera& c = lf.camera(k);
    const double mid = glm::dot(lf.bounds().center() - glm::dvec3(c.centre), glm::dvec3(c.normal));
    const double s = double(lf.slab_of_image(k).index);
    const double a = uni(rng), b = uni(rng);
    near[k] = float(mid - r + 2.0 * r * (s + 0.5 * std::min(a, b)) / S);
    far[k] = float(mid - r + 2.0 * r * (s + 0.5 + 0.5 * std::max(a, b)) / S);
  }
  lf.set_depth_ranges(near, far);
  return lf;
}

// Depth ranges widen each camera's footprint by its depth extent; with depth slabs the
// footprint is the union of the camera's slab images' ranges and every slab's pages of it
// are listed: the device gives the host's lists.
TEST(DevicePageTesting, DepthRangesAndSlabsGiveTheHostPages) {
  LFC_REQUIRE_GPU();
  const LightField plain = make_lf(Parameterization::Spherical, 60, 0.9, 8);
  check_identical(with_depth_ranges(plain, 31), "depth ranges", false, 32);
  check_identical(with_depth_ranges(plain.with_slabs(2), 33), "2 depth slabs", false, 34);
  check_identical(with_depth_ranges(plain.with_slabs(3), 35), "3 depth slabs", false, 36);
  check_identical(
      with_depth_ranges(make_lf(Parameterization::TwoPlane, 25, 0.7, 8).with_slabs(2), 37),
      "two-plane, 2 depth slabs", true, 38);
}

TEST(DevicePageTesting, QueryBatchesAnswerAsSingleCallsAndAsTheHost) {
  LFC_REQUIRE_GPU();
  const LightField lf = make_lf(Parameterization::Spherical, 40, 0.8, 16);
  std::mt19937 rng(5);
  std::vector<ViewParams> views = random_views(rng, 37, false);
  views.push_back(views.back());  // a repeat
  const LightFieldPageQuery host(lf, 96, 64, 64, 1);
  const cuda::DevicePageQuery dev(lf, 96, 64, 64);
  EXPECT_EQ(dev.tile_size(), 64u);
  EXPECT_EQ(&dev.layout(), &lf.layout());
  std::vector<std::vector<PageIndex>> expect(views.size()), single(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    host.pages_for_view(views[i], expect[i]);
    dev.pages_for_view(views[i], single[i]);
  }
  EXPECT_EQ(single, expect);
  for (int round = 0; round < 3; ++round) {  // buffers are reused
    std::vector<std::vector<PageIndex>> got(views.size(), std::vector<PageIndex>{7u});
    dev.pages_for_views(views.data(), views.size(), got.data());
    EXPECT_EQ(got, expect) << "round " << round;
  }
  // Two threads at once: calls are serialised, answers unchanged.
  std::vector<std::vector<PageIndex>> a(views.size()), b(views.size());
  std::thread t1([&] { dev.pages_for_views(views.data(), views.size(), a.data()); });
  std::thread t2([&] { dev.pages_for_views(views.data(), views.size(), b.data()); });
  t1.join();
  t2.join();
  EXPECT_EQ(a, expect);
  EXPECT_EQ(b, expect);
  dev.pages_for_views(views.data(), 0, nullptr);  // nothing to do
  // A tester refuses views of another viewport.
  cuda::DevicePageTester tester(lf, 96, 64, 64);
  const RenderParams p = make_render_params(views[0], lf, 95, 64);
  std::vector<PageIndex> out;
  EXPECT_THROW(tester.run(&p, 1, &out), lfc::Error);
  EXPECT_THROW(cuda::DevicePageTester(lf, 0, 64, 64), lfc::Error);
  EXPECT_THROW(cuda::DevicePageTester(lf, 96, 64, 0), lfc::Error);
}

/// Records the plans of the strategy it wraps.
class RecordingStrategy : public CacheStrategy {
 public:
  explicit RecordingStrategy(std::unique_ptr<CacheStrategy> inner) : inner_(std::move(inner)) {}
  const char* name() const override { return inner_->name(); }
  void plan(const StrategyInput& in, CachePlan& plan) override {
    inner_->plan(in, plan);
    loads.push_back(plan.loads);
    priorities.push_back(plan.load_priority);
    evictions.push_back(plan.evictions);
    page_tests.push_back(plan.page_tests);
    ms += plan.page_test_ms;
  }
  std::vector<std::vector<PageIndex>> loads, evictions;
  std::vector<std::vector<float>> priorities;
  std::vector<std::uint32_t> page_tests;
  double ms = 0.0;

 private:
  std::unique_ptr<CacheStrategy> inner_;
};

TEST(DevicePageTesting, ProbabilityStrategyPlansAsWithTheHostQuery) {
  LFC_REQUIRE_GPU();
  const LightField lf = make_lf(Parameterization::Spherical, 200, 0.4, 16);
  TraceSpec ts;
  ts.kind = "session";
  ts.frames = 60;
  ts.start.aperture = 1.0;
  const Trace trace = generate_trace(ts);
  const int w = 160, h = 90;
  const LightFieldPageQuery host(lf, w, h, 64);
  const cuda::DevicePageQuery dev(lf, w, h, 64);
  const std::uint64_t page_bytes =
      std::uint64_t(lf.layout().page_size()) * lf.layout().page_size() * 4;
  auto drive = [&](const ViewPageQuery& query, RecordingStrategy& strategy,
                   std::vector<FrameReport>& reports) {
    PageCache cache(lf.layout().page_count(), lf.layout().page_size(),
                    std::max<std::uint64_t>(1, lf.layout().page_count() / 4) * page_bytes);
    CacheFrameDriver driver(cache, query, strategy, Budget::pages(48), trace.frame_rate);
    for (const TraceFrame& f : trace.frames) reports.push_back(driver.step(f.time_s, f.view));
  };
  RecordingStrategy a(make_strategy("probability")), b(make_strategy("probability"));
  std::vector<FrameReport> ra, rb;
  drive(host, a, ra);
  drive(dev, b, rb);
  ASSERT_EQ(a.loads.size(), trace.frames.size());
  EXPECT_EQ(a.loads, b.loads);
  EXPECT_EQ(a.priorities, b.priorities);
  EXPECT_EQ(a.evictions, b.evictions);
  EXPECT_EQ(a.page_tests, b.page_tests);
  std::uint64_t loaded = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    EXPECT_EQ(ra[i].required, rb[i].required) << "frame " << i;
    EXPECT_EQ(ra[i].loaded, rb[i].loaded) << "frame " << i;
    EXPECT_EQ(ra[i].missing, rb[i].missing) << "frame " << i;
    loaded += ra[i].loaded;
  }
  EXPECT_GT(loaded, 0u);
  std::printf("session %zu frames: page testing %.3f ms/frame host, %.3f ms/frame device\n",
              trace.frames.size(), a.ms / double(trace.frames.size()),
              b.ms / double(trace.frames.size()));
}

}  // namespace
}  // namespace lfc
