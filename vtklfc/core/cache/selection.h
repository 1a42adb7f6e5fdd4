// Partial selection for the strategies: the k best of n items in sorted order without
// sorting all n. A bounded heap when k is small against n (one comparison per rejected
// item, nothing written), nth_element + a sort of the k otherwise.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace lfc {

/// Collects the k items that come first under `before` (a strict weak order) from a
/// stream of about `expected` items. finish() leaves them sorted in `out`.
template <typename T, typename Before>
class FirstK {
 public:
  FirstK(std::vector<T>& out, std::size_t k, std::size_t expected, Before before)
      : out_(out), k_(k), before_(before), heap_(k > 0 && k * 16 < expected) {
    out_.clear();
    if (heap_) out_.reserve(k);
  }
  void offer(const T& x) {
    if (k_ == 0) return;
    if (!heap_) {
      out_.push_back(x);
    } else if (out_.size() < k_) {
      out_.push_back(x);
      std::push_heap(out_.begin(), out_.end(), before_);  // max-heap: worst kept item on top
    } else if (before_(x, out_.front())) {
      std::pop_heap(out_.begin(), out_.end(), before_);
      out_.back() = x;
      std::push_heap(out_.begin(), out_.end(), before_);
    }
  }
  void finish() {
    if (heap_) {
      std::sort_heap(out_.begin(), out_.end(), before_);
      return;
    }
    const std::size_t k = std::min(k_, out_.size());
    if (k < out_.size())
      std::nth_element(out_.begin(), out_.begin() + std::ptrdiff_t(k), out_.end(), before_);
    out_.resize(k);
    std::sort(out_.begin(), out_.end(), before_);
  }

 private:
  std::vector<T>& out_;
  std::size_t k_;
  Before before_;
  bool heap_;
};

template <typename T, typename Before>
FirstK<T, Before> first_k(std::vector<T>& out, std::size_t k, std::size_t expected, Before before) {
  return FirstK<T, Before>(out, k, expected, before);
}

}  // namespace lfc
