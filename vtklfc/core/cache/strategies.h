// The four caching strategies of DESIGN.md §3 as concrete types (normally created by name
// through make_strategy in strategy.h; tests construct them directly to look inside).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "vtklfc/core/cache/strategy.h"

namespace lfc {

/// In which order the current-frame strategies load a frame's missing pages: heaviest
/// estimated ray weight first (ViewPageQuery::page_ray_weights; ties in page order), as the
/// probability strategies effectively do, or plain page order (the first versions,
/// registered as "lru-index" and "on-demand-index" so the difference stays measurable).
enum class LoadOrder { RayWeight, PageOrder };

/// Sorts `pages` by descending estimated ray weight in `view` (stable: page order among
/// equals). `weights` is scratch.
void order_by_ray_weight(const ViewPageQuery& query, const ViewParams& view,
                         std::vector<PageIndex>& pages, std::vector<float>& weights);

/// on-demand: every required page is uploaded again every frame, nothing is reused; what
/// does not fit the budget is missing.
class OnDemandStrategy : public CacheStrategy {
 public:
  explicit OnDemandStrategy(LoadOrder order = LoadOrder::RayWeight, const char* name = "on-demand")
      : order_(order), name_(name) {}
  const char* name() const override { return name_; }
  void plan(const StrategyInput& in, CachePlan& plan) override;

 private:
  LoadOrder order_;
  const char* name_;
  std::vector<PageIndex> pages_;
  std::vector<float> weights_;
};

/// lru (sec. 3.2.1): load the missing required pages; evict the least recently used
/// resident pages that the current frame does not read.
class LruStrategy : public CacheStrategy {
 public:
  explicit LruStrategy(LoadOrder order = LoadOrder::RayWeight, const char* name = "lru")
      : order_(order), name_(name) {}
  const char* name() const override { return name_; }
  void plan(const StrategyInput& in, CachePlan& plan) override;

 private:
  LoadOrder order_;
  const char* name_;
  std::vector<float> weights_;
  struct Victim {
    std::uint64_t last_use;
    PageIndex page;
  };
  std::vector<std::uint32_t> slot_mark_;  // per slot: epoch when the current frame reads it
  std::uint32_t epoch_ = 0;
  std::vector<PageIndex> missing_;
  std::vector<Victim> victims_;
};

/// probability (sec. 3.2.2) and, with Unit::Camera and no neighbourhood, perspective dead
/// reckoning ([BEA*08]): page (or camera) probabilities from dead-reckoned future parameter
/// sets and parameter neighbourhoods, summed and normalized; the current frame's pages (or
/// cameras) form the top tier. Loads the most probable non-resident pages, evicting the
/// least probable resident ones (LRU among equals) while that trades up; resident pages it
/// does not score but a frame saw within keep_seen_frames give way only to current pages.
class ForecastWorker;
struct Forecast;

class ProbabilityStrategy : public CacheStrategy {
 public:
  enum class Unit { Page, Camera };
  explicit ProbabilityStrategy(const ProbabilitySettings& settings, Unit unit = Unit::Page,
                               const char* name = "probability");
  ~ProbabilityStrategy() override;
  const char* name() const override { return name_; }
  void plan(const StrategyInput& in, CachePlan& plan) override;
  void await_forecast(std::chrono::steady_clock::time_point until) override;
  void end_frame() override;

  const ProbabilitySettings& settings() const { return settings_; }
  // Introspection of the last plan (tests; cheap).
  /// Pages that received probability in the last plan, in no particular order.
  const std::vector<PageIndex>& scored_pages() const { return scored_; }
  /// Normalized probability of `page` in the last plan (0 when not scored). In camera
  /// mode every page of a camera carries the camera's probability (normalized over cameras).
  float probability(PageIndex page) const;
  /// True when `page` (camera mode: its camera) is read by the current frame.
  bool in_current_tier(PageIndex page) const;

 private:
  struct Ranked {
    std::uint64_t key;  // tier | probability bits | tie-break: larger ranks higher
    std::uint32_t id;   // page (candidates) or slot (victims)
  };
  struct Score {
    float prob;           // valid where (stamp >> 1) == epoch_
    std::uint32_t stamp;  // epoch << 1 | current tier
  };
  void size_buffers(const StrategyInput& in);  // per-page and per-slot arrays, on a change
  void begin(const StrategyInput& in);
  void add_pages(const std::vector<PageIndex>& pages, float weight, bool current);
  void add_cameras(const PageLayout& layout, const std::vector<PageIndex>& pages, float weight,
                   bool current);
  /// Adds a parameter set with its weight to this frame's page tests.
  void queue(const StrategyInput& in, const ViewParams& view, float weight);
  /// Page-tests the queued sets (one batch) and adds their pages with their weights.
  void test_and_add(const StrategyInput& in, CachePlan& plan);
  void normalize_and_expand(const PageLayout& layout);
  void select(const StrategyInput& in, CachePlan& plan);
  std::uint32_t rank_bits(PageIndex page) const;  // tier << 31 | probability bits (31)
  /// A starved frame (more current misses than it can load): the current tier's misses
  /// rank by estimated ray weight (page_ray_weights; their total probability is kept), as
  /// lru orders them, so the frame itself misses no more ray weight than under lru.
  void weight_starved_tier(const StrategyInput& in, CachePlan& plan);
  /// plan_ahead: merge this frame's forecast (or fall back to lru), request the next.
  void plan_with_forecast(const StrategyInput& in, CachePlan& plan);

  ProbabilitySettings settings_;
  Unit unit_;
  const char* name_;
  std::uint32_t epoch_ = 0;
  std::vector<Score> score_;  // per page (one cache line per access, not two arrays)
  std::vector<PageIndex> scored_;
  std::vector<float> cam_prob_;  // camera mode
  std::vector<std::uint32_t> cam_stamp_;
  std::vector<std::uint32_t> cams_;
  struct Queued {
    float weight;
    int view;  // index into views_, or -1: the current view's pages
  };
  std::vector<ViewParams> views_;  // this frame's parameter sets to test (no repeats in a row)
  std::vector<Queued> queued_;     // every parameter set in order, with its weight
  std::vector<std::vector<PageIndex>> tested_;  // pages of views_[i]
  std::vector<Ranked> cand_;
  std::vector<Ranked> victims_;
  std::vector<std::uint32_t> slot_rank_;   // per slot: rank bits of its page this frame
  std::vector<std::uint32_t> slot_stamp_;  // per slot: epoch_ when slot_rank_ is valid
  // plan_ahead
  std::unique_ptr<ForecastWorker> worker_;
  std::unique_ptr<Forecast> forecast_;
  LruStrategy fallback_;
  std::uint64_t frames_planned_ = 0;
  StrategyInput last_in_;  // the last plan's input, for end_frame's request
  std::vector<PageIndex> missing_current_;
  std::vector<float> ray_weight_;
  bool request_due_ = false;
};

}  // namespace lfc
