// The benchmark on the product's own light-field geometry, page testing and ray sampling:
// the missing ray contribution agrees with page testing (no missing page: nothing missing;
// nothing resident: everything missing), and the strategy comparison holds with it.
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/core/cache_test_support.h"
#include "bench/cache/bench_light_field.h"
#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/error.h"

namespace lfc {
namespace {

std::unique_ptr<BenchLightField> tiny() {
  return make_bench_light_field(
      BenchLightFieldSpec::parse("spherical:cameras=60,width=96,page=16,viewport=48x27"));
}

TEST(CacheBenchLightField, SpecParsing) {
  const BenchLightFieldSpec s =
      BenchLightFieldSpec::parse("two-plane:cameras=64,width=512,page=32,viewport=640x360,tile=32");
  EXPECT_EQ(s.parameterization, Parameterization::TwoPlane);
  EXPECT_EQ(s.cameras, 64u);
  EXPECT_EQ(s.viewport_height, 360);
  EXPECT_EQ(s.tile_size, 32u);
  EXPECT_EQ(BenchLightFieldSpec::parse(s.to_string()).to_string(), s.to_string());
  EXPECT_EQ(BenchLightFieldSpec::parse("spherical").cameras, 1000u);
  for (const char* bad :
       {"", "model:cameras=3", "sphericalx", "spherical:cameras=0", "spherical:width=8,page=16",
        "spherical:viewport=640", "spherical:viewport=0x5", "spherical:tile=0", "spherical:hue=1",
        "spherical:cameras", "spherical:cameras=-3", "spherical:cameras=2000000000"})
    EXPECT_THROW(BenchLightFieldSpec::parse(bad), Error) << bad;
  try {
    BenchLightFieldSpec::parse("spherical:cameras");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "benchmark light field 'spherical:cameras': 'cameras' is not key=value");
  }
}

TEST(CacheBenchLightField, GeometryMatchesTheSpec) {
  const auto lf = tiny();
  EXPECT_EQ(lf->light_field.camera_count(), 60u);
  EXPECT_EQ(lf->light_field.page_size(), 16u);
  std::vector<std::uint32_t> sides;  // the median image side is W
  for (const LFCamera& c : lf->light_field.cameras()) sides.push_back(std::max(c.width, c.height));
  std::sort(sides.begin(), sides.end());
  EXPECT_NEAR(double(sides[sides.size() / 2]), 96.0, 2.0);
  std::vector<PageIndex> pages;
  lf->query->pages_for_view(ViewParams{}, pages);
  EXPECT_FALSE(pages.empty());
  EXPECT_TRUE(std::is_sorted(pages.begin(), pages.end()));
}

TEST(CacheBenchLightField, RayMeterAgreesWithPageTesting) {
  const auto lf = tiny();
  const BenchLightFieldSpec& spec = lf->spec;
  RayContributionMeter meter(lf->light_field, spec.viewport_width, spec.viewport_height, 1);
  PageCache cache(lf->light_field.layout().page_count(), spec.page_size, 1ull << 24);
  LruStrategy lru;
  ViewParams v;
  v.aperture = 1.5;
  {  // Nothing may load: every required ray is missing.
    CacheFrameDriver d(cache, *lf->query, lru, Budget::pages(0), 25.0);
    d.step(0.0, v);
    EXPECT_DOUBLE_EQ(meter.measure(v, cache, d), 1.0);
  }
  {  // Everything page testing asks for is resident: no ray is missing (page testing is
     // conservative).
    CacheFrameDriver d(cache, *lf->query, lru, Budget::pages(1e6), 25.0);
    d.step(0.0, v);
    ASSERT_EQ(d.last_report().missing, 0u);
    EXPECT_DOUBLE_EQ(meter.measure(v, cache, d), 0.0);
  }
  {  // Part of it: strictly in between.
    PageCache small(lf->light_field.layout().page_count(), spec.page_size, 1ull << 24);
    CacheFrameDriver d(small, *lf->query, lru, Budget::pages(10), 25.0);
    d.step(0.0, v);
    const double m = meter.measure(v, small, d);
    EXPECT_GT(m, 0.0);
    EXPECT_LT(m, 1.0);
  }
}

TEST(CacheBenchLightField, StrategiesOnTheRealGeometryWithRayWeights) {
  const auto lf = tiny();
  RayContributionMeter meter(lf->light_field, lf->spec.viewport_width, lf->spec.viewport_height);
  Trace trace = test::orbit_trace(40, 5.0);
  for (TraceFrame& f : trace.frames) f.view.aperture = 1.5;
  StrategyBenchConfig cfg;
  cfg.budget = Budget::pages(12);
  cfg.cache_bytes = 400 * 16 * 16 * 4;
  const StrategyBenchResult r =
      run_strategy_bench(*lf->query, lf->source.get(), trace, cfg, &meter, "tiny");
  EXPECT_EQ(r.metric, "missing_ray_contribution");
  double on_demand = 0.0, on_demand_index = 0.0;
  for (const StrategyBenchRun& run : r.runs) {
    for (const BenchFrame& f : run.frames) {
      if (f.report.missing == 0) {
        EXPECT_EQ(f.degradation, 0.0) << run.strategy << " " << f.index;
      }
      if (f.degradation > 0.0) {
        EXPECT_GT(f.report.missing, 0u) << run.strategy << " " << f.index;
      }
    }
    if (run.strategy == "on-demand") on_demand = run.summary.mean_degradation;
    if (run.strategy == "on-demand-index") on_demand_index = run.summary.mean_degradation;
  }
  for (const StrategyBenchRun& run : r.runs)
    if (run.strategy.rfind("on-demand", 0) != 0) {
      EXPECT_LT(run.summary.mean_degradation, on_demand) << run.strategy;
    }
  // Uploading the heaviest pages first is what the ray-weight order is for: with the same
  // 12 pages a frame, on-demand misses less ray weight than in page order.
  EXPECT_LT(on_demand, on_demand_index);
  // Reproducible run to run (two strategies suffice; the sanitizer rerun is slow).
  cfg.strategies = {"lru", "probability"};
  const StrategyBenchResult a =
      run_strategy_bench(*lf->query, lf->source.get(), trace, cfg, &meter, "tiny");
  const StrategyBenchResult b =
      run_strategy_bench(*lf->query, lf->source.get(), trace, cfg, &meter, "tiny");
  EXPECT_EQ(bench_frames_csv(a), bench_frames_csv(b));
  // The probability strategy asks for its parameter sets in one batch: the page-test
  // threads change nothing (a zoom, where the sets differ most).
  Trace zoom = test::orbit_trace(30, 2.0);
  for (std::size_t i = 0; i < zoom.frames.size(); ++i) {
    zoom.frames[i].view.aperture = 1.5;
    zoom.frames[i].view.distance = 3.0 + 0.1 * double(i);
  }
  cfg.strategies = {"probability", "perspective-dr"};
  const auto one = make_bench_light_field(lf->spec, 1);
  const auto three = make_bench_light_field(lf->spec, 3);
  ASSERT_EQ(one->query->threads(), 1);
  ASSERT_EQ(three->query->threads(), 3);
  const StrategyBenchResult c =
      run_strategy_bench(*one->query, one->source.get(), zoom, cfg, &meter, "tiny");
  const StrategyBenchResult d =
      run_strategy_bench(*three->query, three->source.get(), zoom, cfg, &meter, "tiny");
  EXPECT_EQ(bench_frames_csv(c), bench_frames_csv(d));
  for (const StrategyBenchRun& run : d.runs) EXPECT_GT(run.summary.mean_page_tests, 1.0);
}

}  // namespace
}  // namespace lfc
