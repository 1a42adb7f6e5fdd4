// The probability strategy (sec. 3.2.2) and perspective dead reckoning: probabilities
// normalize, fall off as 1/2^f along the prediction and 1/2^|k| across the neighbourhood,
// the current frame's pages always rank highest, and perspective-dr works on whole images.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <set>

#include "tests/core/cache_test_support.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/cache/forecast_worker.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/error.h"

namespace lfc {
namespace {

ProbabilitySettings no_neighbours(int future) {
  ProbabilitySettings s;
  s.future_frames = future;
  s.neighbour_steps = 0;
  return s;
}

/// Plans one frame for `history` (newest last) against `cache` without applying it.
struct Planner {
  Planner(const test::RingLightField& l, PageCache& c) : lf(l), cache(c) {}
  const test::RingLightField& lf;
  PageCache& cache;
  ViewHistory history{4};
  std::vector<PageIndex> current;
  CachePlan plan;

  void run(CacheStrategy& s, std::size_t max_loads = 1u << 20) {
    lf.pages_for_view(history.back().view, current);
    StrategyInput in;
    in.history = &history;
    in.query = &lf;
    in.cache = &cache;
    in.current_pages = &current;
    in.max_loads = max_loads;
    in.frame_rate = 25.0;
    s.plan(in, plan);
  }
};

PageIndex first_page(const test::RingLightField& lf, std::uint32_t camera) {
  return lf.layout().camera(camera).first_page;
}

TEST(CacheProbability, NeighbourhoodFallsOffAsPowersOfTwo) {
  test::RingLightField lf(72, 2);  // 5 degrees between cameras, 4 pages each
  PageCache cache(lf.layout().page_count(), 4, 1 << 20);
  ProbabilitySettings s = no_neighbours(0);
  s.neighbour_steps = 3;
  for (double& w : s.neighbour_weight) w = 0.0;
  s.neighbour_weight[0] = 0.5;
  s.step[0] = lf.spacing_deg();
  ProbabilityStrategy strategy(s);
  Planner pl(lf, cache);
  ViewParams v;
  v.azimuth_deg = lf.camera_azimuth(10);
  v.aperture = 0.0;
  v.fov_deg = 60.0;
  pl.history.push(0.0, v);
  pl.run(strategy);
  const double p0 = strategy.probability(first_page(lf, 10));
  ASSERT_GT(p0, 0.0);
  for (int k = 1; k <= 3; ++k) {
    const double want = 0.5 * std::ldexp(1.0, -k);
    EXPECT_NEAR(strategy.probability(first_page(lf, 10 + k)) / p0, want, 1e-6) << "+" << k;
    EXPECT_NEAR(strategy.probability(first_page(lf, 10 - k)) / p0, want, 1e-6) << "-" << k;
  }
  EXPECT_EQ(strategy.probability(first_page(lf, 14)), 0.f);
  // Normalized: sum over all scored pages is 1 (4 pages per camera, 7 cameras).
  double sum = 0.0;
  for (const PageIndex p : strategy.scored_pages()) sum += strategy.probability(p);
  EXPECT_NEAR(sum, 1.0, 1e-6);
  EXPECT_EQ(strategy.scored_pages().size(), 7u * 4u);
  EXPECT_NEAR(p0, 1.0 / (4.0 * (1.0 + 2.0 * 0.5 * (0.5 + 0.25 + 0.125))), 1e-6);
}

TEST(CacheProbability, DeadReckoningFallsOffAlongThePrediction) {
  test::RingLightField lf(72, 2);
  PageCache cache(lf.layout().page_count(), 4, 1 << 20);
  ProbabilityStrategy strategy(no_neighbours(4));
  Planner pl(lf, cache);
  // One camera per frame at 25 frames/s: frame f ahead is camera c + f.
  for (int i = 0; i < 3; ++i) {
    ViewParams v;
    v.azimuth_deg = lf.camera_azimuth(20 + i);
    v.aperture = 0.0;
    v.fov_deg = 60.0;
    pl.history.push(i / 25.0, v);
  }
  pl.run(strategy);
  const double p0 = strategy.probability(first_page(lf, 22));
  for (int f = 1; f <= 4; ++f)
    EXPECT_NEAR(strategy.probability(first_page(lf, 22 + f)) / p0, std::ldexp(1.0, -f), 1e-6);
  EXPECT_EQ(strategy.probability(first_page(lf, 21)), 0.f);  // behind: not predicted
  EXPECT_EQ(strategy.probability(first_page(lf, 27)), 0.f);  // beyond n
  EXPECT_EQ(pl.plan.page_tests, 4u);
  // Loads follow the prediction: current camera, then +1, +2, ...
  ASSERT_EQ(pl.plan.loads.size(), 5u * 4u);
  for (std::size_t i = 0; i < pl.plan.loads.size(); ++i)
    EXPECT_EQ(lf.layout().camera_of(pl.plan.loads[i]), 22u + i / 4);
}

TEST(CacheProbability, PredictionCrossesTheAzimuthWrap) {
  test::RingLightField lf(72, 1);
  PageCache cache(lf.layout().page_count(), 4, 1 << 20);
  ProbabilityStrategy strategy(no_neighbours(3));
  Planner pl(lf, cache);
  for (int i = 0; i < 3; ++i) {  // cameras 69, 70, 71 (azimuth 165, 170, 175) moving up
    ViewParams v;
    v.azimuth_deg = lf.camera_azimuth(69 + i);
    v.aperture = 0.0;
    pl.history.push(i / 25.0, v);
  }
  pl.run(strategy);
  // Next frames are at 180 (= -180: camera 0), then cameras 1, 2.
  for (std::uint32_t k : {0u, 1u, 2u}) EXPECT_GT(strategy.probability(first_page(lf, k)), 0.f) << k;
  EXPECT_EQ(strategy.probability(first_page(lf, 70)), 0.f);
}

TEST(CacheProbability, CurrentPagesAlwaysRankHighest) {
  test::RingLightField lf(72, 2);
  const std::size_t per_view = 3 * 4;  // aperture 1: three cameras of four pages
  // Neighbours weighted far above the current frame: their pages outscore the current
  // ones by probability, but the current frame still ranks first (sec. 3.2.2).
  ProbabilitySettings s = no_neighbours(2);
  s.neighbour_steps = 2;
  for (double& w : s.neighbour_weight) w = 0.0;
  s.neighbour_weight[0] = 50.0;
  s.step[0] = 3.0 * lf.spacing_deg();
  ProbabilityStrategy strategy(s);
  ViewParams v;
  v.azimuth_deg = lf.camera_azimuth(30);
  v.aperture = 1.0;
  v.fov_deg = 60.0;

  {  // Ordering of the loads.
    PageCache cache(lf.layout().page_count(), 4, 1 << 20);
    Planner pl(lf, cache);
    pl.history.push(0.0, v);
    pl.run(strategy);
    ASSERT_EQ(pl.current.size(), per_view);
    const std::set<PageIndex> cur(pl.current.begin(), pl.current.end());
    float best_other = 0.f;
    for (const PageIndex p : strategy.scored_pages())
      if (!cur.count(p)) best_other = std::max(best_other, strategy.probability(p));
    EXPECT_GT(best_other, strategy.probability(pl.current[0]));  // the setup is meaningful
    ASSERT_GT(pl.plan.loads.size(), per_view);
    for (std::size_t i = 0; i < pl.plan.loads.size(); ++i) {
      EXPECT_EQ(cur.count(pl.plan.loads[i]) > 0, i < per_view) << i;
      EXPECT_EQ(strategy.in_current_tier(pl.plan.loads[i]), i < per_view) << i;
    }
    // A budget of exactly one view loads exactly the current pages.
    pl.run(strategy, per_view);
    EXPECT_EQ(std::set<PageIndex>(pl.plan.loads.begin(), pl.plan.loads.end()), cur);
  }
  {  // Eviction: a full cache of highly probable neighbours gives way to current pages,
     // and resident current pages are never given up for them.
    PageCache cache(lf.layout().page_count(), 4, per_view * 64);
    CacheFrameDriver driver(cache, lf, strategy, Budget::pages(1000), 25.0);
    ViewParams n = v;
    n.azimuth_deg = lf.camera_azimuth(36);  // a neighbour view at +2 steps of v
    driver.step(0.0, n);
    ASSERT_EQ(cache.free_slot_count(), 0);
    const FrameReport& r = driver.step(1.0, v);  // jump back (history too old to move)
    EXPECT_EQ(r.missing, 0u);
    for (const PageIndex p : driver.current_pages()) EXPECT_TRUE(cache.is_resident(p));
    const FrameReport& r2 = driver.step(2.0, v);
    EXPECT_EQ(r2.loaded, 0u);  // nothing outranks a resident current page
    EXPECT_EQ(r2.evicted, 0u);
  }
}

TEST(CacheProbability, ProbabilitiesNormalizeOnAMovingSyntheticSphere) {
  SyntheticSphereSpec spec;
  spec.cameras = 300;
  spec.width = 256;
  spec.page_size = 32;
  SyntheticSphereLightField lf(spec);
  PageCache cache(lf.layout().page_count(), 32, 400ull * 32 * 32 * 4);
  ProbabilityStrategy strategy{ProbabilitySettings{}};
  CacheFrameDriver driver(cache, lf, strategy, Budget::pages(50), 25.0);
  for (int f = 0; f < 30; ++f) {
    ViewParams v;
    v.azimuth_deg = 170.0 + 1.5 * f;  // through the wrap
    v.elevation_deg = 20.0 + 0.5 * f;
    v.distance = 3.0 - 0.02 * f;
    v.aperture = 1.0 + 0.05 * f;
    v.focus = 0.01 * f;
    v.fov_deg = 30.0 + 0.2 * f;
    clamp_view(v);
    driver.step(f / 25.0, v);
    double sum = 0.0;
    for (const PageIndex p : strategy.scored_pages()) sum += strategy.probability(p);
    ASSERT_NEAR(sum, 1.0, 1e-4) << "frame " << f;
    for (const PageIndex p : driver.current_pages()) ASSERT_TRUE(strategy.in_current_tier(p));
    // Every page the strategy loaded beyond the current frame ranks below every current
    // page it left missing (none: current pages go first).
    const CachePlan& plan = driver.last_plan();
    bool seen_other = false;
    for (const PageIndex p : plan.loads) {
      if (!strategy.in_current_tier(p))
        seen_other = true;
      else
        ASSERT_FALSE(seen_other) << "current page after a prefetch";
    }
    cache.check_invariants();
  }
  // 1 current + n predictions + 2 m steps for each of 6 parameters, minus clamped ones.
  EXPECT_GE(driver.last_report().page_tests, 20u);
}

TEST(CachePerspectiveDr, LoadsAndEvictsWholeCameraImages) {
  test::RingLightField lf(36, 4);  // 16 pages per camera
  auto strategy = make_strategy("perspective-dr");
  PageCache cache(lf.layout().page_count(), 4, 16 * 4 * 64);  // room for four images
  CacheFrameDriver driver(cache, lf, *strategy, Budget::pages(1000), 25.0);
  ViewParams v;
  v.fov_deg = 20.0;  // the view reads only a band of each image
  v.aperture = 0.0;
  for (int f = 0; f < 12; ++f) {
    v.azimuth_deg = lf.camera_azimuth(std::uint32_t(f));
    const FrameReport& r = driver.step(f / 25.0, v);
    ASSERT_LT(driver.current_pages().size(), lf.pages_per_camera());
    EXPECT_EQ(r.missing, 0u);
    // Every camera is either wholly resident or not at all.
    for (std::uint32_t k = 0; k < 36; ++k) {
      int resident = 0;
      for (PageIndex p = first_page(lf, k); p < first_page(lf, k) + lf.pages_per_camera(); ++p)
        resident += cache.is_resident(p);
      ASSERT_TRUE(resident == 0 || resident == int(lf.pages_per_camera())) << "camera " << k;
    }
  }
}

// A view seen lately is kept against prefetch: resident pages the plan no longer scores
// but a frame read within keep_seen_frames give way only to the current frame's pages;
// once older than that (or with keep_seen_frames 0), prefetch displaces them.
TEST(CacheProbability, PrefetchDoesNotDisplaceAViewSeenLately) {
  test::RingLightField lf(72, 2);  // 5 degrees between cameras, 4 pages each
  ProbabilitySettings s = no_neighbours(0);
  s.neighbour_steps = 2;
  for (double& w : s.neighbour_weight) w = 0.0;
  s.neighbour_weight[0] = 0.5;
  s.step[0] = lf.spacing_deg();
  ViewParams a, b;
  a.aperture = b.aperture = 0.0;
  a.fov_deg = b.fov_deg = 60.0;
  a.azimuth_deg = lf.camera_azimuth(10);
  b.azimuth_deg = lf.camera_azimuth(50);  // far from a: none of a's pages scored at b
  std::vector<PageIndex> seen;
  lf.pages_for_view(a, seen);
  std::vector<PageIndex> current_b;
  lf.pages_for_view(b, current_b);
  // A cache holding a's pages and b's, nothing else: read at frame `seen_at`.
  auto plan_at_b = [&](int keep, std::uint64_t now, std::uint64_t seen_at) {
    PageCache cache(lf.layout().page_count(), 4,
                    (seen.size() + current_b.size()) * 4 * 4 * 4);
    cache.begin_frame(seen_at);
    for (const std::vector<PageIndex>* v : {&seen, &current_b})
      for (const PageIndex p : *v) {
        EXPECT_GE(cache.start_load(p), 0);
        cache.commit_load(p);
      }
    EXPECT_EQ(cache.free_slot_count(), 0);
    cache.begin_frame(now);
    for (const PageIndex p : current_b) cache.touch(p);
    ProbabilitySettings k = s;
    k.keep_seen_frames = keep;
    ProbabilityStrategy strategy(k);
    Planner pl(lf, cache);
    pl.history.push(double(now) / 25.0, b);
    pl.run(strategy);
    return pl.plan;
  };
  // Seen 10 frames ago, kept: b's neighbours are scored but may not displace a's pages.
  const CachePlan kept = plan_at_b(250, 100, 90);
  EXPECT_TRUE(kept.loads.empty());
  EXPECT_TRUE(kept.evictions.empty());
  // Without the rule, or seen longer ago than the window: prefetch takes their slots.
  for (const CachePlan& p : {plan_at_b(0, 100, 90), plan_at_b(250, 400, 90)}) {
    EXPECT_FALSE(p.loads.empty());
    EXPECT_EQ(p.evictions.size(), p.loads.size());
    for (const PageIndex e : p.evictions)
      EXPECT_NE(std::find(seen.begin(), seen.end(), e), seen.end()) << "evicted " << e;
  }
}

TEST(CacheProbability, RejectsBadSettings) {
  ProbabilitySettings s;
  s.future_frames = -1;
  EXPECT_THROW(ProbabilityStrategy{s}, Error);
  s = {};
  s.step[2] = std::nan("");
  EXPECT_THROW(ProbabilityStrategy{s}, Error);
  s = {};
  s.dead_reckoning_weight = 0.0;
  EXPECT_THROW(ProbabilityStrategy{s}, Error);
  s = {};
  s.keep_seen_frames = -1;
  EXPECT_THROW(ProbabilityStrategy{s}, Error);
}

/// A page query whose batches (the forecast's page tests) wait until released.
// Page tests from any thread but the test's own (the forecast worker's) wait until open():
// the forecast is late for certain, however the threads are scheduled. (Gating only the
// batch call let the worker, which tests one view at a time, finish first on a loaded
// machine: seen once in a parallel ctest, reproduced beside other tests.)
class GatedQuery : public ViewPageQuery {
 public:
  explicit GatedQuery(const ViewPageQuery& q) : q_(q), owner_(std::this_thread::get_id()) {}
  const PageLayout& layout() const override { return q_.layout(); }
  void pages_for_view(const ViewParams& v, std::vector<PageIndex>& out) const override {
    wait_unless_owner();
    q_.pages_for_view(v, out);
  }
  void pages_for_views(const ViewParams* v, std::size_t n,
                       std::vector<PageIndex>* outs) const override {
    wait_unless_owner();
    for (std::size_t i = 0; i < n; ++i) q_.pages_for_view(v[i], outs[i]);
  }
  void open() {
    std::lock_guard<std::mutex> lock(m_);
    open_ = true;
    cv_.notify_all();
  }

