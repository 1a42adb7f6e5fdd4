#include <algorithm>
#include <chrono>
#include <numeric>

#include "vtklfc/core/cache/strategies.h"

namespace lfc {

void order_by_ray_weight(const ViewPageQuery& query, const ViewParams& view,
                         std::vector<PageIndex>& pages, std::vector<float>& weights) {
  if (pages.size() < 2) return;
  std::vector<PageIndex> sorted(pages);
  std::sort(sorted.begin(), sorted.end());
  query.page_ray_weights(view, sorted, weights);
  // Ranks sort as integers: (weight bits) descending, then page ascending.
  std::vector<std::uint32_t> order(sorted.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return weights[a] > weights[b]; });
  for (std::size_t i = 0; i < order.size(); ++i) pages[i] = sorted[order[i]];
}

void OnDemandStrategy::plan(const StrategyInput& in, CachePlan& plan) {
  plan.clear();
  const PageCache& cache = *in.cache;
  // No reuse: whatever the last frame uploaded is overwritten, so every required page is
  // uploaded again, heaviest first (or in page order), until the budget (or the cache) is
  // exhausted.
  plan.evict_all = true;
  const std::size_t limit = std::min<std::size_t>(in.max_loads, std::size_t(cache.slot_count()));
  pages_.clear();
  for (const PageIndex p : *in.current_pages) {
    const CacheState s = cache.state(p);
    if (s == CacheState::NotResident || s == CacheState::Resident) pages_.push_back(p);
  }
  if (order_ == LoadOrder::RayWeight && pages_.size() > limit) {  // starved: see lru
    const auto t0 = std::chrono::steady_clock::now();
    order_by_ray_weight(*in.query, in.history->back().view, pages_, weights_);
    plan.integrate_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  if (pages_.size() > limit) pages_.resize(limit);
  plan.loads = pages_;
  plan.load_priority.assign(plan.loads.size(), 1.f);
}

}  // namespace lfc
