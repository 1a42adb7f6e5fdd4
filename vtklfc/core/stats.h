// Small order statistics for reports and benchmarks, so that every timing table takes its
// median the same way: the upper median (element n / 2 of the sorted values), as the
// docs' tables have always been computed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace lfc {

/// Element n / 2 of the sorted values (the upper median for even n); T{} when empty.
template <class T>
T median(std::vector<T> values) {
  if (values.empty()) return T{};
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

/// Nearest-rank percentile: element ceil(q n) - 1 of the sorted values (at least the first),
/// q in [0, 1]; for q = 0.5 the lower median. 0 when empty. The session's and the report's
/// medians and p95s.
inline double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double r = std::ceil(q * double(values.size()));
  const std::size_t rank = r < 1.0 ? 1 : std::size_t(r);
  return values[std::min(values.size(), rank) - 1];
}

}  // namespace lfc
