#include "vtklfc/core/lightfield/view_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/view.h"

namespace lfc {

namespace {

// A camera d away from where a pixel's ray meets U samples the focal point f from the side;
// what it shows lands g * d away at the depth of the volume centre, g = |t_C - t_F| /
// (t_F - t_U) (similar triangles between U, the focal plane and C). With the focal plane
// through C, g = 0; as the plane nears U, g grows without bound and every sample misses
// the volume: at focus 2.9 (distance 3, U through the eye) g = 29 and the frame is black.
// With the nearest camera at most the covering radius rho away, the shift is at most
// g * rho: refused from 3 bounding radii (1.5 volume diameters; the typical nearest camera,
// about 0.6 rho away, then shifts by about a diameter), a warning from one radius (double
// contours of the whole object). Measured on a disc through C, 100 cameras, distance 3
// (tests/core/view_check_test.cpp): coverage 0.99 of the focused frame at focus 1.5 (shift
// up to 0.8 R), 0.77 at 2 (1.7 R, warned), 0.14 at 2.3 (2.7 R, warned), 0 from 2.5 (4.2 R,
// refused) on.
constexpr double kRefusedShiftRadii = 3.0;
constexpr double kWarnedShiftRadii = 1.0;

// Mean spacing, as an angle at C, above which an aperture > 0 blends cameras whose views
// differ too much: 8 cameras (67 degrees apart on a Fibonacci sphere) give streaks, 16 (47)
// ghosting; on golgi an aperture of one spacing is worse than the nearest camera at 12
// cameras (55 degrees) and better from 48 (28 degrees, docs/lightfield.md). 24 cameras are
// 39 degrees apart, 32 are 34.
constexpr double kFewCamerasSpacingDeg = 45.0;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

ViewProblem error(const char* kind, std::string message) {
  return {ViewProblem::Severity::Error, kind, std::move(message)};
}
ViewProblem warning(const char* kind, std::string message) {
  return {ViewProblem::Severity::Warning, kind, std::move(message)};
}

/// Distance of U from the volume centre: R_U, or the plane's distance.
double surface_distance(const LightField& lf) {
  const SurfaceU& u = lf.surface();
  if (u.kind == Parameterization::Spherical) return u.radius;
  return std::abs(glm::dot(glm::dvec3(u.centre) - lf.bounds().center(), glm::dvec3(u.normal)));
}

/// The mean camera spacing as an angle seen from C, degrees.
double spacing_angle_deg(const LightField& lf) {
  const double s = lf.mean_spacing(), d = surface_distance(lf);
  if (!(d > 0.0)) return 180.0;
  const double a = lf.parameterization() == Parameterization::Spherical
                       ? 2.0 * std::asin(std::min(1.0, s / (2.0 * d)))
                       : 2.0 * std::atan(s / (2.0 * d));
  return a * 180.0 / M_PI;
}

}  // namespace

std::vector<ViewProblem> check_view_servable(const LightField& lf, const ViewParams& view) {
  std::vector<ViewProblem> out;
  for (int p = 0; p < ViewParams::kCount; ++p)
    if (!std::isfinite(view.get(p))) {
      out.push_back(error("view-not-finite",
                          std::string("the view's ") + ViewParams::name(p) + " is not finite"));
      return out;
    }
  if (!(view.distance > 0.0) || !(view.fov_deg > 0.0 && view.fov_deg < 180.0)) {
    out.push_back(error("view-not-finite",
                        "the view needs a distance > 0 and a field of view in "
                        "(0, 180) degrees, got distance " +
                            num(view.distance) + ", fov " + num(view.fov_deg)));
    return out;
  }

  const double spacing = lf.mean_spacing();
  if (lf.camera_count() < 3 || !(spacing > 0.0)) {
    out.push_back(error("no-camera-spacing",
                        "a light field of " + std::to_string(lf.camera_count()) +
                            " camera(s) has no camera spacing to measure the aperture in and "
                            "no view between cameras; build one with at least 3 cameras"));
    return out;
  }

  // Aperture.
  if (view.aperture < 0.0)
    out.push_back(error("aperture-negative", "aperture " + num(view.aperture) +
                                                 " is negative (0 = nearest camera only)"));
  else if (view.aperture > kFullAperture * (1.0 + 1e-9))
    out.push_back(error("aperture-above-full",
                        "aperture " + num(view.aperture) + " is above the full aperture " +
                            num(kFullAperture) +
                            " mean camera spacings: wider apertures blend ever more distant "
                            "cameras into haze and slow the frame down quadratically"));

  // The focal plane against the eye, U and the volume, along the view axis.
  const double radius = lf.bounding_radius();
  const PinholeCamera pin = make_pinhole(view, lf.bounds(), 16, 16);
  const double t_centre = view.distance * radius;
  const double t_focus = (view.distance - view.focus) * radius;
  float t_u = 0.f;
  const bool meets_u = lf.surface().intersect(pin.eye, pin.forward, t_u);
  if (t_focus <= kMinFocalDepth * radius) {
    out.push_back(error("focus-behind-eye",
                        "the focal plane is at or behind the eye (focus " + num(view.focus) +
                            " at distance " + num(view.distance) +
                            "): nothing can be focused there; use a focus below the distance "
                            "(0 puts the plane through the volume centre)"));
  } else if (!meets_u) {
    out.push_back(error("no-light-field-rays",
                        "the view's central ray meets no light-field camera (the eye looks at "
                        "the volume from behind the camera plane): the frame would be empty"));
  } else if (t_focus <= double(t_u)) {
    out.push_back(error("focus-before-cameras",
                        "the focal plane (focus " + num(view.focus) +
                            ") lies between the eye and the light-field cameras: their rays "
                            "through it point away from the volume; use a focus between -1 and "
                            "1 (through the volume)"));
  } else {
    const double gain = std::abs(t_centre - t_focus) / (t_focus - double(t_u));
    const double r = lf.aperture_radius(std::max(0.0, view.aperture));
    const double nearest_shift = gain * lf.covering_radius_bound();
    const double widest_shift = gain * std::max(r, lf.covering_radius_bound());
    if (nearest_shift >= kRefusedShiftRadii * radius)
      out.push_back(error("focus-near-cameras",
                          "the focal plane (focus " + num(view.focus) + " at distance " +
                              num(view.distance) +
                              ") is so near the light-field cameras that a camera's offset "
                              "is magnified " +
                              num(gain) + "x at the volume (up to " + num(nearest_shift / radius) +
                              " bounding radii): the frame would come out (nearly) empty; use a "
                              "focus between -1 and 1"));
    else if (widest_shift >= kWarnedShiftRadii * radius)
      out.push_back(warning("focus-magnifies",
                            "the focal plane (focus " + num(view.focus) +
                                ") is near the light-field cameras: camera offsets are magnified " +
                                num(gain) + "x at the volume (up to " + num(widest_shift / radius) +
                                " bounding radii), expect double contours and misplaced parts"));
  }

  // Cameras too far apart for blending.
  const double angle = spacing_angle_deg(lf);
  if (view.aperture > 0.0 && angle > kFewCamerasSpacingDeg)
    out.push_back(
        warning("few-cameras", std::to_string(lf.camera_count()) + " cameras are " + num(angle) +
                                   " degrees apart: at aperture " + num(view.aperture) +
                                   " their images blend into streaks or ghosts; use aperture 0 or "
                                   "a light field of at least 48 cameras"));

  // The eye inside the camera surface: each pixel's cameras come from the part of U behind
  // the eye, and at small apertures the borders between nearest-camera cells show as seams.
  const SurfaceU& u = lf.surface();
  if (u.kind == Parameterization::Spherical) {
    const double eye_r = glm::length(glm::dvec3(pin.eye) - glm::dvec3(u.centre));
    if (eye_r < double(u.radius) * (1.0 - 1e-4))
      out.push_back(
          warning("eye-inside-cameras",
                  "the eye (distance " + num(view.distance) +
                      ") is inside the camera sphere (radius " + num(double(u.radius) / radius) +
                      " bounding radii): the rays come from cameras behind the eye and the borders "
                      "between their cells show as seams, most at aperture 0"));
  } else {
    const double side = glm::dot(glm::dvec3(pin.eye) - glm::dvec3(u.centre), glm::dvec3(u.normal));
    if (side > 1e-4 * radius)
      out.push_back(warning("eye-before-camera-plane",
                            "the eye is between the camera plane and the volume: the rays come "
                            "from cameras behind the eye and the borders between their cells "
                            "show as seams, most at aperture 0"));
  }
  return out;
}

std::vector<ViewProblem> require_servable(const std::vector<ViewProblem>& problems,
                                          const std::string& context) {
  std::vector<ViewProblem> warnings;
  for (const ViewProblem& p : problems) {
    if (p.error()) throw Error(context.empty() ? p.message : context + ": " + p.message);
    warnings.push_back(p);
  }
  return warnings;
}

}  // namespace lfc