 private:
  void wait_unless_owner() const {
    if (std::this_thread::get_id() == owner_) return;
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return open_; });
  }

  const ViewPageQuery& q_;
  const std::thread::id owner_;
  mutable std::mutex m_;
  mutable std::condition_variable cv_;
  bool open_ = false;
};

TEST(CacheProbability, PlanAheadMergesTheForecastOrFallsBackToLruWhenLate) {
  const test::RingLightField lf(36, 4);
  GatedQuery gated(lf);
  PageCache cache(lf.layout().page_count(), 4, 400 * 64);
  PageCache lru_cache(lf.layout().page_count(), 4, 400 * 64);
  ProbabilitySettings s;
  s.plan_ahead = true;
  ProbabilityStrategy ahead(s);
  LruStrategy lru;
  CacheFrameDriver d(cache, gated, ahead, Budget::pages(6), 25.0);
  CacheFrameDriver d_lru(lru_cache, lf, lru, Budget::pages(6), 25.0);
  ViewParams v;
  v.aperture = 1.0;
  // Frame 1: nothing forecast yet, the lru plan; frame 2: its forecast is held at the gate
  // (late): lru again, the same loads as lru itself makes.
  for (int f = 0; f < 2; ++f) {
    v.azimuth_deg = 5.0 * f;
    const FrameReport& r = d.step(f / 25.0, v);
    const FrameReport& rl = d_lru.step(f / 25.0, v);
    EXPECT_FALSE(r.forecast_used) << f;
    EXPECT_EQ(r.forecast_late, f == 1) << f;
    EXPECT_EQ(d.last_plan().loads, d_lru.last_plan().loads) << f;
    EXPECT_EQ(r.missing, rl.missing) << f;
    cache.check_invariants();
  }
  // Released: the forecast for frame 3 is awaited before the frame and merged.
  gated.open();
  ahead.await_forecast(std::chrono::steady_clock::now() + std::chrono::seconds(30));
  v.azimuth_deg = 10.0;
  const FrameReport& r = d.step(2 / 25.0, v);
  EXPECT_TRUE(r.forecast_used);
  EXPECT_FALSE(r.forecast_late);
  EXPECT_EQ(r.page_tests, 1u);  // the frame itself tests only its own view
  // The current pages are the top tier, the forecast adds prefetch beyond them.
  const std::set<PageIndex> current(d.current_pages().begin(), d.current_pages().end());
  bool prefetched = false;
  for (std::size_t i = 0; i < d.last_plan().loads.size(); ++i) {
    const PageIndex p = d.last_plan().loads[i];
    if (!current.count(p)) prefetched = true;
    if (current.count(p)) {
      EXPECT_FALSE(prefetched) << "current page after a prefetch";
    }
  }
  EXPECT_GT(ahead.probability(d.last_plan().loads.back()), 0.f);
  cache.check_invariants();
}

