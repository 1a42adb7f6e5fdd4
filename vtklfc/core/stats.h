// Small order statistics for reports and benchmarks, so that every timing table takes its
// median the same way: the upper median (element n / 2 of the sorted values), as the
// docs' tables have always been computed.
#pragma once

#include <algorithm>
#include <vector>

namespace lfc {

/// Element n / 2 of the sorted values (the upper median for even n); T{} when empty.
template <class T>
T median(std::vector<T> values) {
  if (values.empty()) return T{};
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

}  // namespace lfc
