// The strategy benchmark on a light field read back from a store folder (what
// `lfcvr bench strategies --lf DIR` runs): EMPTY pages from the store never take a slot,
// loaded slots hold the stored texels, and the comparison holds with ray weights.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "bench/cache/bench_light_field.h"
#include "bench/cache/strategy_bench.h"
#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/page_store_source.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/io/lightfield_store.h"

namespace lfc {
namespace {

namespace fs = std::filesystem;

/// A stored light field: every page rendered, corner tiles EMPTY, texels a page pattern.
fs::path write_store() {
  VolumeGrid g;
  g.nx = g.ny = g.nz = 64;
  LightFieldSpec spec;
  spec.camera_count = 48;
  spec.texel_size = 1.0;
  spec.page_size = 16;
  const LightField lf = build_light_field(g, spec);
  PageStore pages(lf.layout());
  FallbackLightField fallback(lf);
  std::vector<std::uint8_t> texels(pages.page_bytes());
  for (PageIndex p = 0; p < lf.layout().page_count(); ++p) {
    const PageId id = lf.layout().id(p);
    const CameraPages& cam = lf.layout().camera(id.camera);
    const bool corner = (id.tile_x == 0 || id.tile_x + 1 == cam.tiles_x) &&
                        (id.tile_y == 0 || id.tile_y + 1 == cam.tiles_y);
    if (corner) {
      pages.put_empty(p);
      continue;
    }
    for (std::size_t i = 0; i < texels.size(); ++i) texels[i] = std::uint8_t(p * 7u + i);
    texels[3] = 255;  // some alpha: not EMPTY
    pages.put(p, texels.data());
  }
  const fs::path dir =
      fs::temp_directory_path() / ("lfc_cache_store_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  io::write_light_field_store(dir.string(), lf, pages, fallback, {"test", "0"});
  return dir;
}

TEST(CacheBenchStore, StrategiesOnAStoredLightField) {
  const fs::path dir = write_store();
  const io::StoredLightField stored = io::read_light_field_store(dir.string());
  fs::remove_all(dir);
  const LightField& lf = stored.light_field;
  ASSERT_GT(stored.pages.empty_count(), 0u);
  const LightFieldPageQuery query(lf, 64, 36, 16);
  const PageStoreSource source(stored.pages);
  RayContributionMeter meter(lf, 64, 36);

  TraceSpec ts;
  ts.kind = "session";
  ts.frames = 60;
  ts.start.aperture = 1.0;
  const Trace trace = generate_trace(ts);
  StrategyBenchConfig cfg;
  cfg.budget = Budget::pages(6);
  cfg.cache_bytes = 120ull * 16 * 16 * 4;
  const StrategyBenchResult r = run_strategy_bench(query, &source, trace, cfg, &meter, "store");
  double on_demand = 0.0;
  for (const StrategyBenchRun& run : r.runs) {
    if (run.strategy == "on-demand") on_demand = run.summary.mean_degradation;
    std::uint64_t empty_required = 0;
    for (const BenchFrame& f : run.frames) {
      empty_required += f.report.required_empty;
      if (f.report.missing == 0) {
        EXPECT_EQ(f.degradation, 0.0) << run.strategy << " frame " << f.index;
      }
    }
    EXPECT_GT(empty_required, 0u) << "the views read EMPTY pages";
  }
  for (const StrategyBenchRun& run : r.runs)
    if (run.strategy.rfind("on-demand", 0) != 0) {  // both on-demand orders are the floor
      EXPECT_LT(run.summary.mean_degradation, on_demand) << run.strategy;
    }
}

TEST(CacheBenchStore, SlotsHoldStoredTexelsAndEmptyPagesNeverLoad) {
  const fs::path dir = write_store();
  const io::StoredLightField stored = io::read_light_field_store(dir.string());
  fs::remove_all(dir);
  const LightField& lf = stored.light_field;
  const LightFieldPageQuery query(lf, 64, 36, 16);
  const PageStoreSource source(stored.pages);
  PageCache cache(lf.layout().page_count(), lf.page_size(), 200ull * 16 * 16 * 4);
  CpuSlotPool pool(cache, source);
  ProbabilityStrategy strategy{ProbabilitySettings{}};
  CacheFrameDriver driver(cache, query, strategy, Budget::pages(40), 25.0, &pool);
  TraceSpec ts;
  ts.kind = "orbit";
  ts.frames = 30;
  ts.speed = 90.0;
  for (const TraceFrame& f : generate_trace(ts).frames) {
    driver.step(f.time_s, f.view);
    cache.check_invariants();
    for (const SlotAssignment& u : driver.last_transfers().uploads) {
      ASSERT_EQ(stored.pages.state(u.page), PageState::Stored)
          << "EMPTY page " << u.page << " loaded";
      ASSERT_EQ(0, std::memcmp(pool.slot_texels(u.slot), stored.pages.texels(u.page),
                               stored.pages.page_bytes()));
    }
  }
  for (PageIndex p = 0; p < lf.layout().page_count(); ++p)
    if (stored.pages.state(p) == PageState::Empty) {
      ASSERT_EQ(cache.table_entry(p), kEmptyPage);
    }
}

}  // namespace
}  // namespace lfc
