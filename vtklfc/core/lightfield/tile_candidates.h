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
//
// Every step is LFC_HOST_DEVICE double arithmetic with +, -, *, / and sqrt only (no acos,
// cos or sin, whose last bits differ between libm and CUDA), so the CUDA builder
// (cuda/lightfield/ray_sampling.cu) computes the same regions, reaches and lists as the host.
// The lists also carry the frame's SampleCamera records: what ray sampling needs of each
// listed camera for this view, precomputed once per frame (see SampleCamera).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/lightfield/page_grid.h"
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

namespace detail {

/// cos and sin of an angle in [0, pi] given by its cosine.
struct CosSin {
  double c, s;
};
LFC_HOST_DEVICE inline CosSin angle_of_cos(double c) {
  c = clampd(c, -1.0, 1.0);
  const double s2 = 1.0 - c * c;
  return {c, sqrt(s2 > 0.0 ? s2 : 0.0)};
}
/// cos(max(0, theta - a)) for theta, a in [0, pi].
LFC_HOST_DEVICE inline double cos_diff_clamped(const CosSin& theta, const CosSin& a) {
  return theta.c >= a.c ? 1.0 : theta.c * a.c + theta.s * a.s;
}
/// cos(min(pi, theta + a)) for theta, a in [0, pi].
LFC_HOST_DEVICE inline double cos_sum_clamped(const CosSin& theta, const CosSin& a) {
  return theta.c + a.c <= 0.0 ? -1.0 : theta.c * a.c - theta.s * a.s;
}

}  // namespace detail

