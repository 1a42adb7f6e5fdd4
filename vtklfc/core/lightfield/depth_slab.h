// Depth slabs of a camera: the volume cut by planes parallel to the camera's image plane
// into `count` slabs of equal depth between the nearest and farthest corner of the light
// field's box (for two slabs the cut is the plane through the box centre). A camera
// rendered as its slabs (colour with real alpha, each with its own depth layer) is a
// multi-plane image: a view between cameras registers each slab at its own depth and
// composites them front to back, where one depth per texel can register only one of the
// translucent layers a ray crosses (docs/lightfield.md, "Depth slabs").
#pragma once

#include <algorithm>
#include <cstdint>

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

/// The depths (along cam.normal, from cam.centre) bounding slab `s` of `box`: [near, far).
/// The first slab has no near bound and the last no far bound (-/+ infinity): the slabs
/// together hold everything.
inline void slab_depths(const LFCamera& cam, const Box& box, DepthSlab s, double& near,
                        double& far) {
  double lo = 1e300, hi = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 x((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y,
                       (c & 4) ? box.hi.z : box.lo.z);
    const double d = glm::dot(x - glm::dvec3(cam.centre), glm::dvec3(cam.normal));
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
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
