// The strategy benchmark (paper sec. 6, fig. 9): replays one navigation trace at a constant
// frame rate through each caching strategy under the same budget and cache size, and
// records per frame the degradation, pages loaded, hit rate and strategy time. The
// text outputs (CSV, markdown, JSON) are built here; the CLI writes them atomically.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/trace/trace.h"

namespace lfc {

/// How much of a frame is not rendered at full resolution (0 complete .. 1 nothing).
class DegradationMeter {
 public:
  virtual ~DegradationMeter() = default;
  /// Column name in the outputs, e.g. "missing_page_fraction".
  virtual const char* metric_name() const = 0;
  /// Degradation of the frame the driver just ran for `view`.
  virtual double measure(const ViewParams& view, const PageCache& cache,
                         const CacheFrameDriver& driver) = 0;
};

/// Stand-in until ray sampling provides the missing ray contribution: the fraction of the
/// frame's required non-empty pages that are not resident (unweighted by rays).
class MissingPageFraction : public DegradationMeter {
 public:
  const char* metric_name() const override { return "missing_page_fraction"; }
  double measure(const ViewParams&, const PageCache&, const CacheFrameDriver& driver) override {
    return driver.last_report().missing_fraction();
  }
};

struct StrategyBenchConfig {
  std::vector<std::string> strategies;  ///< empty: every registered strategy
  Budget budget = Budget::pages(64);
  std::uint64_t cache_bytes = 256ull << 20;
  StrategySettings settings;
  double frame_rate = 0.0;  ///< 0: the trace's frame rate
  /// Copy texels from the page source into a CPU slot pool (realistic upload cost);
  /// false: bookkeeping only. Ignored when there is no page source.
  bool copy_texels = true;
  /// What an upload costs under a time budget (the backend studied).
  UploadCostModel upload_cost;
  /// probability plans ahead on a worker and frames follow at the trace's pace (the idle
  /// time between frames is the worker's): Auto = on for time budgets only, so page
  /// budgets stay deterministic.
  enum class PlanAhead { Auto, On, Off };
  PlanAhead plan_ahead = PlanAhead::Auto;
  /// The slot uploader of each strategy's run (another backend: the CUDA device cache);
  /// empty: CpuSlotPool. Called with the fresh cache and the page source.
  using UploaderFactory =
      std::function<std::unique_ptr<SlotUploader>(PageCache& cache, const PageSource& source)>;
  UploaderFactory make_uploader;
  std::string backend = "cpu";  ///< named in the outputs
};

struct BenchFrame {
  std::size_t index = 0;
  double time_s = 0.0;
  double degradation = 0.0;
  FrameReport report;
  std::uint32_t forecast_page_tests = 0;  ///< CachePlan::forecast_page_tests
};

struct BenchSummary {
  double mean_degradation = 0.0;
  double worst_degradation = 0.0;
  double p95_degradation = 0.0;  ///< nearest rank
  double mean_hit_rate = 0.0;
  std::uint64_t pages_loaded = 0;
  double mean_strategy_ms = 0.0, max_strategy_ms = 0.0;
  /// Medians over the frames (robust to the odd preempted frame on a busy machine).
  double median_strategy_ms = 0.0, median_page_test_ms = 0.0, median_integrate_ms = 0.0;
  double median_select_ms = 0.0, median_upload_ms = 0.0;
  double mean_page_test_ms = 0.0, mean_integrate_ms = 0.0, mean_select_ms = 0.0;
  double mean_upload_ms = 0.0;
  double mean_page_tests = 0.0;
  /// The strategy's critical path per frame (page tests + integration + selection):
  /// median, 99th percentile (nearest rank), max.
  double p99_strategy_ms = 0.0;
  /// The frame's own time (strategy + uploads, what a time budget charges).
  double median_frame_ms = 0.0, p99_frame_ms = 0.0, max_frame_ms = 0.0;
  /// Planning ahead: frames that merged a forecast, frames whose forecast was late, and
  /// the worker's time per forecast (median, p99, max over the forecasts used).
  std::uint64_t forecast_frames = 0, late_frames = 0;
  double median_forecast_ms = 0.0, p99_forecast_ms = 0.0, max_forecast_ms = 0.0;
  double mean_forecast_page_tests = 0.0;  ///< per forecast used (cells not cached)
};

struct StrategyBenchRun {
  std::string strategy;
  std::vector<BenchFrame> frames;
  BenchSummary summary;
};

struct StrategyBenchResult {
  std::string metric;  ///< the DegradationMeter's name
  std::string trace_name;
  std::string light_field;  ///< description of the light field
  Budget budget;
  double frame_rate = 0.0;
  std::uint64_t cache_bytes = 0;
  std::int32_t slots = 0;
  PageIndex page_count = 0;
  std::uint64_t page_bytes = 0;
  std::string upload_cost;  ///< UploadCostModel::to_string()
  std::string backend = "cpu";
  bool plan_ahead = false;  ///< probability planned ahead, frames paced
  std::vector<StrategyBenchRun> runs;
};

/// Runs every configured strategy over `trace` with a fresh cache each. `source` may be
/// null (bookkeeping only); `meter` null means MissingPageFraction.
StrategyBenchResult run_strategy_bench(const ViewPageQuery& query, const PageSource* source,
                                       const Trace& trace, const StrategyBenchConfig& config,
                                       DegradationMeter* meter = nullptr,
                                       const std::string& light_field_name = "");

BenchSummary summarize(const std::vector<BenchFrame>& frames);

/// Per frame and strategy, only values that a deterministic budget reproduces exactly:
/// strategy,frame,time_s,<metric>,required,required_empty,hits,hit_rate,missing,loaded,evicted.
std::string bench_frames_csv(const StrategyBenchResult& result);
/// Per frame and strategy timings (vary run to run): page tests, page-test, select, upload ms.
std::string bench_timings_csv(const StrategyBenchResult& result);
/// Summary table (mean, worst, p95 degradation, hit rate, loads, strategy time) as markdown.
std::string bench_summary_markdown(const StrategyBenchResult& result);
std::string bench_summary_json(const StrategyBenchResult& result);

}  // namespace lfc
