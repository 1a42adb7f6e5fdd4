// A general off-axis projective camera: an eye and an image plane that need not be
// centred on the view axis, measured in texels. Light-field cameras render their pages
// through it (vtklfc/core/lightfield/README.md, "Light-field cameras", gives the
// convention used here); the rendering camera is the special case `from_pinhole`.
#pragma once

#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/view.h"

namespace lfc::scene {

/// Camera k of the light-field README: centre `eye`, image plane through `origin` with
/// unit axes `e_x` (right) and `e_y` (down the image) and unit `normal` pointing from the
/// eye towards the scene; texel (i, j) covers origin + [i, i+1) texel e_x + [j, j+1) texel e_y.
struct ProjectiveCamera {
  glm::dvec3 eye{0.0};
  glm::dvec3 origin{0.0, 0.0, -1.0};
  glm::dvec3 e_x{1.0, 0.0, 0.0};
  glm::dvec3 e_y{0.0, -1.0, 0.0};
  glm::dvec3 normal{0.0, 0.0, -1.0};
  double texel = 1.0;  ///< world units per texel on the image plane

  /// Continuous image coordinates (texels; texel centres at +0.5) of world point x;
  /// returns false when x is not in front of the camera.
  LFC_HOST_DEVICE bool project(const glm::dvec3& x, glm::dvec2& out) const {
    const double depth = glm::dot(x - eye, normal);
    if (!(depth > 0.0)) return false;
    const double t = glm::dot(origin - eye, normal) / depth;
    const glm::dvec3 q = eye + t * (x - eye);
    out = glm::dvec2(glm::dot(q - origin, e_x), glm::dot(q - origin, e_y)) / texel;
    return true;
  }
};

/// A rectangle of texels [x0, x1) x [y0, y1), rendered at one pixel per texel; pixel
/// (i, j) of the result is texel (x0 + i, y0 + j). It may extend past any image bounds.
struct TexelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

/// The projective camera and texel rectangle that reproduce `pinhole` exactly: image
/// plane at unit depth, texel = pixel footprint there, rectangle [0, width) x [0, height).
inline ProjectiveCamera from_pinhole(const PinholeCamera& pinhole, TexelRect* rect = nullptr) {
  ProjectiveCamera c;
  const glm::dvec3 f(pinhole.forward), r(pinhole.right), u(pinhole.up);
  const double half_h = double(pinhole.tan_half_fov_y);
  const double half_w = half_h * double(pinhole.width) / double(pinhole.height);
  c.eye = glm::dvec3(pinhole.eye);
  c.normal = f;
  c.e_x = r;
  c.e_y = -u;
  c.origin = c.eye + f - half_w * r + half_h * u;  // top-left corner of the viewport
  c.texel = 2.0 * half_h / double(pinhole.height);
  if (rect) *rect = TexelRect{0, 0, pinhole.width, pinhole.height};
  return c;
}

/// Light-field camera k as a projective camera (same frame, in double precision,
/// re-orthonormalized: LFCamera stores floats). Its whole image is the texel rectangle
/// [0, width) x [0, height); a page (tx, ty) of size P is
/// [tx P, (tx + 1) P) x [ty P, (ty + 1) P), texels past the image included.
inline ProjectiveCamera from_lf_camera(const LFCamera& k) {
  ProjectiveCamera c;
  c.eye = glm::dvec3(k.centre);
  c.origin = glm::dvec3(k.origin);
  c.normal = glm::normalize(glm::dvec3(k.normal));
  c.e_x = glm::normalize(glm::dvec3(k.ex) - glm::dot(glm::dvec3(k.ex), c.normal) * c.normal);
  c.e_y = glm::cross(c.normal, c.e_x);
  if (glm::dot(c.e_y, glm::dvec3(k.ey)) < 0.0) c.e_y = -c.e_y;  // keep a mirrored frame mirrored
  c.texel = double(k.texel);
  return c;
}

/// The texel rectangle of page (tile_x, tile_y) with `page_size` texels per side.
inline TexelRect page_rect(std::uint32_t tile_x, std::uint32_t tile_y, std::uint32_t page_size) {
  const int p = int(page_size);
  return TexelRect{int(tile_x) * p, int(tile_y) * p, int(tile_x + 1) * p, int(tile_y + 1) * p};
}

}  // namespace lfc::scene
