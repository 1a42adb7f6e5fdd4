#include <algorithm>

#include "vtklfc/core/cache/strategies.h"

namespace lfc {

void OnDemandStrategy::plan(const StrategyInput& in, CachePlan& plan) {
  plan.clear();
  const PageCache& cache = *in.cache;
  // No reuse: whatever the last frame uploaded is overwritten, so every required page is
  // uploaded again, in page order, until the budget (or the cache) is exhausted.
  plan.evict_all = true;
  const std::size_t limit = std::min<std::size_t>(in.max_loads, std::size_t(cache.slot_count()));
  for (const PageIndex p : *in.current_pages) {
    if (plan.loads.size() >= limit) break;
    const CacheState s = cache.state(p);
    if (s == CacheState::NotResident || s == CacheState::Resident) plan.loads.push_back(p);
  }
  plan.load_priority.assign(plan.loads.size(), 1.f);
}

}  // namespace lfc
