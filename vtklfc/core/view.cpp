#include "vtklfc/core/view.h"

#include <cmath>

#include <glm/trigonometric.hpp>

#include "vtklfc/core/error.h"

namespace lfc {

double wrap_degrees(double deg) {
  if (!std::isfinite(deg)) return deg;
  double w = std::fmod(deg, 360.0);  // (-360, 360)
  if (w > 180.0) w -= 360.0;
  if (w <= -180.0) w += 360.0;
  return w;
}

double ViewParams::get(int i) const {
  switch (i) {
    case 0: return azimuth_deg;
    case 1: return elevation_deg;
    case 2: return distance;
    case 3: return fov_deg;
    case 4: return focus;
    case 5: return aperture;
  }
  LFC_CHECK_MSG(false, "view parameter index " << i);
  return 0.0;
}

void ViewParams::set(int i, double v) {
  switch (i) {
    case 0: azimuth_deg = v; return;
    case 1: elevation_deg = v; return;
    case 2: distance = v; return;
    case 3: fov_deg = v; return;
    case 4: focus = v; return;
    case 5: aperture = v; return;
  }
  LFC_CHECK_MSG(false, "view parameter index " << i);
}

const char* ViewParams::name(int i) {
  static const char* names[kCount] = {"azimuth", "elevation", "distance",
                                      "fov",     "focus",     "aperture"};
  return (i >= 0 && i < kCount) ? names[i] : "?";
}

glm::dvec3 orbit_direction(double azimuth_deg, double elevation_deg) {
  const double az = glm::radians(azimuth_deg), el = glm::radians(elevation_deg);
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

PinholeCamera make_pinhole(const ViewParams& view, const Box& bounds, int width, int height) {
  LFC_CHECK_MSG(width > 0 && height > 0, "viewport " << width << "x" << height);
  LFC_CHECK_MSG(view.fov_deg > 0.0 && view.fov_deg < 180.0, "field of view " << view.fov_deg);
  const double az = glm::radians(view.azimuth_deg), el = glm::radians(view.elevation_deg);
  const glm::dvec3 dir = orbit_direction(view.azimuth_deg, view.elevation_deg);
  const glm::dvec3 up{-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el)};
  const double radius = bounds.radius() > 0.0 ? bounds.radius() : 1.0;
  PinholeCamera cam;
  cam.eye = glm::vec3(bounds.center() + view.distance * radius * dir);
  cam.forward = glm::vec3(-dir);
  cam.up = glm::vec3(up);
  cam.right = glm::vec3(glm::cross(-dir, up));
  cam.tan_half_fov_y = float(std::tan(0.5 * glm::radians(view.fov_deg)));
  cam.width = width;
  cam.height = height;
  return cam;
}

}  // namespace lfc
