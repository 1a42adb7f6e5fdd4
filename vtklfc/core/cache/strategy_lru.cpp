#include <algorithm>
#include <chrono>

#include "vtklfc/core/cache/selection.h"
#include "vtklfc/core/cache/strategies.h"

namespace lfc {

void LruStrategy::plan(const StrategyInput& in, CachePlan& plan) {
  plan.clear();
  const PageCache& cache = *in.cache;
  if (slot_mark_.size() != std::size_t(cache.slot_count())) {
    slot_mark_.assign(std::size_t(cache.slot_count()), 0);
    epoch_ = 0;
  }
  if (++epoch_ == 0) {  // wrapped: old marks could alias the new epoch
    std::fill(slot_mark_.begin(), slot_mark_.end(), 0u);
    epoch_ = 1;
  }
  // Mark the slots this frame reads (in slot space, so the scan below is sequential).
  missing_.clear();
  for (const PageIndex p : *in.current_pages) {
    const std::int32_t s = cache.table_entry(p);
    if (s >= 0)
      slot_mark_[std::size_t(s)] = epoch_;
    else if (cache.state(p) == CacheState::NotResident)
      missing_.push_back(p);
  }
  std::size_t loads = std::min({missing_.size(), in.max_loads, std::size_t(cache.slot_count())});
  // Only a frame that cannot load all its misses needs an order among them. Under a time
  // budget max_loads is the driver's upper estimate of what fits, so the estimate's cost
  // (a few hundred ray samples) is paid only when the frame is starved: on a generous
  // budget it would be most of the budget and buy nothing.
  if (order_ == LoadOrder::RayWeight && missing_.size() > loads) {
    const auto t0 = std::chrono::steady_clock::now();
    order_by_ray_weight(*in.query, in.history->back().view, missing_, weights_);
    plan.integrate_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const std::size_t free = std::size_t(cache.free_slot_count());
  if (loads > free) {
    // Least recently used resident pages that this frame does not read (ties: lower page
    // first); only as many as the loads need (partial selection, not a sort of the cache).
    const auto older = [](const Victim& a, const Victim& b) {
      return a.last_use < b.last_use || (a.last_use == b.last_use && a.page < b.page);
    };
    auto oldest = first_k(victims_, loads - free, std::size_t(cache.used_slot_count()), older);
    for (std::int32_t s = 0; s < cache.slot_count(); ++s)
      if (cache.slot_resident(s) && slot_mark_[std::size_t(s)] != epoch_)
        oldest.offer({cache.slot_last_use(s), cache.slot_page(s)});
    oldest.finish();
    const std::size_t need = victims_.size();
    for (std::size_t i = 0; i < need; ++i) plan.evictions.push_back(victims_[i].page);
    loads = free + need;
  }
  plan.loads.assign(missing_.begin(), missing_.begin() + std::ptrdiff_t(loads));
  plan.load_priority.assign(loads, 1.f);
}

}  // namespace lfc
