#include "vtklfc/core/lightfield/camera_index.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {
constexpr std::uint32_t kLeafSize = 8;

double distance2(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = a - b;
  return glm::dot(d, d);
}
}  // namespace

CameraIndex::CameraIndex(std::vector<glm::dvec3> points) : points_(std::move(points)) {
  LFC_CHECK_MSG(points_.size() < 0x7fffffffu, "too many cameras: " << points_.size());
  for (const glm::dvec3& p : points_)
    LFC_CHECK_MSG(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z),
                  "camera centre is not finite");
  order_.resize(points_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  if (!points_.empty()) {
    nodes_.reserve(2 * points_.size() / kLeafSize + 2);
    build(0, size());
  }
}

std::int32_t CameraIndex::build(std::uint32_t begin, std::uint32_t end) {
  Node node;
  node.lo = node.hi = points_[order_[begin]];
  for (std::uint32_t i = begin; i < end; ++i) {
    node.lo = glm::min(node.lo, points_[order_[i]]);
    node.hi = glm::max(node.hi, points_[order_[i]]);
  }
  node.begin = begin;
  node.end = end;
  const std::int32_t id = std::int32_t(nodes_.size());
  nodes_.push_back(node);
  if (end - begin <= kLeafSize) return id;
  const glm::dvec3 ext = node.hi - node.lo;
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](std::uint32_t a, std::uint32_t b) {
                     const double pa = points_[a][axis], pb = points_[b][axis];
                     return pa < pb || (pa == pb && a < b);
                   });
  const std::int32_t left = build(begin, mid);
  const std::int32_t right = build(mid, end);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

double CameraIndex::box_distance2(const Node& n, const glm::dvec3& q) {
  const glm::dvec3 d = glm::max(glm::max(n.lo - q, q - n.hi), glm::dvec3(0.0));
  return glm::dot(d, d);
}

std::uint32_t CameraIndex::nearest(const glm::dvec3& q, double* distance) const {
  LFC_CHECK_MSG(!points_.empty(), "nearest camera of an empty camera set");
  double best2 = std::numeric_limits<double>::infinity();
  std::uint32_t best = 0;
  // Iterative depth-first search, nearer child first.
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance2(n, q) > best2) continue;
    if (n.left < 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i) {
        const std::uint32_t k = order_[i];
        const double d2 = distance2(points_[k], q);
        if (d2 < best2 || (d2 == best2 && k < best)) {
          best2 = d2;
          best = k;
        }
      }
      continue;
    }
    const double dl = box_distance2(nodes_[n.left], q), dr = box_distance2(nodes_[n.right], q);
    if (dl <= dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  if (distance) *distance = std::sqrt(best2);
  return best;
}

void CameraIndex::k_nearest(const glm::dvec3& q, std::uint32_t k,
                            std::vector<std::uint32_t>& out) const {
  out.clear();
  k = std::min(k, size());
  if (k == 0) return;
  // Max-heap of the best k (distance, index) pairs.
  std::vector<std::pair<double, std::uint32_t>> heap;
  heap.reserve(k + 1);
  auto worse = [](const std::pair<double, std::uint32_t>& a,
                  const std::pair<double, std::uint32_t>& b) { return a < b; };
  std::vector<std::int32_t> stack{0};
  while (!stack.empty()) {
    const Node& n = nodes_[stack.back()];
    stack.pop_back();
    if (heap.size() == k && box_distance2(n, q) > heap.front().first) continue;
    if (n.left < 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i) {
        const std::pair<double, std::uint32_t> c{distance2(points_[order_[i]], q), order_[i]};
        if (heap.size() < k) {
          heap.push_back(c);
          std::push_heap(heap.begin(), heap.end(), worse);
        } else if (c < heap.front()) {
          std::pop_heap(heap.begin(), heap.end(), worse);
          heap.back() = c;
          std::push_heap(heap.begin(), heap.end(), worse);
        }
      }
      continue;
    }
    const double dl = box_distance2(nodes_[n.left], q), dr = box_distance2(nodes_[n.right], q);
    if (dl <= dr) {
      stack.push_back(n.right);
      stack.push_back(n.left);
    } else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  std::sort_heap(heap.begin(), heap.end(), worse);
  for (const auto& c : heap) out.push_back(c.second);
}

void CameraIndex::append_within(const glm::dvec3& q, double radius,
                                std::vector<std::uint32_t>& out) const {
  if (points_.empty() || !(radius > 0.0)) return;
  const double r2 = radius * radius;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance2(n, q) >= r2) continue;
    if (n.left < 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i)
        if (distance2(points_[order_[i]], q) < r2) out.push_back(order_[i]);
      continue;
    }
    stack[top++] = n.right;
    stack[top++] = n.left;
  }
}

void CameraIndex::within(const glm::dvec3& q, double radius,
                         std::vector<std::uint32_t>& out) const {
  out.clear();
  append_within(q, radius, out);
  std::sort(out.begin(), out.end());
}

}  // namespace lfc
