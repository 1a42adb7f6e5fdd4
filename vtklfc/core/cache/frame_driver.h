// One frame of cache work, in the fixed order of README.md: page test of the current view,
// strategy plan, evictions and loads under the frame's budget (texel copies through a
// SlotUploader), commit, LRU stamps of what the frame reads. The single writer of the
// PageCache; the benchmark, the CPU renderer and (later) the CUDA device cache drive the
// cache through it, so they all see the same bookkeeping.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/cache/upload_cost.h"

namespace lfc {

/// What one frame did; counts are pages.
struct FrameReport {
  std::uint64_t frame = 0;
  std::uint32_t required = 0;        ///< pages_for_view(current view)
  std::uint32_t required_empty = 0;  ///< of those, EMPTY (always available, never loaded)
  std::uint32_t hits = 0;     ///< required non-empty pages served by the cache, not uploaded now
  std::uint32_t missing = 0;  ///< required non-empty pages not resident after the loads
  std::uint32_t loaded = 0;
  std::uint32_t evicted = 0;
  std::uint32_t planned = 0;     ///< loads the strategy asked for
  std::uint32_t page_tests = 0;  ///< pages_for_view calls: 1 (current) + the strategy's
  double page_test_ms = 0.0;     ///< time in those calls
  double integrate_ms = 0.0;     ///< strategy: probability integration (summing, normalizing)
  double select_ms = 0.0;        ///< strategy: everything else (ranking, partial selection, plan)
  double upload_ms = 0.0;        ///< evictions, texel copies and commits (measured + modelled)
  double modelled_upload_ms = 0.0;  ///< of upload_ms, the UploadCostModel's transfer time
  bool forecast_used = false;       ///< CachePlan::forecast_used
  bool forecast_late = false;       ///< CachePlan::forecast_late
  double forecast_ms = 0.0;         ///< worker time of the forecast used (not on this frame)
  double forecast_wait_ms = 0.0;    ///< idle time before the frame spent waiting for it
  /// Planned loads skipped because their page has not been rendered yet (they are handed
  /// to the idle-time renderer: unrendered_ranked()).
  std::uint32_t not_rendered = 0;

  std::uint32_t required_nonempty() const { return required - required_empty; }
  /// Fraction of required non-empty pages served by the cache without an upload this frame
  /// (1 if none).
  double hit_rate() const { return required_nonempty() ? double(hits) / required_nonempty() : 1.0; }
  /// Fraction of required non-empty pages missing after the loads (0 if none).
  double missing_fraction() const {
    return required_nonempty() ? double(missing) / required_nonempty() : 0.0;
  }
  double strategy_ms() const { return page_test_ms + integrate_ms + select_ms; }
  /// The frame's own time: what a wall-clock budget charges.
  double frame_ms() const { return strategy_ms() + upload_ms; }
};

class CacheFrameDriver {
 public:
  /// `uploader` may be null (bookkeeping only: loads commit at once, no texels move).
  CacheFrameDriver(PageCache& cache, const ViewPageQuery& query, CacheStrategy& strategy,
                   const Budget& budget, double frame_rate, SlotUploader* uploader = nullptr);

  /// Time budgets: the cost of an upload on the backend studied (default: the measured
  /// copy alone, the CPU backend).
  void set_upload_cost(const UploadCostModel& model) { upload_cost_ = model; }
  /// Replays at the trace's pace: a frame starts no earlier than the previous one plus
  /// the frame interval, so a strategy planning ahead gets the idle time a display at that
  /// rate would leave it (await_forecast). Off (default): frames follow at once.
  void set_frame_pacing(bool on) { pacing_ = on; }

  /// Runs one frame for the view shown at time_s (strictly increasing).
  const FrameReport& step(double time_s, const ViewParams& view);

  const FrameReport& last_report() const { return report_; }
  const CachePlan& last_plan() const { return plan_; }
  /// The frame's explicit (page, slot) evictions and uploads, for a device mirror.
  const FrameTransfers& last_transfers() const { return cache_.transfers(); }
  /// pages_for_view of the last frame's view.
  const std::vector<PageIndex>& current_pages() const { return current_; }
  const ViewHistory& history() const { return history_; }

  // -- pages that do not exist yet (the engine renders them at idle time).
  /// Loads are checked against `source->page_rendered()`: a planned page that has not been
  /// rendered is not loaded (it costs no budget) but collected, in plan order, for the
  /// idle-time renderer. `extra_plan` is added to the strategy's max_loads, so that its
  /// ranking reaches beyond what this frame can upload (the idle renderer's queue).
  /// Null source: every page exists (the default).
  void set_render_source(const PageSource* source, std::size_t extra_plan);
  /// The last frame's planned pages that have not been rendered, highest rank first.
  const std::vector<PageIndex>& unrendered_ranked() const { return unrendered_; }
  /// A page rendered (outside a frame) turned out EMPTY: NOT_RESIDENT -> EMPTY.
  void page_rendered_empty(PageIndex page);
  /// Loads rendered pages outside a frame's budget (idle time pays for them), into free
  /// slots first, then in place of the last plan's eviction candidates that are still
  /// resident and not read by the last frame. Returns the pages loaded; the rest stay
  /// NOT_RESIDENT (the next frames' plans decide). Pages not NOT_RESIDENT are skipped.
  std::size_t load_outside_frame(const PageIndex* pages, std::size_t count);

 private:
  std::size_t max_loads_hint() const;

  PageCache& cache_;
  const ViewPageQuery& query_;
  CacheStrategy& strategy_;
  Budget budget_;
  double frame_rate_;
  SlotUploader* uploader_;
  ViewHistory history_;
  std::vector<PageIndex> current_;
  CachePlan plan_;
  FrameReport report_;
  std::uint64_t frame_ = 0;
  double ms_per_page_ = 0.0;  // running estimate for wall-clock budgets
  std::vector<SlotAssignment> batch_;
  UploadCostModel upload_cost_;
  bool pacing_ = false;
  std::chrono::steady_clock::time_point last_start_{};
  double last_time_s_ = 0.0;
  const PageSource* render_source_ = nullptr;
  std::size_t extra_plan_ = 0;
  std::vector<PageIndex> unrendered_;
  std::size_t idle_victim_ = 0;  // next of plan_.evictions that load_outside_frame may take
};

}  // namespace lfc
