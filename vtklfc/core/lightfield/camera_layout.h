// Where the light-field cameras sit and what they see (README "Light-field cameras"):
// the Fibonacci layout on the sphere U, the regular grid on the plane U, each camera's
// tight window around the projected volume box, and the layout measures that apertures
// and page testing rely on (nearest-neighbour spacing, covering-radius bound).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/lightfield/camera_index.h"
#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/volume.h"

namespace lfc {

/// n unit vectors on a Fibonacci lattice (z_i = 1 - (2i+1)/n, golden-angle azimuth);
/// its poles lie on the stack (z) axis.
std::vector<glm::dvec3> fibonacci_directions(std::uint32_t n);

/// Camera looking from `centre` at `target` (view direction = normal), its image plane
/// through `plane_point` perpendicular to the view direction, window = tight rectangle
/// around the projections of the 8 corners of `box`, `texel` world units per texel. The
/// box must lie in front of the camera. Image x follows `right_hint` projected onto the
/// plane (any vector not parallel to the view direction).
LFCamera make_window_camera(const glm::dvec3& centre, const glm::dvec3& view_dir,
                            const glm::dvec3& plane_point, const glm::dvec3& right_hint,
                            const Box& box, double texel);

/// The spherical parameterization: cameras at centre + radius * dirs[k], each looking at
/// the centre, image plane through the centre. radius must exceed the box's bounding
/// radius (about the centre). `window` (default: the box) is the part of the box each
/// camera's image covers: the part of the volume that can show anything.
std::vector<LFCamera> spherical_cameras(const Box& box, const glm::dvec3& centre, double radius,
                                        const std::vector<glm::dvec3>& dirs, double texel,
                                        const Box* window = nullptr);

/// The two-plane parameterization (sec. 3.1): a grid x grid camera array on the plane
/// C + distance * axis (axis unit, from C towards U), covering the square of half side
/// `extent` centred above C, all looking along -axis at the one image plane S through C.
struct TwoPlaneGrid {
  glm::dvec3 axis{0.0, 0.0, 1.0};
  double distance = 0.0;   ///< world units from C to U
  double extent = 0.0;     ///< half side of the camera square, world units
  std::uint32_t grid = 2;  ///< cameras per side (camera k = row * grid + column)

  double spacing() const { return grid > 1 ? 2.0 * extent / double(grid - 1) : 0.0; }
  /// In-plane unit axes of the grid (column, row) directions, matching image ex and ey.
  void plane_axes(glm::dvec3& ex, glm::dvec3& ey) const;
};
/// `window` as for spherical_cameras.
std::vector<LFCamera> two_plane_cameras(const Box& box, const TwoPlaneGrid& grid, double texel,
                                        const Box* window = nullptr);

/// Nearest-neighbour distances of a camera layout (chord distances).
struct LayoutStats {
  double min_spacing = 0.0;
  double max_spacing = 0.0;
  double mean_spacing = 0.0;  ///< the unit of ViewParams::aperture
  /// Largest over smallest nearest-neighbour spacing (1 for a perfect lattice).
  double uniformity() const { return min_spacing > 0.0 ? max_spacing / min_spacing : 0.0; }
};
LayoutStats layout_stats(const CameraIndex& index);

/// A proven upper bound on the covering radius of cameras on the sphere (max over points
/// x of U of the distance from x to its nearest camera). Branch and bound over
/// colatitude/azimuth cells: a cell's points lie within R (sin(theta_m) dphi/2 +
/// dtheta/2) of its centre (a path along the latitude, then the meridian), and the
/// distance to the nearest camera is 1-Lipschitz, so the centre's distance plus that
/// radius bounds the cell. Cells are split until the bound is within `tolerance` world
/// units of the best lower bound found (a sampled distance). Returns the upper bound.
double sphere_covering_radius_bound(const CameraIndex& index, const glm::dvec3& centre,
                                    double radius, double tolerance);

/// The covering radius of a regular grid over its square (exact: half a cell diagonal).
inline double grid_covering_radius(const TwoPlaneGrid& g) {
  return g.spacing() * 0.7071067811865476;
}

}  // namespace lfc
