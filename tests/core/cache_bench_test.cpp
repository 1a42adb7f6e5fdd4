// The strategy benchmark at a small size: on-demand degrades most, every caching strategy
// beats it at the same budget on the orbit trace, deterministic runs are identical, and
// the outputs are well formed.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "tests/core/cache_test_support.h"
#include "bench/cache/strategy_bench.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc {
namespace {

SyntheticSphereLightField small_sphere() {
  SyntheticSphereSpec spec;
  spec.cameras = 200;
  spec.width = 256;
  spec.page_size = 32;  // 12,800 pages of 4 KB, corners EMPTY
  return SyntheticSphereLightField(spec);
}

/// The standard orbit of the trace generators (core/trace) at aperture 1.5 camera
/// spacings, a little elevation, 2.4 degrees per frame.
Trace standard_orbit(int frames = 200) {
  TraceSpec spec;
  spec.kind = "orbit";
  spec.frames = frames;
  spec.speed = 60.0;
  spec.start.elevation_deg = 20.0;
  spec.start.aperture = 1.5;
  return generate_trace(spec);
}

const StrategyBenchRun& run_of(const StrategyBenchResult& r, const std::string& name) {
  for (const StrategyBenchRun& run : r.runs)
    if (run.strategy == name) return run;
  throw Error("no run of " + name);
}

TEST(CacheBench, OnDemandDegradesMostAndEveryCachingStrategyBeatsIt) {
  const SyntheticSphereLightField lf = small_sphere();
  const Trace trace = standard_orbit();
  for (const char* budget : {"16pages", "48pages", "128KB"}) {
    StrategyBenchConfig cfg;
    cfg.budget = Budget::parse(budget);
    cfg.cache_bytes = 8u << 20;  // 2048 slots: about seven views
    const StrategyBenchResult r = run_strategy_bench(lf, &lf, trace, cfg);
    ASSERT_EQ(r.runs.size(), strategy_names().size());
    const BenchSummary& od = run_of(r, "on-demand").summary;
    for (const char* name : {"lru", "lru-index", "perspective-dr", "probability"}) {
      const BenchSummary& s = run_of(r, name).summary;
      EXPECT_LT(s.mean_degradation, od.mean_degradation) << name << " at " << budget;
      EXPECT_LE(s.p95_degradation, od.p95_degradation) << name << " at " << budget;
      EXPECT_GT(s.mean_hit_rate, 0.2) << name << " at " << budget;
    }
    EXPECT_EQ(od.mean_hit_rate, 0.0) << "on-demand reuses nothing";
    // On-demand uploads the whole budget every frame and is still the worst.
    EXPECT_EQ(od.pages_loaded, cfg.budget.page_limit(r.page_bytes) * trace.frames.size());
    std::cout << bench_summary_markdown(r);
  }
}

TEST(CacheBench, DeterministicRunsAreIdentical) {
  const SyntheticSphereLightField lf = small_sphere();
  Trace trace = test::reversal_trace(80, 4.0, 25);
  for (std::size_t i = 0; i < trace.frames.size(); ++i)
    trace.frames[i].view.aperture = 1.0 + 0.02 * double(i);
  StrategyBenchConfig cfg;
  cfg.budget = Budget::pages(24);
  cfg.cache_bytes = 4u << 20;
  const std::string a = bench_frames_csv(run_strategy_bench(lf, &lf, trace, cfg));
  const std::string b = bench_frames_csv(run_strategy_bench(lf, &lf, trace, cfg));
  EXPECT_EQ(a, b);
  cfg.copy_texels = false;  // bookkeeping only: same decisions
  EXPECT_EQ(bench_frames_csv(run_strategy_bench(lf, &lf, trace, cfg)), a);
}

TEST(CacheBench, OutputsAreWellFormed) {
  const SyntheticSphereLightField lf = small_sphere();
  const Trace trace = standard_orbit(30);
  StrategyBenchConfig cfg;
  cfg.strategies = {"lru", "probability"};
  cfg.budget = Budget::pages(20);
  cfg.cache_bytes = 2u << 20;
  const StrategyBenchResult r = run_strategy_bench(lf, &lf, trace, cfg, nullptr, "small sphere");
  EXPECT_EQ(r.metric, "missing_page_fraction");
  const std::string csv = bench_frames_csv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 30);
  EXPECT_EQ(csv.rfind("strategy,frame,time_s,missing_page_fraction,", 0), 0u);
  const std::string timings = bench_timings_csv(r);
  EXPECT_EQ(std::count(timings.begin(), timings.end(), '\n'), 1 + 2 * 30);
  const nlohmann::json j = nlohmann::json::parse(bench_summary_json(r));
  ASSERT_EQ(j["strategies"].size(), 2u);
  EXPECT_EQ(j["strategies"][1]["strategy"], "probability");
  EXPECT_EQ(j["slots"], 512);
  const double worst = j["strategies"][0]["worst_degradation"];
  const double mean = j["strategies"][0]["mean_degradation"];
  const double p95 = j["strategies"][0]["p95_degradation"];
  EXPECT_LE(mean, worst);
  EXPECT_LE(p95, worst);
  EXPECT_GE(worst, 0.0);
  EXPECT_LE(worst, 1.0);
  const std::string md = bench_summary_markdown(r);
  EXPECT_NE(md.find("| probability |"), std::string::npos);
  EXPECT_NE(md.find("not yet weighted by ray contributions"), std::string::npos);
}

