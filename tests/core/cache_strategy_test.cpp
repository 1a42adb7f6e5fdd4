// Every registered strategy, through the frame driver, on mixed navigation: the cache
// invariants hold every frame, budgets and capacity are never exceeded, EMPTY pages never
// move, plans are pure; and the registry and budget parsing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "tests/core/cache_test_support.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/cache/upload_cost.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc {
namespace {

/// Orbit, reversal, jump, zoom, aperture and focus sweeps in one trace.
Trace mixed_trace() {
  Trace t;
  t.name = "mixed";
  t.frame_rate = 25.0;
  ViewParams v;
  for (int i = 0; i < 160; ++i) {
    if (i < 40)
      v.azimuth_deg += 3.0;
    else if (i < 60)
      v.azimuth_deg -= 4.0;
    else if (i == 60)
      v.azimuth_deg += 120.0;
    else if (i < 90)
      v.distance = 3.0 - 0.05 * (i - 60), v.elevation_deg += 1.0;
    else if (i < 120)
      v.aperture = 0.1 * (i - 90);
    else
      v.focus = 0.02 * (i - 120) - 0.4, v.fov_deg = 30.0 + 0.3 * (i - 120);
    clamp_view(v);
    t.frames.push_back({i / t.frame_rate, v});
  }
  return t;
}

class CacheStrategies : public ::testing::TestWithParam<std::string> {};

TEST_P(CacheStrategies, InvariantsHoldUnderEveryBudget) {
  SyntheticSphereSpec spec;
  spec.cameras = 120;
  spec.width = 128;
  spec.page_size = 16;  // 64 pages per camera, corners EMPTY
  SyntheticSphereLightField lf(spec);
  TraceSpec session;
  session.kind = "session";
  session.frames = 80;
  session.start.aperture = 1.0;
  const std::vector<std::pair<Trace, Budget>> runs = {
      {mixed_trace(), Budget::pages(7)},
      {mixed_trace(), Budget::pages(200)},
      {mixed_trace(), Budget::bytes(20 * 1024)},
      {mixed_trace(), Budget::milliseconds(2)},
      {generate_trace(session), Budget::pages(5)},
      {generate_trace(session), Budget::milliseconds(1)}};
  for (const auto& [trace, budget] : runs) {
    auto strategy = make_strategy(GetParam());
    PageCache cache(lf.layout().page_count(), 16, 300ull * 16 * 16 * 4);
    CpuSlotPool pool(cache, lf);
    CacheFrameDriver driver(cache, lf, *strategy, budget, trace.frame_rate, &pool);
    const std::size_t limit = budget.page_limit(cache.page_bytes());
    std::vector<std::uint8_t> want(cache.page_bytes());
    for (const TraceFrame& f : trace.frames) {
      const FrameReport& r = driver.step(f.time_s, f.view);
      cache.check_invariants();
      ASSERT_LE(r.loaded, limit) << budget.to_string();
      ASSERT_LE(cache.used_slot_count(), cache.slot_count());
      ASSERT_EQ(r.loaded, driver.last_transfers().uploads.size());
      std::size_t loaded_now = 0;  // required pages uploaded this frame: neither hit nor missing
      for (const SlotAssignment& u : driver.last_transfers().uploads)
        loaded_now += std::binary_search(driver.current_pages().begin(),
                                         driver.current_pages().end(), u.page);
      ASSERT_EQ(r.hits + r.missing + r.required_empty + loaded_now, r.required);
      for (const SlotAssignment& u : driver.last_transfers().uploads) {
        ASSERT_FALSE(lf.page_is_empty(u.page)) << "EMPTY page took a slot";
        ASSERT_EQ(cache.table_entry(u.page), u.slot);  // committed
      }
      for (const PageIndex p : driver.last_plan().loads) ASSERT_FALSE(lf.page_is_empty(p));
      // A few committed slots hold exactly their page's texels.
      for (std::size_t i = 0; i < driver.current_pages().size(); i += 17) {
        const PageIndex p = driver.current_pages()[i];
        if (!cache.is_resident(p)) continue;
        lf.read_page(p, want.data());
        ASSERT_EQ(0, std::memcmp(pool.slot_texels(cache.table_entry(p)), want.data(), want.size()));
      }
    }
  }
}

TEST_P(CacheStrategies, PlanIsAPureFunctionOfItsInputs) {
  test::RingLightField lf(40, 3);
  PageCache cache(lf.layout().page_count(), 4, 50 * 64);
  auto strategy = make_strategy(GetParam());
  CacheFrameDriver driver(cache, lf, *strategy, Budget::pages(10), 25.0);
  const Trace trace = test::orbit_trace(30, 7.0);
  for (const TraceFrame& f : trace.frames) driver.step(f.time_s, f.view);
  // Plan the next frame twice from the same inputs: same plan, cache untouched.
  ViewHistory h = driver.history();
  ViewParams next = trace.frames.back().view;
  next.azimuth_deg += 7.0;
  h.push(trace.frames.back().time_s + 0.04, next);
  std::vector<PageIndex> cur;
  lf.pages_for_view(next, cur);
  StrategyInput in;
  in.history = &h;
  in.query = &lf;
  in.cache = &cache;
  in.current_pages = &cur;
  in.max_loads = 10;
  const std::vector<std::int32_t> table = cache.index_table();
  CachePlan a, b;
  strategy->plan(in, a);
  strategy->plan(in, b);
  EXPECT_EQ(a.loads, b.loads);
  EXPECT_EQ(a.evictions, b.evictions);
  EXPECT_EQ(a.evict_all, b.evict_all);
  EXPECT_EQ(cache.index_table(), table);
  EXPECT_LE(a.loads.size(), 10u);
  for (const PageIndex p : a.loads)
    EXPECT_TRUE(cache.state(p) == CacheState::NotResident ||
                (a.evict_all && cache.state(p) == CacheState::Resident));
  for (const PageIndex p : a.evictions) EXPECT_EQ(cache.state(p), CacheState::Resident);
  EXPECT_EQ(std::string(strategy->name()), GetParam());
}

TEST_P(CacheStrategies, ZeroBudgetLoadsNothing) {
  test::RingLightField lf(10, 2);
  PageCache cache(lf.layout().page_count(), 4, 8 * 64);
  auto strategy = make_strategy(GetParam());
  CacheFrameDriver driver(cache, lf, *strategy, Budget::pages(0), 25.0);
  ViewParams v;
  const FrameReport& r = driver.step(0.0, v);
  EXPECT_EQ(r.loaded, 0u);
  EXPECT_EQ(r.missing, r.required_nonempty());
  EXPECT_DOUBLE_EQ(r.missing_fraction(), r.required ? 1.0 : 0.0);
}

INSTANTIATE_TEST_SUITE_P(All, CacheStrategies, ::testing::ValuesIn(strategy_names()),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           std::string n = p.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(CacheStrategyRegistry, NamesFactoryAndHelp) {
  EXPECT_EQ(strategy_names(),
            (std::vector<std::string>{"on-demand", "lru", "lru-index", "perspective-dr",
                                      "probability", "on-demand-index"}));
  for (const std::string& n : strategy_names()) {
    EXPECT_EQ(make_strategy(n)->name(), n);
    EXPECT_NE(strategy_help().find(n + ": "), std::string::npos);
  }
  try {
    make_strategy("fifo");
    FAIL() << "unknown name accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fifo"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("probability"), std::string::npos);
  }
}

TEST(CacheFrameDriver, RejectsMismatchAndBadTimes) {
  test::RingLightField lf(10, 2);
  PageCache wrong(lf.layout().page_count() + 1, 4, 1024);
  LruStrategy lru;
  EXPECT_THROW(CacheFrameDriver(wrong, lf, lru, Budget::pages(1), 25.0), Error);
  PageCache cache(lf.layout().page_count(), 4, 1024);
  EXPECT_THROW(CacheFrameDriver(cache, lf, lru, Budget::pages(1), 0.0), Error);
  EXPECT_THROW(CacheFrameDriver(cache, lf, lru, Budget::pages(std::nan("")), 25.0), Error);
  CacheFrameDriver d(cache, lf, lru, Budget::pages(1), 25.0);
  d.step(1.0, ViewParams{});
  EXPECT_THROW(d.step(1.0, ViewParams{}), Error);
}

/// A page source whose reads fail for some pages (a damaged page store).
class FailingSource : public test::RingLightField {
 public:
  using RingLightField::RingLightField;
  void read_page(PageIndex p, std::uint8_t* dst) const override {
    if (p % 5 == 2) throw Error("page " + std::to_string(p) + " unreadable");
    RingLightField::read_page(p, dst);
  }
};

TEST(CacheFrameDriver, FailedCopiesLeaveTheCacheConsistent) {
  FailingSource lf(20, 3);
  PageCache cache(lf.layout().page_count(), 4, 30 * 64);
  CpuSlotPool pool(cache, lf);
  LruStrategy lru;
  CacheFrameDriver d(cache, lf, lru, Budget::pages(100), 25.0, &pool);
  int failures = 0;
  for (int f = 0; f < 20; ++f) {
    ViewParams v;
    v.azimuth_deg = lf.camera_azimuth(std::uint32_t(f));
    try {
      d.step(f / 25.0, v);
    } catch (const Error&) {
      ++failures;
    }
    cache.check_invariants();  // no slot stays LOADING, none leaks
    for (PageIndex p = 0; p < cache.page_count(); ++p)
      ASSERT_NE(cache.state(p), CacheState::Loading);
  }
  EXPECT_GT(failures, 0);
}

TEST(CacheBudget, ParsesUnitsAndRejectsNonsense) {
  EXPECT_EQ(Budget::parse("64").unit, Budget::Unit::Pages);
  EXPECT_EQ(Budget::parse("64pages").amount, 64.0);
  EXPECT_EQ(Budget::parse("512KB").amount, 512.0 * 1024);
  EXPECT_EQ(Budget::parse("4MB").unit, Budget::Unit::Bytes);
  EXPECT_EQ(Budget::parse("4mb").amount, 4.0 * 1024 * 1024);
  EXPECT_EQ(Budget::parse("2.5ms").unit, Budget::Unit::Milliseconds);
  EXPECT_EQ(Budget::parse("2.5ms").amount, 2.5);
  EXPECT_TRUE(Budget::parse("8MB").deterministic());
  EXPECT_FALSE(Budget::parse("8ms").deterministic());
  EXPECT_EQ(Budget::parse("1MB").page_limit(16384), 64u);
  EXPECT_EQ(Budget::parse("100KB").page_limit(16384), 6u);
  for (const char* bad : {"", "ms", "-3", "3.5pages", "5 parsecs", "nan", "inf"})
    EXPECT_THROW(Budget::parse(bad), Error) << bad;
  for (const char* text : {"64pages", "524288B", "5ms"})
    EXPECT_EQ(Budget::parse(Budget::parse(text).to_string()).to_string(), text);
  EXPECT_EQ(parse_byte_size("256MB"), 256ull << 20);
  EXPECT_EQ(parse_byte_size("2GB"), 2ull << 30);
  EXPECT_EQ(parse_byte_size("4096"), 4096u);
  EXPECT_THROW(parse_byte_size("12 pages"), Error);
  EXPECT_THROW(parse_byte_size("-1MB"), Error);
}

TEST(CacheBudget, NumbersAreDecimalAndBounded) {
  // strtod would read these as 16 pages / 16 ms.
  for (const char* bad : {"0x10", "0x10ms", "0X1p4", "infms", "nanpages", "1e13ms", "1e20pages"})
    EXPECT_THROW(Budget::parse(bad), Error) << bad;
  try {
    Budget::parse("1e13ms");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hours per frame"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Budget::parse("1e3").amount, 1000.0);
  EXPECT_EQ(Budget::parse("86400000ms").amount, Budget::kMaxMilliseconds);
  EXPECT_EQ(Budget::parse(".5ms").amount, 0.5);
  EXPECT_THROW(parse_byte_size("0x100MB"), Error);
  EXPECT_THROW(parse_decimal("12abc", "x"), Error);
  EXPECT_EQ(parse_decimal("2.5e1", "x"), 25.0);
}

TEST(CacheBudget, ByteBudgetBelowOnePageIsRefused) {
  const Budget one = Budget::parse("1B");
  EXPECT_EQ(one.page_limit(16384), 0u);  // what it silently meant
  try {
    one.check_fits_a_page(16384);
    FAIL() << "1B accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("less than one page (16384 bytes)"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(Budget::parse("16KB").check_fits_a_page(16384));
  EXPECT_NO_THROW(Budget::parse("0B").check_fits_a_page(16384));  // none, on purpose
  EXPECT_NO_THROW(Budget::parse("0pages").check_fits_a_page(16384));
  EXPECT_NO_THROW(Budget::parse("1ms").check_fits_a_page(16384));
}

TEST(CacheFrameDriver, HugeTimeBudgetIsNoDeadline) {
  // 1e13 ms used to overflow the deadline's duration cast into the past: zero loads.
  test::RingLightField lf(10, 4);
  PageCache cache(lf.layout().page_count(), 4, 1 << 20);
  LruStrategy lru;
  CacheFrameDriver d(cache, lf, lru, Budget::milliseconds(1e13), 25.0);
  ViewParams v;
  v.aperture = 1.0;
  const FrameReport& r = d.step(0.0, v);
  EXPECT_GT(r.required, 0u);
  EXPECT_EQ(r.loaded, r.required);
  EXPECT_EQ(r.missing, 0u);
}

TEST(CacheFrameDriver, ModelledUploadCostIsChargedToTheBudget) {
  test::RingLightField lf(20, 8);
  PageCache cache(lf.layout().page_count(), 4, 1 << 20);
  LruStrategy lru;
  // 10 ms per batch of 8 pages (modelled): a 25 ms budget stops after 3 batches.
  UploadCostModel slow;
  slow.gbps = 1e3;
  slow.latency_us = 10000.0;
  EXPECT_NEAR(slow.batch_ms(8, 64), 10.0, 1e-3);
  CacheFrameDriver d(cache, lf, lru, Budget::milliseconds(25.0), 25.0);
  d.set_upload_cost(slow);
  ViewParams v;
  v.aperture = 2.0;
  const FrameReport& r = d.step(0.0, v);
  EXPECT_GT(r.required, 24u);
  EXPECT_EQ(r.loaded, 24u);
  EXPECT_NEAR(r.modelled_upload_ms, 30.0, 1e-3);
  EXPECT_GE(r.upload_ms, r.modelled_upload_ms);
  EXPECT_EQ(UploadCostModel::parse("pcie").to_string(), "pcie:55,3");
  EXPECT_FALSE(UploadCostModel::parse("cpu").modelled());
  for (const char* bad : {"gpu", "pcie:", "pcie:0,1", "pcie:10", "pcie:0x10,1", "pcie:10,-1"})
    EXPECT_THROW(UploadCostModel::parse(bad), Error) << bad;
}

TEST_P(CacheStrategies, ExtremeFrameTimesPlanFiniteViews) {
  // Frames 1e-300 s apart, or a last frame at 1e308 s, made dead reckoning extrapolate
  // infinite velocities into non-finite views (an internal check of page testing failed).
  SyntheticSphereSpec spec;
  spec.cameras = 60;
  spec.width = 64;
  spec.page_size = 16;
  SyntheticSphereLightField lf(spec);
  for (int variant = 0; variant < 2; ++variant) {
    PageCache cache(lf.layout().page_count(), spec.page_size, 64 * 1024);
    auto strategy = make_strategy(GetParam());
    CacheFrameDriver d(cache, lf, *strategy, Budget::pages(16), 25.0);
    ViewParams v;
    v.aperture = 1.0;
    for (int i = 0; i < 6; ++i) {
      v.azimuth_deg += 7.0 * (i % 2 ? 1 : -2);
      v.distance = 3.0 + 0.5 * (i % 3);
      const double t = variant == 0 ? (i + 1) * 1e-300 : (i < 5 ? i * 0.04 : 1e308);
      ASSERT_NO_THROW(d.step(t, v)) << "variant " << variant << " frame " << i;
      cache.check_invariants();
    }
  }
}

}  // namespace
}  // namespace lfc
