// Order statistics (vtklfc/core/stats.h): the upper median and the nearest-rank percentile
// on known lists.
#include "vtklfc/core/stats.h"

#include <vector>

#include <gtest/gtest.h>

namespace lfc {
namespace {

TEST(Stats, MedianIsTheUpperMiddleElement) {
  EXPECT_EQ(median(std::vector<double>{}), 0.0);
  EXPECT_EQ(median(std::vector<double>{3.0}), 3.0);
  EXPECT_EQ(median(std::vector<double>{4.0, 1.0, 3.0, 2.0}), 3.0);  // upper of 2, 3
  EXPECT_EQ(median(std::vector<int>{5, 1, 9}), 5);
}

TEST(Stats, PercentileIsTheNearestRank) {
  const std::vector<double> v{10, 1, 7, 3, 5, 9, 2, 8, 4, 6};  // 1..10
  EXPECT_EQ(percentile({}, 0.5), 0.0);
  EXPECT_EQ(percentile(v, 0.5), 5.0);   // ceil(5) = rank 5: the lower median
  EXPECT_EQ(percentile(v, 0.95), 10.0); // ceil(9.5) = rank 10
  EXPECT_EQ(percentile(v, 0.9), 9.0);
  EXPECT_EQ(percentile(v, 0.0), 1.0);   // at least the first
  EXPECT_EQ(percentile(v, 1.0), 10.0);
  EXPECT_EQ(percentile({2.5}, 0.5), 2.5);
}

}  // namespace
}  // namespace lfc
