// The camera split of a distributed build: every camera to exactly one rank, balanced by
// cost (not by count), the same answer every time (every rank computes it alone), and the
// costs are the texels a camera's build renders.
#include "vtklfc/distributed/work_split.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc::dist {
namespace {

void expect_partition(const WorkSplit& s, std::size_t cameras, std::uint32_t ranks) {
  ASSERT_EQ(s.cameras.size(), ranks);
  ASSERT_EQ(s.owner.size(), cameras);
  std::vector<int> seen(cameras, 0);
  for (std::uint32_t r = 0; r < ranks; ++r) {
    EXPECT_TRUE(std::is_sorted(s.cameras[r].begin(), s.cameras[r].end()));
    for (std::uint32_t k : s.cameras[r]) {
      ASSERT_LT(k, cameras);
      ++seen[k];
      EXPECT_EQ(s.owner[k], r);
    }
  }
  for (std::size_t k = 0; k < cameras; ++k) EXPECT_EQ(seen[k], 1) << "camera " << k;
}

TEST(WorkSplit, EveryCameraGoesToExactlyOneRank) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint64_t> cost(1, 1000000);
  for (std::uint32_t ranks : {1u, 2u, 3u, 8u, 64u}) {
    std::vector<std::uint64_t> costs(100);
    for (auto& c : costs) c = cost(rng);
    const WorkSplit s = split_by_cost(costs, ranks);
    expect_partition(s, costs.size(), ranks);
    EXPECT_EQ(std::accumulate(s.cost.begin(), s.cost.end(), std::uint64_t(0)),
              std::accumulate(costs.begin(), costs.end(), std::uint64_t(0)));
  }
}

TEST(WorkSplit, BalancesByCostNotByCount) {
  // One camera as costly as the nine others together: by count one rank would get five
  // cameras including the big one (14 of 18 units); by cost the big one goes alone.
  std::vector<std::uint64_t> costs{9, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  const WorkSplit s = split_by_cost(costs, 2);
  expect_partition(s, costs.size(), 2);
  EXPECT_EQ(s.cost[0], 9u);
  EXPECT_EQ(s.cost[1], 9u);
  EXPECT_EQ(s.cameras[0], std::vector<std::uint32_t>{0});
  EXPECT_DOUBLE_EQ(s.imbalance(), 1.0);
}

TEST(WorkSplit, StaysWithinFourThirdsOfTheBestSplit) {
  // Longest-first greedy is within 4/3 of the optimum; the optimum is at least the mean
  // and at least the largest item.
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::uint64_t> cost(1, 5000);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<std::uint64_t> costs(std::size_t(5 + trial * 7));
    for (auto& c : costs) c = cost(rng);
    for (std::uint32_t ranks : {2u, 4u, 8u}) {
      const WorkSplit s = split_by_cost(costs, ranks);
      const double total = double(std::accumulate(costs.begin(), costs.end(), std::uint64_t(0)));
      const double bound =
          std::max(total / ranks, double(*std::max_element(costs.begin(), costs.end())));
      EXPECT_LE(double(*std::max_element(s.cost.begin(), s.cost.end())), 4.0 / 3.0 * bound + 1e-9)
          << "trial " << trial << ", " << ranks << " ranks";
    }
  }
}

TEST(WorkSplit, IsTheSameEveryTimeAndHandlesMoreRanksThanCameras) {
  const std::vector<std::uint64_t> costs{5, 5, 5, 7, 7, 1};
  const WorkSplit a = split_by_cost(costs, 4), b = split_by_cost(costs, 4);
  EXPECT_EQ(a.cameras, b.cameras);
  const WorkSplit wide = split_by_cost(costs, 10);
  expect_partition(wide, costs.size(), 10);
  std::size_t idle = 0;
  for (const auto& c : wide.cameras) idle += c.empty();
  EXPECT_EQ(idle, 4u);
  EXPECT_THROW(split_by_cost(costs, 0), Error);
}

TEST(WorkSplit, CameraCostIsTheTexelsOfItsImageAndFallback) {
  VolumeGrid grid;
  grid.nx = 64;
  grid.ny = 48;
  grid.nz = 16;
  LightFieldSpec spec;
  spec.camera_count = 20;
  spec.viewport_width = 120;
  spec.viewport_height = 90;
  const LightField lf = build_light_field(grid, spec);
  std::uint64_t total = 0;
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    const std::uint64_t c = camera_cost(lf, k);
    EXPECT_EQ(c, std::uint64_t(lf.camera(k).width) * lf.camera(k).height +
                     std::uint64_t(lf.fallback_width(k)) * lf.fallback_height(k));
    total += c;
  }
  const WorkSplit s = split_cameras(lf, 3);
  expect_partition(s, lf.camera_count(), 3);
  EXPECT_EQ(std::accumulate(s.cost.begin(), s.cost.end(), std::uint64_t(0)), total);
  EXPECT_LT(s.imbalance(), 4.0 / 3.0);
}

}  // namespace
}  // namespace lfc::dist
