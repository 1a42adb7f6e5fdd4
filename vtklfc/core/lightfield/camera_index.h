// Neighbour structure over light-field camera centres: a static k-d tree with bounding
// boxes per node. It answers the nearest camera, the k nearest and all cameras within a
// radius of any point (not only points of U), which is what apertures, tile candidate
// lists, the covering-radius bound and the caching strategies ask.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

namespace lfc {

class CameraIndex {
 public:
  CameraIndex() = default;
  explicit CameraIndex(std::vector<glm::dvec3> points);

  std::uint32_t size() const { return std::uint32_t(points_.size()); }
  const glm::dvec3& point(std::uint32_t k) const { return points_[k]; }

  /// Nearest camera to q (ties: lowest index); the distance goes to *distance. The index
  /// must not be empty.
  std::uint32_t nearest(const glm::dvec3& q, double* distance = nullptr) const;
  /// The k nearest cameras, by increasing distance (ties: lower index first).
  void k_nearest(const glm::dvec3& q, std::uint32_t k, std::vector<std::uint32_t>& out) const;
  /// All cameras with |u - q| < radius, by increasing index (out is overwritten).
  void within(const glm::dvec3& q, double radius, std::vector<std::uint32_t>& out) const;
  /// As within(), appending to out without sorting (for callers that sort themselves).
  void append_within(const glm::dvec3& q, double radius, std::vector<std::uint32_t>& out) const;

 private:
  struct Node {
    glm::dvec3 lo, hi;         // bounding box of the node's points
    std::uint32_t begin, end;  // range in order_
    std::int32_t left = -1, right = -1;
  };
  std::int32_t build(std::uint32_t begin, std::uint32_t end);
  static double box_distance2(const Node& n, const glm::dvec3& q);

  std::vector<glm::dvec3> points_;
  std::vector<std::uint32_t> order_;  // point indices, grouped by leaf
  std::vector<Node> nodes_;
};

}  // namespace lfc
