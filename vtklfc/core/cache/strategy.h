// Caching strategies (DESIGN.md §3, paper sec. 3.2): each frame, a strategy looks at the
// parameter history, the cache state and the budget and says which pages to load (highest
// priority first) and which resident pages may be evicted to make room (first candidate
// first). It never changes the cache: CacheFrameDriver applies the plan, so a strategy is a
// pure function of its inputs (plus scratch buffers it reuses) and is unit-testable.
// Strategies are created by name from a registry (`--strategy probability`).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/cache/dead_reckoning.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/view_page_query.h"

namespace lfc {

/// Everything a strategy may look at for one frame.
struct StrategyInput {
  const ViewHistory* history = nullptr;  ///< newest last; back(0) is the current frame
  const ViewPageQuery* query = nullptr;
  const PageCache* cache = nullptr;
  /// pages_for_view(current view): the pages this frame renders from (sorted, unique).
  const std::vector<PageIndex>* current_pages = nullptr;
  /// Loads beyond this count cannot happen this frame (deterministic budget: exact; a
  /// wall-clock budget: an upper estimate). Planning more is wasted work, not an error.
  std::size_t max_loads = 0;
  double frame_rate = 25.0;  ///< constant frame rate: t_f = f / frame_rate
};

/// A strategy's answer for one frame.
struct CachePlan {
  /// Pages to load, highest priority first; each NOT_RESIDENT (not EMPTY) at plan time.
  std::vector<PageIndex> loads;
  std::vector<float> load_priority;  ///< same length as loads (stored in the slot metadata)
  /// Eviction candidates, first evicted first; each RESIDENT at plan time and none of them
  /// worth more than the loads they make room for. Evicted only as slots are needed.
  std::vector<PageIndex> evictions;
  /// Evict every resident page before loading (on-demand: nothing is reused).
  bool evict_all = false;
  // Statistics of the plan step (for the benchmark's timing table).
  std::uint32_t page_tests = 0;  ///< pages_for_view calls the strategy made itself
  double page_test_ms = 0.0;     ///< time spent in those calls
  double integrate_ms = 0.0;  ///< probability integration (summing, normalizing) or ray weighting
  // Planning ahead (ProbabilitySettings::plan_ahead): the forecast made on the worker.
  bool forecast_used = false;  ///< this plan merged a forecast made for this frame
  bool forecast_late = false;  ///< a forecast was due but not ready: the fallback planned
  double forecast_ms = 0.0;    ///< worker time of the forecast used (off the critical path)
  std::uint32_t forecast_page_tests = 0;  ///< page tests the forecast ran (cells not cached)
  std::uint32_t forecast_cell_hits = 0;   ///< parameter sets answered from the cell cache

  void clear() {
    loads.clear();
    load_priority.clear();
    evictions.clear();
    evict_all = false;
    page_tests = 0;
    page_test_ms = 0.0;
    integrate_ms = 0.0;
    forecast_used = forecast_late = false;
    forecast_ms = 0.0;
    forecast_page_tests = forecast_cell_hits = 0;
  }
};

class CacheStrategy {
 public:
  virtual ~CacheStrategy() = default;
  virtual const char* name() const = 0;
  /// Fills `plan` (cleared first) for the current frame described by `in`.
  virtual void plan(const StrategyInput& in, CachePlan& plan) = 0;
  /// A strategy that plans the coming frames on a worker waits here, at most until
  /// `until`, for the forecast of the frame about to start. CacheFrameDriver calls it
  /// before the frame's clock starts (the idle time between frames; see
  /// set_frame_pacing). Default: nothing to wait for.
  virtual void await_forecast(std::chrono::steady_clock::time_point until) { (void)until; }
  /// Called by CacheFrameDriver after the frame's cache work, outside its timed parts (the
  /// StrategyInput of the last plan is still valid): where a planning worker is woken, so
  /// that waking it cannot preempt the frame. Default: nothing.
  virtual void end_frame() {}
};

/// Settings of the dead-reckoning strategies (probability, perspective-dr); defaults are
/// documented in README.md.
struct ProbabilitySettings {
  int future_frames = 8;    ///< n: predictions at f = 1..n, p(f) = 1/2^f
  int neighbour_steps = 2;  ///< m: neighbours at +-1..+-m steps, p = 1/2^|k| (0: none)
  double dead_reckoning_weight = 1.0;
  /// Neighbourhood step width per parameter (azimuth, elevation, distance, fov, focus, aperture).
  double step[ViewParams::kCount] = {3.0, 3.0, 0.1, 2.0, 0.1, 0.5};
  /// Neighbourhood weight per parameter; 0 disables that parameter's neighbourhood.
  double neighbour_weight[ViewParams::kCount] = {0.5, 0.5, 0.25, 0.25, 0.25, 0.25};
  /// Plan ahead (page unit only): after each frame a worker forecasts the next frame's
  /// prefetch from the history so far, on parameter sets snapped to cells one step wide
  /// whose page tests are cached; the frame itself only merges the forecast with its own
  /// pages. A forecast not ready when its frame starts is skipped: that frame plans like
  /// lru (its own misses, heaviest first). Off: everything on the frame's critical path,
  /// deterministic.
  bool plan_ahead = false;
  /// Page tests of parameter cells the plan-ahead worker keeps (least recently used go).
  int forecast_cells = 512;
  /// Resident pages read or loaded in the last this many frames that the plan does not
  /// score are displaced only by the current frame's own pages, never by prefetch: a view
  /// seen a few seconds ago is likelier to come back than a neighbour's page is to be
  /// needed (the jump trace's revisits, docs/strategies.md). 0: prefetch displaces them
  /// too, least recently used first.
  int keep_seen_frames = 250;
};

struct StrategySettings {
  ProbabilitySettings probability;
  /// perspective-dr: dead reckoning horizon (its neighbourhood is always off).
  int perspective_future_frames = 8;
};

/// Creates the strategy registered as `name`; throws lfc::Error listing the known names.
std::unique_ptr<CacheStrategy> make_strategy(const std::string& name,
                                             const StrategySettings& settings = {});
/// Registered names in a fixed order: on-demand, lru, lru-index, perspective-dr,
/// probability, on-demand-index.
const std::vector<std::string>& strategy_names();
/// One line per strategy: "name: description" (for help text).
std::string strategy_help();

}  // namespace lfc
