#include "vtklfc/engine/view_check.h"

#include <cmath>
#include <string>

#include "vtklfc/core/error.h"

namespace lfc::engine {

void check_view(const LightField& lf, const ViewParams& view) {
  for (int i = 0; i < ViewParams::kCount; ++i)
    if (!std::isfinite(view.get(i)))
      throw Error(std::string("view: ") + ViewParams::name(i) + " is not a finite number");
  if (!(view.fov_deg > 0.0 && view.fov_deg < 180.0))
    throw Error("view: the field of view must be between 0 and 180 degrees, got " +
                std::to_string(view.fov_deg));
  if (!(view.distance > 0.0))
    throw Error("view: the distance must be positive, got " + std::to_string(view.distance));
  if (view.aperture < 0.0)
    throw Error("view: the aperture must not be negative, got " + std::to_string(view.aperture));
  const Box& b = lf.bounds();
  const glm::dvec3 eye = b.center() + view.distance * lf.bounding_radius() *
                                          orbit_direction(view.azimuth_deg, view.elevation_deg);
  const bool inside = eye.x >= b.lo.x && eye.x <= b.hi.x && eye.y >= b.lo.y && eye.y <= b.hi.y &&
                      eye.z >= b.lo.z && eye.z <= b.hi.z;
  if (inside)
    throw Error("view: the eye (distance " + std::to_string(view.distance) +
                " bounding radii) is inside the volume; move it out (distance > 1 is always "
                "outside)");
}

}  // namespace lfc::engine
