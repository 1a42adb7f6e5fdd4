// The light-field camera (README "Light-field cameras"): a pinhole at u_k on the parameter
// surface U with an image plane S_k, a window of width x height texels on it and the
// projection proj_k. Both parameterizations produce arrays of these; ray sampling, page
// testing, the page renderer and the CUDA kernels all use this one definition.
#pragma once

#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"

namespace lfc {

/// Camera k of a light field. Texel (i, j) covers origin + [i, i+1)*texel*ex +
/// [j, j+1)*texel*ey on S_k; row 0 is the top row, so ey points down in the image.
/// (ex, ey, normal) is a right-handed orthonormal frame; normal points from the centre
/// towards the scene and S_k is the plane through origin with that normal.
struct LFCamera {
  glm::vec3 centre{0.f};             ///< u_k
  glm::vec3 origin{0.f};             ///< o_k: corner of texel (0, 0) on S_k
  glm::vec3 ex{1.f, 0.f, 0.f};       ///< image x axis on S_k (unit)
  glm::vec3 ey{0.f, -1.f, 0.f};      ///< image y axis on S_k (unit, points down)
  glm::vec3 normal{0.f, 0.f, -1.f};  ///< n_k (unit)
  float texel = 1.f;                 ///< texel size on S_k, world units
  std::uint32_t width = 0;           ///< texels
  std::uint32_t height = 0;          ///< texels
  /// Depth range of the camera's depth layer (depth_field.h): ray sampling may take this
  /// camera's samples anywhere on the rendering ray between these depths instead of on
  /// the focal plane, and page testing covers both. depth_far == 0: no depth layer.
  float depth_near = 0.f;
  float depth_far = 0.f;

  LFC_HOST_DEVICE bool has_depth() const { return depth_far > 0.f; }

  /// Distance from the centre to S_k along the normal (> 0).
  LFC_HOST_DEVICE float plane_distance() const { return glm::dot(origin - centre, normal); }

  /// Depth of x in front of the camera: dot(x - u_k, n_k). proj is valid when this is
  /// above min_depth().
  LFC_HOST_DEVICE float depth(const glm::vec3& x) const { return glm::dot(x - centre, normal); }

  /// Points closer to the camera plane than this are treated as behind the camera: their
  /// projection is numerically meaningless and far outside any window.
  LFC_HOST_DEVICE float min_depth() const { return kMinDepthFraction * plane_distance(); }
  static constexpr float kMinDepthFraction = 1e-4f;

  /// proj_k(x): continuous image coordinates (texel centres at +0.5) of the point where
  /// the ray from u_k through x meets S_k. Returns false when x is not in front.
  LFC_HOST_DEVICE bool project(const glm::vec3& x, glm::vec2& image) const {
    const glm::vec3 v = x - centre;
    const float z = glm::dot(v, normal);
    const float h = plane_distance();
    if (!(z > kMinDepthFraction * h)) return false;
    // q - o = (u - o) + (h / z) v, then divided by the texel size.
    const glm::vec3 uo = centre - origin;
    const float s = h / z;
    image.x = (glm::dot(uo, ex) + s * glm::dot(v, ex)) / texel;
    image.y = (glm::dot(uo, ey) + s * glm::dot(v, ey)) / texel;
    return true;
  }

  /// The point on S_k at continuous image coordinates (x, y); unproject(0.5, 0.5) is the
  /// centre of texel (0, 0).
  LFC_HOST_DEVICE glm::vec3 unproject(float x, float y) const {
    return origin + (x * texel) * ex + (y * texel) * ey;
  }

  /// Image coordinates of the foot of the perpendicular from u_k onto S_k (the principal
  /// point). With plane_distance() it gives the off-axis frustum of any texel rectangle:
  /// texel x spans (x - principal.x) * texel along ex at distance plane_distance().
  LFC_HOST_DEVICE glm::vec2 principal_point() const {
    const glm::vec3 uo = centre - origin;
    return glm::vec2(glm::dot(uo, ex), glm::dot(uo, ey)) / texel;
  }

  /// True when continuous image coordinates lie inside the window [0, W] x [0, H].
  LFC_HOST_DEVICE bool inside(const glm::vec2& image) const {
    return image.x >= 0.f && image.y >= 0.f && image.x <= float(width) && image.y <= float(height);
  }
};

/// Flat view of a camera array (host vector or device buffer).
struct LFCameraArrayView {
  const LFCamera* cameras = nullptr;
  std::uint32_t count = 0;
  LFC_HOST_DEVICE const LFCamera& operator[](std::uint32_t k) const { return cameras[k]; }
};

}  // namespace lfc
