#include "vtklfc/distributed/work_split.h"

#include <algorithm>
#include <numeric>

#include "vtklfc/core/error.h"

namespace lfc::dist {

std::uint64_t camera_cost(const LightField& lf, std::uint32_t k) {
  const LFCamera& cam = lf.camera(k);
  return std::uint64_t(cam.width) * cam.height +
         std::uint64_t(lf.fallback_width(k)) * lf.fallback_height(k);
}

double WorkSplit::imbalance() const {
  if (cost.empty()) return 1.0;
  const double total = double(std::accumulate(cost.begin(), cost.end(), std::uint64_t(0)));
  if (total <= 0.0) return 1.0;
  return double(*std::max_element(cost.begin(), cost.end())) / (total / double(cost.size()));
}

WorkSplit split_by_cost(const std::vector<std::uint64_t>& costs, std::uint32_t ranks) {
  LFC_CHECK_MSG(ranks >= 1, "work split: " << ranks << " ranks");
  WorkSplit s;
  s.cameras.resize(ranks);
  s.cost.assign(ranks, 0);
  s.owner.assign(costs.size(), 0);
  std::vector<std::uint32_t> order(costs.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return costs[a] > costs[b]; });
  for (std::uint32_t k : order) {
    const auto r = std::uint32_t(std::min_element(s.cost.begin(), s.cost.end()) - s.cost.begin());
    s.cost[r] += costs[k];
    s.owner[k] = r;
    s.cameras[r].push_back(k);
  }
  for (auto& c : s.cameras) std::sort(c.begin(), c.end());
  return s;
}

WorkSplit split_cameras(const LightField& lf, std::uint32_t ranks) {
  std::vector<std::uint64_t> costs(lf.camera_count());
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) costs[k] = camera_cost(lf, k);
  return split_by_cost(costs, ranks);
}

}  // namespace lfc::dist
