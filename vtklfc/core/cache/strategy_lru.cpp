#include <algorithm>

#include "vtklfc/core/cache/strategies.h"

namespace lfc {

void LruStrategy::plan(const StrategyInput& in, CachePlan& plan) {
  plan.clear();
  const PageCache& cache = *in.cache;
  if (stamp_.size() != cache.page_count()) {
    stamp_.assign(cache.page_count(), 0);
    epoch_ = 0;
  }
  if (++epoch_ == 0) {  // wrapped: old stamps could alias the new epoch
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    epoch_ = 1;
  }
  missing_.clear();
  for (const PageIndex p : *in.current_pages) {
    stamp_[p] = epoch_;
    if (cache.state(p) == PageState::NotResident) missing_.push_back(p);
  }
  std::size_t loads = std::min({missing_.size(), in.max_loads, std::size_t(cache.slot_count())});
  const std::size_t free = std::size_t(cache.free_slot_count());
  if (loads > free) {
    // Least recently used resident pages that this frame does not read (ties: lower page
    // first); only as many as the loads need (partial selection, not a sort of the cache).
    victims_.clear();
    for (std::int32_t s = 0; s < cache.slot_count(); ++s)
      if (cache.slot_resident(s) && stamp_[cache.slot_page(s)] != epoch_)
        victims_.push_back({cache.slot_last_use(s), cache.slot_page(s)});
    const std::size_t need = std::min(loads - free, victims_.size());
    const auto older = [](const Victim& a, const Victim& b) {
      return a.last_use < b.last_use || (a.last_use == b.last_use && a.page < b.page);
    };
    if (need < victims_.size())
      std::nth_element(victims_.begin(), victims_.begin() + std::ptrdiff_t(need), victims_.end(),
                       older);
    std::sort(victims_.begin(), victims_.begin() + std::ptrdiff_t(need), older);
    for (std::size_t i = 0; i < need; ++i) plan.evictions.push_back(victims_[i].page);
    loads = free + need;
  }
  plan.loads.assign(missing_.begin(), missing_.begin() + std::ptrdiff_t(loads));
  plan.load_priority.assign(loads, 1.f);
}

}  // namespace lfc