TEST(CacheBench, SummaryStatistics) {
  std::vector<BenchFrame> frames(20);
  for (std::size_t i = 0; i < frames.size(); ++i) frames[i].degradation = double(i) / 100.0;
  const BenchSummary s = summarize(frames);
  EXPECT_DOUBLE_EQ(s.mean_degradation, 0.095);
  EXPECT_DOUBLE_EQ(s.worst_degradation, 0.19);
  EXPECT_DOUBLE_EQ(s.p95_degradation, 0.18);  // nearest rank: the 19th of 20
}

TEST(CacheBench, WallClockBudgetRuns) {
  const SyntheticSphereLightField lf = small_sphere();
  StrategyBenchConfig cfg;
  cfg.budget = Budget::milliseconds(1.0);
  cfg.cache_bytes = 4u << 20;
  const StrategyBenchResult r = run_strategy_bench(lf, &lf, standard_orbit(40), cfg);
  for (const StrategyBenchRun& run : r.runs) {
    EXPECT_EQ(run.frames.size(), 40u);
    for (const BenchFrame& f : run.frames) {
      EXPECT_GE(f.degradation, 0.0);
      EXPECT_LE(f.degradation, 1.0);
    }
  }
}

TEST(CacheBench, RejectsBadInput) {
  const SyntheticSphereLightField lf = small_sphere();
  StrategyBenchConfig cfg;
  Trace empty;
  EXPECT_THROW(run_strategy_bench(lf, &lf, empty, cfg), Error);
  Trace backwards = standard_orbit(3);
  backwards.frames[2].time_s = 0.0;
  EXPECT_THROW(run_strategy_bench(lf, &lf, backwards, cfg), Error);
  cfg.strategies = {"nope"};
  EXPECT_THROW(run_strategy_bench(lf, &lf, standard_orbit(3), cfg), Error);
  cfg.strategies = {};
  cfg.cache_bytes = 10;  // not one page
  EXPECT_THROW(run_strategy_bench(lf, &lf, standard_orbit(3), cfg), Error);
}

TEST(CacheSyntheticLightField, SpecParsingAndModel) {
  const SyntheticSphereSpec s = SyntheticSphereSpec::parse("model:cameras=1000,width=2048,page=64");
  EXPECT_EQ(s.page_count(), 1000u * 32 * 32);
  EXPECT_EQ(SyntheticSphereSpec::parse("model,N=10,W=64,P=16").page_count(), 160u);
  EXPECT_EQ(SyntheticSphereSpec::parse(s.to_string()).to_string(), s.to_string());
  for (const char* bad :
       {"", "planar:cameras=3", "model:cameras=0", "model:page=0", "model:width=10,page=64",
        "model:cameras=x", "model:colour=red", "model:radius=0.5",
        "model:cameras=100000,width=65536,page=1", "spherical:cameras=10", "model:radius",
        "model:radius=inf", "model:empty=x"})
    EXPECT_THROW(SyntheticSphereSpec::parse(bad), Error) << bad;
  try {
    SyntheticSphereSpec::parse("model:radius=big");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "synthetic light field 'model:radius=big': radius must be a number, got 'big'");
  }

  const SyntheticSphereLightField lf = small_sphere();
  std::vector<PageIndex> a, b;
  ViewParams v;
  lf.pages_for_view(v, a);
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::adjacent_find(a.begin(), a.end()), a.end());
  // Larger aperture: more cameras; zooming in: fewer pages per camera.
  ViewParams wide = v;
  wide.aperture = 3.0;
  lf.pages_for_view(wide, b);
  EXPECT_GT(b.size(), a.size());
  EXPECT_TRUE(std::includes(b.begin(), b.end(), a.begin(), a.end()));
  // Zooming in (closer, same fov) reads a smaller window of the nearest camera's image.
  const auto nearest_camera_pages = [&](const ViewParams& view) {
    const glm::dvec3 d = orbit_direction(view.azimuth_deg, view.elevation_deg);
    std::uint32_t best = 0;
    for (std::uint32_t k = 1; k < lf.spec().cameras; ++k)
      if (glm::dot(lf.camera_direction(k), d) > glm::dot(lf.camera_direction(best), d)) best = k;
    std::vector<PageIndex> pages;
    lf.pages_for_view(view, pages);
    return std::count_if(pages.begin(), pages.end(),
                         [&](PageIndex p) { return lf.layout().camera_of(p) == best; });
  };
  ViewParams zoom = v;
  zoom.distance = 1.5;
  EXPECT_LT(nearest_camera_pages(zoom), nearest_camera_pages(v));
  EXPECT_GT(nearest_camera_pages(zoom), 0);
  // Corner pages are EMPTY, centre pages are not.
  EXPECT_TRUE(lf.page_is_empty(0));
  EXPECT_FALSE(lf.page_is_empty(3 * 8 + 3));
}

}  // namespace
}  // namespace lfc
