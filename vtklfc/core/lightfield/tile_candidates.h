// Tile candidate lists (README "Page testing", aperture test): the rendering image is cut
// into T x T pixel tiles, and for each tile the cameras that ray sampling of any of its
// pixels may read. Ray sampling reads only these cameras; page testing projects the
// tile onto only these cameras. One list serves the renderer (CPU, CUDA) and the caching
// strategies, so they cannot disagree on what a view reads.
//
// How a list is made: the p_i of the tile's pixels lie in a ball (q, b) computed from
// the tile's direction cone and the range of the ray parameter of U over that cone,
// widened by the float error of ray sampling. A camera is needed by some pixel if it is
// within r of some p_i, or the nearest camera of some p_i; both imply
// |u_k - q| < max(r, dmin(q) + b) + b, where dmin(q) is q's nearest-camera distance (the
// nearest camera j of p has |u_j - p| <= dmin(q) + b). That test replaces the README's
// max(r, rho): for small tiles it keeps only the Voronoi neighbours of the tile.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/lightfield/surface.h"

namespace lfc {

/// Direction through continuous image point (px, py) in double precision, as
/// PinholeCamera::direction computes it in float (unit forward component).
LFC_HOST_DEVICE inline glm::dvec3 pixel_direction_d(const PinholeCamera& cam, double px,
                                                    double py) {
  const double aspect = double(cam.width) / double(cam.height);
  const double t = double(cam.tan_half_fov_y);
  const double sx = (2.0 * px / double(cam.width) - 1.0) * t * aspect;
  const double sy = (1.0 - 2.0 * py / double(cam.height)) * t;
  return glm::dvec3(cam.forward) + sx * glm::dvec3(cam.right) + sy * glm::dvec3(cam.up);
}

/// The pixel-centre rectangle of tile pixels [x0, x1) x [y0, y1): its four corner rays.
/// (No default member initializers: nvcc 13 mis-compiles them next to arrays of glm
/// vectors, "Invalid bitcast".)
struct TileRays {
  glm::dvec3 eye;
  glm::dvec3 forward;
  glm::dvec3
      dir[4];  ///< unit-forward-component directions, corners (x0,y0) (x1,y0) (x1,y1) (x0,y1)
};
LFC_HOST_DEVICE inline TileRays tile_rays(const PinholeCamera& cam, int x0, int y0, int x1,
                                          int y1) {
  TileRays t;
  t.eye = glm::dvec3(cam.eye);
  t.forward = glm::dvec3(cam.forward);
  const double ax = x0 + 0.5, bx = x1 - 0.5, ay = y0 + 0.5, by = y1 - 0.5;
  t.dir[0] = pixel_direction_d(cam, ax, ay);
  t.dir[1] = pixel_direction_d(cam, bx, ay);
  t.dir[2] = pixel_direction_d(cam, bx, by);
  t.dir[3] = pixel_direction_d(cam, ax, by);
  return t;
}

/// Where the p_i of a tile can lie.
struct TileRegion {
  bool rays = false;    ///< some pixel of the tile may have light-field rays
  bool bounded = true;  ///< false: p_i may lie anywhere (plane U seen almost edge-on)
  glm::dvec3 q{0.0};    ///< centre of a ball holding every p_i as float ray sampling finds it
  double radius = 0.0;  ///< its radius
  double scale = 0.0;   ///< size of the world coordinates involved (for float margins)
};

namespace detail {

/// Range of the smaller root t1 = b - sqrt(b^2 - k) of the sphere over the box
/// [b_lo, b_hi] x [k_lo, k_hi], where valid (k <= 0, or k > 0 and b >= sqrt(k)).
/// t1 is monotone along every edge of the valid region and along its boundary curve
/// b = sqrt(k), so the extremes lie at the region's vertices, which are enumerated.
LFC_HOST_DEVICE inline bool sphere_root_range(double b_lo, double b_hi, double k_lo, double k_hi,
                                              double& t_lo, double& t_hi) {
  bool any = false;
  t_lo = 1e300;
  t_hi = -1e300;
  auto add = [&](double t) {
    any = true;
    t_lo = t < t_lo ? t : t_lo;
    t_hi = t > t_hi ? t : t_hi;
  };
  auto root = [](double b, double k) {
    const double disc = b * b - k;
    const double sq = sqrt(disc > 0.0 ? disc : 0.0);
    return b > 0.0 ? k / (b + sq) : b - sq;
  };
  const double bs[2] = {b_lo, b_hi}, ks[2] = {k_lo, k_hi};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double b = bs[i], k = ks[j];
      if (k <= 0.0 || (b > 0.0 && b * b >= k)) add(root(b, k));
    }
  // The boundary b = sqrt(k) where it crosses the box's edges.
  for (int j = 0; j < 2; ++j)
    if (ks[j] > 0.0) {
      const double b = sqrt(ks[j]);
      if (b >= b_lo && b <= b_hi) add(b);
    }
  for (int i = 0; i < 2; ++i)
    if (bs[i] > 0.0) {
      const double k = bs[i] * bs[i];
      if (k >= k_lo && k <= k_hi) add(bs[i]);
    }
  // Where the valid region of b < 0 ends (k = 0; limit of k -> 0-).
  if (k_lo <= 0.0 && k_hi >= 0.0)
    for (int i = 0; i < 2; ++i) add(bs[i] < 0.0 ? 2.0 * bs[i] : 0.0);
  return any;
}

LFC_HOST_DEVICE inline double clampd(double v, double lo, double hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace detail

/// The region of p_i for the tile whose corner rays are `rays` (see file comment).
LFC_HOST_DEVICE inline TileRegion tile_region(const SurfaceU& surface, const TileRays& rays) {
  constexpr double kPi = 3.14159265358979323846;
  TileRegion reg;
  glm::dvec3 u[4];
  glm::dvec3 sum(0.0);
  for (int j = 0; j < 4; ++j) {
    u[j] = glm::normalize(rays.dir[j]);
    sum += u[j];
  }
  glm::dvec3 a = glm::normalize(sum);
  double cos_a = 1.0;
  for (int j = 0; j < 4; ++j) cos_a = fmin(cos_a, glm::dot(a, u[j]));
  // Float directions of ray sampling differ from these by ~1e-7 rad.
  double alpha = acos(detail::clampd(cos_a, -1.0, 1.0)) + 4e-6;
  if (alpha > 0.45 * kPi) {
    // Huge tile: every pixel direction has a positive forward component, so the cone
    // around forward stays below 90 degrees.
    a = glm::normalize(rays.forward);
    cos_a = 1.0;
    for (int j = 0; j < 4; ++j) cos_a = fmin(cos_a, glm::dot(a, u[j]));
    alpha = acos(detail::clampd(cos_a, -1.0, 1.0)) + 4e-6;
  }
  const glm::dvec3 c = rays.eye;
  const glm::dvec3 centre(surface.centre);
  const double scale = glm::length(c) + glm::length(centre) + double(surface.radius) + 1e-30;
  reg.scale = scale;
  double t_lo = 0.0, t_hi = 0.0;
  if (surface.kind == Parameterization::Spherical) {
    const glm::dvec3 m = centre - c;
    const double mm = glm::length(m);
    const double theta = mm > 0.0 ? acos(detail::clampd(glm::dot(m, a) / mm, -1.0, 1.0)) : 0.0;
    const double b_hi = mm * cos(fmax(0.0, theta - alpha));
    const double b_lo = mm * cos(fmin(kPi, theta + alpha));
    const double rr = double(surface.radius);
    const double k = mm * mm - rr * rr;
    const double db = 1e-5 * scale;
    const double dk = 1e-5 * (mm * mm + rr * rr + mm * scale);
    if (!detail::sphere_root_range(b_lo - db, b_hi + db, k - dk, k + dk, t_lo, t_hi)) return reg;
  } else {
    const glm::dvec3 n(surface.normal);
    const double theta = acos(detail::clampd(glm::dot(a, n), -1.0, 1.0));
    const double de = 1e-6;
    const double e_hi = cos(fmax(0.0, theta - alpha)) + de;
    const double e_lo = cos(fmin(kPi, theta + alpha)) - de;
    if (!(e_hi > 0.0)) return reg;
    reg.rays = true;
    if (!(e_lo > 1e-9)) {
      reg.bounded = false;
      return reg;
    }
    const double h = glm::dot(centre - c, n);
    const double dh = 1e-5 * scale;
    const double hs[2] = {h - dh, h + dh}, es[2] = {e_lo, e_hi};
    t_lo = 1e300;
    t_hi = -1e300;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const double t = hs[i] / es[j];
        t_lo = fmin(t_lo, t);
        t_hi = fmax(t_hi, t);
      }
  }
  reg.rays = true;
  const double tm = 0.5 * (t_lo + t_hi);
  const double tmax = fmax(fabs(t_lo), fabs(t_hi));
  reg.q = c + tm * a;
  reg.radius = 0.5 * (t_hi - t_lo) + tmax * 2.0 * sin(0.5 * alpha) + 1e-5 * (scale + tmax);
  return reg;
}

/// Flat view of the candidate lists (host vectors or device buffers).
struct TileCandidatesView {
  const std::uint32_t* offsets = nullptr;  ///< tiles_x * tiles_y + 1 entries
  const std::uint32_t* cameras = nullptr;  ///< camera indices, increasing within a tile
  std::uint32_t tiles_x = 0;
  std::uint32_t tiles_y = 0;
  std::uint32_t tile_size = 16;  ///< T

  LFC_HOST_DEVICE std::uint32_t tile_of(int x, int y) const {
    return std::uint32_t(y) / tile_size * tiles_x + std::uint32_t(x) / tile_size;
  }
};

class LightField;

/// Host owner of the candidate lists of one view.
struct TileCandidates {
  std::uint32_t tile_size = 16;
  std::uint32_t tiles_x = 0, tiles_y = 0;
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> cameras;
  /// Each tile's region (host only; page testing starts from it).
  std::vector<TileRegion> regions;

  TileCandidatesView view() const {
    return {offsets.data(), cameras.data(), tiles_x, tiles_y, tile_size};
  }
  std::uint32_t count(std::uint32_t tile) const { return offsets[tile + 1] - offsets[tile]; }
};

/// Builds the candidate lists of every T x T tile of the view (tile_size >= 1).
void build_tile_candidates(const LightField& lf, const RenderParams& params,
                           std::uint32_t tile_size, TileCandidates& out);

}  // namespace lfc
