// The rendering camera. ViewParams is the parameter set the user changes and the caching
// strategies dead-reckon (orbit angles, distance, field of view, focus, aperture); a
// PinholeCamera is what it becomes for one scene and viewport, shared by VTK, the CPU
// light-field renderer and the CUDA kernels.
#pragma once

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/volume.h"

namespace lfc {

/// Camera parameters, independent of the scene's scale.
/// The eye is at C + distance * R * (cos el cos az, cos el sin az, sin el), looking at C,
/// where C is the volume centre and R its bounding radius; world z is the stack axis.
struct ViewParams {
  double azimuth_deg = 30.0;    ///< around the stack (z) axis
  double elevation_deg = 30.0;  ///< above the xy plane; +90 looks down the stack
  double distance = 3.0;        ///< eye to centre, in bounding radii
  double fov_deg = 30.0;        ///< vertical field of view
  double focus = 0.0;           ///< focal plane offset from C towards the eye, in bounding radii
  double aperture = 0.0;        ///< light-field aperture radius, in mean camera spacings

  static constexpr int kCount = 6;
  /// Parameters as an array (for dead reckoning and parameter neighbourhoods).
  double get(int i) const;
  void set(int i, double v);
  static const char* name(int i);
};

/// A perspective camera for a width x height viewport. Pixel (x, y) has its top-left
/// corner at (x, y) and its centre at (x + 0.5, y + 0.5); row 0 is the top row.
struct PinholeCamera {
  glm::vec3 eye{0.f};
  glm::vec3 forward{0.f, 0.f, -1.f};  ///< unit
  glm::vec3 right{1.f, 0.f, 0.f};     ///< unit
  glm::vec3 up{0.f, 1.f, 0.f};        ///< unit
  float tan_half_fov_y = 0.f;
  int width = 0;
  int height = 0;

  /// Direction through continuous image point (px, py); its component along forward is
  /// exactly 1, so eye + t * direction lies at depth t.
  LFC_HOST_DEVICE glm::vec3 direction(float px, float py) const {
    const float aspect = float(width) / float(height);
    const float sx = (2.f * px / float(width) - 1.f) * tan_half_fov_y * aspect;
    const float sy = (1.f - 2.f * py / float(height)) * tan_half_fov_y;
    return forward + sx * right + sy * up;
  }
  /// Direction through the centre of pixel (x, y).
  LFC_HOST_DEVICE glm::vec3 pixel_direction(int x, int y) const {
    return direction(float(x) + 0.5f, float(y) + 0.5f);
  }
};

/// Wraps degrees into (-180, 180] (non-finite values are returned as they are); the
/// azimuth's one wrap: |wrap_degrees(a - b)| is the angle between azimuths a and b.
double wrap_degrees(double deg);

/// Unit orbit direction from the centre towards the eye.
glm::dvec3 orbit_direction(double azimuth_deg, double elevation_deg);

/// The pinhole camera for `view` around `bounds` on a width x height viewport. The up
/// vector follows the orbit (it is the elevation derivative of the eye direction), so it
/// is continuous through the poles.
PinholeCamera make_pinhole(const ViewParams& view, const Box& bounds, int width, int height);

}  // namespace lfc
