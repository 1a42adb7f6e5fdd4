// The parameter surface U of a light field and where a rendering ray meets it (ray sampling
// step 2, README): the sphere (centre C, radius R_U) of the spherical parameterization or
// the camera plane of the two-plane parameterization. One tagged struct without virtual
// calls, so that host and device code dispatch on `kind`.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"

namespace lfc {

enum class Parameterization : std::uint32_t { Spherical = 0, TwoPlane = 1 };

struct SurfaceU {
  Parameterization kind = Parameterization::Spherical;
  /// Sphere: its centre C. Plane: a point of U (C + distance * axis).
  glm::vec3 centre{0.f};
  /// Sphere: R_U. Plane: unused (0).
  float radius = 0.f;
  /// Plane: unit normal pointing from U towards the scene (the cameras' viewing direction).
  glm::vec3 normal{0.f, 0.f, -1.f};

  /// p_i for the ray c + t d (d unit): the parameter t of the point where the line meets U.
  /// Sphere: the smaller root; the line must enter the sphere in front of c (larger root
  /// > 0), else there is no light-field ray (c outside U, looking away or past it).
  /// Plane: the unique root; the ray must head towards the scene side (dot(d, n) > 0).
  LFC_HOST_DEVICE bool intersect(const glm::vec3& c, const glm::vec3& d, float& t) const {
    if (kind == Parameterization::Spherical) {
      const glm::vec3 m = centre - c;
      const float b = glm::dot(m, d);
      const float k = glm::dot(m, m) - radius * radius;
      const float disc = b * b - k;
      if (!(disc >= 0.f)) return false;
      const float sq = sqrtf(disc);
      if (b > 0.f) {
        t = k / (b + sq);  // = b - sq without cancellation
        return true;
      }
      if (!(k < 0.f)) return false;  // both roots <= 0: U lies behind c
      t = b - sq;
      return true;
    }
    const float e = glm::dot(d, normal);
    if (!(e > 0.f)) return false;
    t = glm::dot(centre - c, normal) / e;
    return true;
  }
};

}  // namespace lfc