TEST(CacheProbability, ForecastReusesPageTestsOfNearbyParameterCells) {
  SyntheticSphereSpec spec;
  spec.cameras = 200;
  spec.width = 128;
  spec.page_size = 16;
  const SyntheticSphereLightField lf(spec);
  ProbabilitySettings s;
  ForecastWorker worker(s);
  ViewHistory h(4);
  ViewParams v;
  v.aperture = 1.5;
  Forecast first, later;
  std::uint32_t tests = 0, hits = 0;
  for (int f = 0; f < 12; ++f) {
    v.azimuth_deg = 1.2 * f;  // 30 degrees per second at 25 frames per second
    h.push(f / 25.0, v);
    worker.compute(h, lf, 25.0, f == 0 ? first : later);
    if (f >= 4) tests += later.page_tests, hits += later.cell_hits;
  }
  EXPECT_GT(first.pages.size(), 0u);
  EXPECT_EQ(first.pages.size(), first.weights.size());
  // Along a smooth orbit most of a frame's parameter sets were tested for an earlier one.
  EXPECT_GT(hits, 2 * tests) << hits << " hits, " << tests << " tests";
  // Weights: every set's weight lands on its pages, so the total is the sum over sets.
  std::set<PageIndex> unique(later.pages.begin(), later.pages.end());
  EXPECT_EQ(unique.size(), later.pages.size());
}

}  // namespace
}  // namespace lfc
