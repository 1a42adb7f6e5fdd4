// Depth slabs of a camera: the volume cut by planes parallel to the camera's image plane
// into `count` slabs of equal depth along the chord of the camera's central ray through
// the light field's box (for two slabs the cut is the plane through the box centre). A camera
// rendered as its slabs (colour with real alpha, each with its own depth layer) is a
// multi-plane image: a view between cameras registers each slab at its own depth and
// composites them front to back, where one depth per texel can register only one of the
// translucent layers a ray crosses (docs/lightfield.md, "Depth slabs").
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/volume.h"

namespace lfc {

/// The most slabs a light field's camera may be cut into.
constexpr std::uint32_t kMaxDepthSlabs = 8;

/// Slab `index` (0: nearest the camera) of `count`; count 1 is the whole volume.
struct DepthSlab {
  std::uint32_t index = 0, count = 1;
  bool whole() const { return count <= 1; }
};

/// Entry and exit parameters, t0 >= 0, of the ray o + t d through the box [lo, hi]; false
/// when it misses.
inline bool clip_ray(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo,
                     const glm::dvec3& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-300) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0;
}

/// The smallest and largest depth (along cam.normal, from cam.centre) of the box's corners.
inline void box_depth_range(const LFCamera& cam, const Box& box, double& lo, double& hi) {
  lo = 1e300;
  hi = -1e300;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 x((k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y,
                       (k & 4) ? box.hi.z : box.lo.z);
    const double z = glm::dot(x - glm::dvec3(cam.centre), glm::dvec3(cam.normal));
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
}

/// The depths (along cam.normal, from cam.centre) bounding slab `s` of `box`: [near, far).
/// The slabs cut, in equal parts, the chord that the ray from the camera through the box
/// centre has in the box: where the rays of the camera's middle cross the volume (the box's
/// nearest and farthest corners lie far outside it for a flat stack seen obliquely, where
/// few rays reach). The first slab has no near bound and the last no far bound (-/+
/// infinity): the slabs together hold everything. For two slabs the cut is the plane
/// through the box centre.
inline void slab_depths(const LFCamera& cam, const Box& box, DepthSlab s, double& near,
                        double& far) {
  const glm::dvec3 u(cam.centre), n(cam.normal);
  const glm::dvec3 c = 0.5 * (box.lo + box.hi);
  double lo = 0.0, hi = 0.0, t0, t1;
  const double dist = glm::length(c - u);
  if (dist > 0.0 && clip_ray(u, (c - u) / dist, box.lo, box.hi, t0, t1)) {
    const double dn = glm::dot((c - u) / dist, n);
    lo = t0 * dn;
    hi = t1 * dn;
  }
  // A flat box seen edge-on, or a camera inside: the corners' extent.
  if (!(hi > lo)) box_depth_range(cam, box, lo, hi);
  near = s.index == 0 ? -1e300 : lo + (hi - lo) * double(s.index) / double(s.count);
  far = s.index + 1 >= s.count ? 1e300 : lo + (hi - lo) * double(s.index + 1) / double(s.count);
}

/// Restricts the ray parameter range [t0, t1) of a ray from the camera centre along the
/// unit direction d (camera normal `normal`) to the slab between depths near and far;
/// false when nothing of the ray is left.
inline bool clip_to_slab(double near, double far, const glm::dvec3& d, const glm::dvec3& normal,
                         double& t0, double& t1) {
  const double dn = glm::dot(d, normal);
  if (dn <= 1e-12) return near <= 0.0 && t1 > t0;  // parallel to the planes or backwards
  if (near > -1e299) t0 = std::max(t0, near / dn);
  if (far < 1e299) t1 = std::min(t1, far / dn);
  return t1 > t0;
}

}  // namespace lfc