/// The region of p_i for the tile whose corner rays are `rays` (see file comment). The
/// cone half-angle alpha is carried as (cos, sin) and widened by 4e-6 rad (the float
/// directions of ray sampling differ from these by ~1e-7 rad).
LFC_HOST_DEVICE inline TileRegion tile_region(const SurfaceU& surface, const TileRays& rays) {
  // cos and sin of the 4e-6 rad margin, and cos(0.45 pi).
  constexpr double kMarginCos = 0.999999999992, kMarginSin = 3.99999999998933e-6;
  constexpr double kCos045Pi = 0.15643446504023087;
  TileRegion reg;
  glm::dvec3 u[4];
  glm::dvec3 sum(0.0);
  for (int j = 0; j < 4; ++j) {
    u[j] = glm::normalize(rays.dir[j]);
    sum += u[j];
  }
  glm::dvec3 a = glm::normalize(sum);
  auto widened_cone = [&](const glm::dvec3& axis) {
    double cos_a = 1.0;
    for (int j = 0; j < 4; ++j) cos_a = fmin(cos_a, glm::dot(axis, u[j]));
    const detail::CosSin al = detail::angle_of_cos(cos_a);
    return detail::CosSin{al.c * kMarginCos - al.s * kMarginSin,
                          al.s * kMarginCos + al.c * kMarginSin};
  };
  detail::CosSin alpha = widened_cone(a);
  if (alpha.c < kCos045Pi) {
    // Huge tile (alpha > 0.45 pi): every pixel direction has a positive forward component,
    // so the cone around forward stays below 90 degrees.
    a = glm::normalize(rays.forward);
    alpha = widened_cone(a);
  }
  const glm::dvec3 c = rays.eye;
  const glm::dvec3 centre(surface.centre);
  const double scale = glm::length(c) + glm::length(centre) + double(surface.radius) + 1e-30;
  reg.scale = scale;
  double t_lo = 0.0, t_hi = 0.0;
  if (surface.kind == Parameterization::Spherical) {
    const glm::dvec3 m = centre - c;
    const double mm = glm::length(m);
    const detail::CosSin theta = detail::angle_of_cos(mm > 0.0 ? glm::dot(m, a) / mm : 1.0);
    const double b_hi = mm * detail::cos_diff_clamped(theta, alpha);
    const double b_lo = mm * detail::cos_sum_clamped(theta, alpha);
    const double rr = double(surface.radius);
    const double k = mm * mm - rr * rr;
    const double db = 1e-5 * scale;
    const double dk = 1e-5 * (mm * mm + rr * rr + mm * scale);
    if (!detail::sphere_root_range(b_lo - db, b_hi + db, k - dk, k + dk, t_lo, t_hi)) return reg;
  } else {
    const glm::dvec3 n(surface.normal);
    const detail::CosSin theta = detail::angle_of_cos(glm::dot(a, n));
    const double de = 1e-6;
    const double e_hi = detail::cos_diff_clamped(theta, alpha) + de;
    const double e_lo = detail::cos_sum_clamped(theta, alpha) - de;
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
  // 2 sin(alpha / 2) = sin(alpha) / cos(alpha / 2), alpha below ~pi / 2 here.
  const double two_sin_half = alpha.s / sqrt(0.5 * (1.0 + alpha.c));
  reg.radius = 0.5 * (t_hi - t_lo) + tmax * two_sin_half + 1e-5 * (scale + tmax);
  return reg;
}

/// Tiles smaller than 32 pixels are grouped into blocks of about 64 pixels (README "Page
/// testing"): tiles per block side.
LFC_HOST_DEVICE inline std::uint32_t tile_group_size(std::uint32_t tile_size) {
  if (tile_size >= 32) return 1u;
  const std::uint32_t g = 64u / tile_size;
  return g > 1u ? g : 1u;
}

/// The candidate test's reach around q: |u_k - q| < reach for every camera that ray
/// sampling of a pixel of the region may need, given an upper bound dmin on q's
/// nearest-camera distance (file comment).
LFC_HOST_DEVICE inline double candidate_reach(double r, const TileRegion& reg, double dmin) {
  const double eps = 1e-5 * reg.scale;  // float distance tests of ray sampling
  const double a = r + eps, b = dmin + reg.radius + eps;
  return (a < b ? b : a) + reg.radius;
}

/// What ray sampling needs of camera k for one view, computed once per frame (in double,
/// rounded to float; LFC_HOST_DEVICE, so host and device records are identical). The
/// projection of the focal-plane point f_i of pixel (x, y) is a homography of the pixel
/// position (xc, yc) = (x, y) - ((W - 1) / 2, (H - 1) / 2) relative to the viewport centre:
///   X = hx . (xc, yc, 1),  Y = hy . (xc, yc, 1),  Z = hz . (xc, yc, 1),
///   proj_k(f_i) = (px + X / Z, py + Y / Z),  valid when Z (the depth of f_i) > min_depth,
/// i.e. LFCamera::project of f_i = eye + t_F * pixel_direction(x, y) without forming f_i:
/// one reciprocal and 12 operations instead of three divisions and ~40. Centring the
/// pixel coordinates keeps every term within the float error page testing allows for.
struct alignas(16) SampleCamera {
  float cx, cy, cz;  ///< u_k
  float min_depth;   ///< kMinDepthFraction * plane distance
  float hx0, hx1, hx2, px;
  float hy0, hy1, hy2, py;
  float hz0, hz1, hz2;
  float wf;  ///< float(width)
  float hf;  ///< float(height)
  std::uint32_t width, height;
  PageIndex first_page;   ///< the camera's page (0, 0)
  std::uint32_t tiles_x;  ///< pages per image row
  /// The eye's part of X, Y, Z: a point of the pixel's ray at sigma t_F along forward has
  /// frame coordinates xe + sigma (X - xe) (and so on), sigma = 1 on the focal plane.
  /// Depth-aware sampling moves sigma to where Z meets the camera's depth layer.
  float xe, ye, ze;
  float depth_near, depth_far;  ///< LFCamera::depth_near / far (far 0: no depth layer)
  std::uint32_t pad[2];
};
static_assert(sizeof(SampleCamera) == 112, "SampleCamera: 7 x 16 bytes");

LFC_HOST_DEVICE inline SampleCamera make_sample_camera(const LFCamera& cam,
                                                       const CameraPages& pages,
                                                       const PinholeCamera& view,
                                                       float focal_depth) {
  const glm::dvec3 u(cam.centre), o(cam.origin), ex(cam.ex), ey(cam.ey), n(cam.normal);
  const double tau = double(cam.texel);
  const double h = glm::dot(o - u, n);
  const glm::dvec3 rx = ex * (h / tau), ry = ey * (h / tau);
  // f - u = v0 + xc * vx + yc * vy (PinholeCamera::direction; 2 t aspect / W = 2 t / H).
  const double tf = double(focal_depth);
  const double k = 2.0 * tf * double(view.tan_half_fov_y) / double(view.height);
  const glm::dvec3 vx = glm::dvec3(view.right) * k, vy = glm::dvec3(view.up) * (-k);
  const glm::dvec3 v0 = (glm::dvec3(view.eye) - u) + glm::dvec3(view.forward) * tf;
  SampleCamera s;
  s.cx = cam.centre.x;
  s.cy = cam.centre.y;
  s.cz = cam.centre.z;
  s.min_depth = float(double(LFCamera::kMinDepthFraction) * h);
  s.hx0 = float(glm::dot(vx, rx));
  s.hx1 = float(glm::dot(vy, rx));
  s.hx2 = float(glm::dot(v0, rx));
  s.px = float(glm::dot(u - o, ex) / tau);
  s.hy0 = float(glm::dot(vx, ry));
  s.hy1 = float(glm::dot(vy, ry));
  s.hy2 = float(glm::dot(v0, ry));
  s.py = float(glm::dot(u - o, ey) / tau);
  s.hz0 = float(glm::dot(vx, n));
  s.hz1 = float(glm::dot(vy, n));
  s.hz2 = float(glm::dot(v0, n));
  s.wf = float(cam.width);
  s.hf = float(cam.height);
  s.width = cam.width;
  s.height = cam.height;
  s.first_page = pages.first_page;
  s.tiles_x = pages.tiles_x;
  const glm::dvec3 e = glm::dvec3(view.eye) - u;
  s.xe = float(glm::dot(e, rx));
  s.ye = float(glm::dot(e, ry));
  s.ze = float(glm::dot(e, n));
  s.depth_near = cam.depth_near;
  s.depth_far = cam.depth_far;
  s.pad[0] = s.pad[1] = 0u;
  return s;
}

/// Flat view of the candidate lists (host vectors or device buffers).
struct TileCandidatesView {
  const std::uint32_t* offsets = nullptr;  ///< tiles_x * tiles_y + 1 entries
  const std::uint32_t* cameras = nullptr;  ///< camera indices, increasing within a tile
  std::uint32_t tiles_x = 0;
  std::uint32_t tiles_y = 0;
  std::uint32_t tile_size = 16;  ///< T
  /// Per-frame records indexed by camera (valid at least for every listed camera), or
  /// null: ray sampling then computes them per sample (same values).
  const SampleCamera* sample_cameras = nullptr;
  /// Lists built on the device: tile t's list is cameras[t * stride ...] with counts[t]
  /// entries (offsets unused). Null: the packed layout through offsets.
  const std::uint32_t* counts = nullptr;
  std::uint32_t stride = 0;

  LFC_HOST_DEVICE std::uint32_t tile_of(int x, int y) const {
    return std::uint32_t(y) / tile_size * tiles_x + std::uint32_t(x) / tile_size;
  }
  /// Tile t's list: `n` camera indices from `list`.
  LFC_HOST_DEVICE void list(std::uint32_t t, const std::uint32_t*& list, std::uint32_t& n) const {
    LFC_DCHECK(t < tiles_x * tiles_y);
    if (counts) {
      list = cameras + std::uint64_t(t) * stride;
      n = counts[t];
      LFC_DCHECK(n <= stride);
    } else {
      list = cameras + offsets[t];
      n = offsets[t + 1] - offsets[t];
    }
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
  /// Per-frame records by camera index, filled for every listed camera (others zero).
  std::vector<SampleCamera> sample_cameras;

  TileCandidatesView view() const {
    TileCandidatesView v;
    v.offsets = offsets.data();
    v.cameras = cameras.data();
    v.tiles_x = tiles_x;
    v.tiles_y = tiles_y;
    v.tile_size = tile_size;
    v.sample_cameras = sample_cameras.empty() ? nullptr : sample_cameras.data();
    return v;
  }
  std::uint32_t count(std::uint32_t tile) const { return offsets[tile + 1] - offsets[tile]; }
};

/// Builds the candidate lists of every T x T tile of the view (tile_size >= 1) and the
/// SampleCamera records of the listed cameras.
void build_tile_candidates(const LightField& lf, const RenderParams& params,
                           std::uint32_t tile_size, TileCandidates& out);

}  // namespace lfc
