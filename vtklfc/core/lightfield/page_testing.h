// Page testing (README "Page testing", sec. 3.1, 5.2): the full-resolution pages that ray
// sampling of a view may read, from the same tile candidate lists and the same
// projection (LFCamera::project) as ray sampling. Per tile and candidate camera: the
// tile's pixel rays meet the focal plane F in a rectangle; it is clipped to the camera's
// front half-space, projected (a convex polygon through the projected vertices), clipped
// to the window, bounded, and widened by the bilinear reach and the float error of ray
// sampling. Conservative by construction: every tap of every sample lies in the result.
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
#include "vtklfc/core/lightfield/tile_candidates.h"

namespace lfc {

/// Inclusive texel rectangle [x0, x1] x [y0, y1] of one camera image.
struct TexelRect {
  std::uint32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// Where a tile's pixel rays meet the focal plane: the corners (in the order of
/// TileRays) and a bound on how far float ray sampling's f_i may stray from them.
struct TileFocalQuad {
  glm::dvec3 f[4];
  double error;
};

LFC_HOST_DEVICE inline TileFocalQuad tile_focal_quad(const TileRays& rays, double focal_depth) {
  TileFocalQuad q;
  double dmax = 0.0;
  for (int j = 0; j < 4; ++j) {
    q.f[j] = rays.eye + focal_depth * rays.dir[j];
    dmax = fmax(dmax, glm::length(rays.dir[j]));
  }
  // f = eye + t_F * d in float: a few roundings of each term.
  q.error = 1e-6 * (glm::length(rays.eye) + focal_depth * dmax) + 1e-30;
  return q;
}

namespace detail {

struct Poly {
  double x[16], y[16], z[16];
  int n;
};

/// Keeps the part of `in` where a*x + b*y + c*z + d >= 0 (Sutherland-Hodgman, one plane).
LFC_HOST_DEVICE inline void clip_poly(const Poly& in, double a, double b, double c, double d,
                                      Poly& out) {
  out.n = 0;
  for (int i = 0; i < in.n; ++i) {
    const int j = (i + 1) % in.n;
    const double si = a * in.x[i] + b * in.y[i] + c * in.z[i] + d;
    const double sj = a * in.x[j] + b * in.y[j] + c * in.z[j] + d;
    if (si >= 0.0 && out.n < 16) {
      out.x[out.n] = in.x[i];
      out.y[out.n] = in.y[i];
      out.z[out.n] = in.z[i];
      ++out.n;
    }
    if ((si >= 0.0) != (sj >= 0.0) && out.n < 16) {
      const double t = si / (si - sj);
      out.x[out.n] = in.x[i] + t * (in.x[j] - in.x[i]);
      out.y[out.n] = in.y[i] + t * (in.y[j] - in.y[i]);
      out.z[out.n] = in.z[i] + t * (in.z[j] - in.z[i]);
      ++out.n;
    }
  }
}

}  // namespace detail

/// The texels of camera `cam` that bilinear ray sampling of any pixel of the tile may read
/// (clamped to the image). False when it reads none.
LFC_HOST_DEVICE inline bool tile_footprint(const LFCamera& cam, const TileFocalQuad& quad,
                                           TexelRect& out) {
  const glm::dvec3 u(cam.centre), o(cam.origin), ex(cam.ex), ey(cam.ey), n(cam.normal);
  const double tau = double(cam.texel);
  const double w = double(cam.width), h_img = double(cam.height);
  const double h = glm::dot(o - u, n);
  const double pa = glm::dot(u - o, ex), pb = glm::dot(u - o, ey);
  detail::Poly p, q;
  double fmax_len = 0.0;
  p.n = 4;
  for (int j = 0; j < 4; ++j) {
    const glm::dvec3 v = quad.f[j] - u;
    p.x[j] = glm::dot(v, ex);
    p.y[j] = glm::dot(v, ey);
    p.z[j] = glm::dot(v, n);
    fmax_len = fmax(fmax_len, glm::length(quad.f[j]));
  }
  // Error of v = f - u as ray sampling computes it (f's own error plus roundings).
  const double dv = quad.error + 1e-6 * (fmax_len + glm::length(u));
  // Ray sampling accepts float depth > 1e-4 h; keep every exact point it may accept.
  const double z_clip = double(LFCamera::kMinDepthFraction) * h * (1.0 - 1e-5) - 2.0 * dv;
  if (!(z_clip > 0.0)) {
    // Depth errors swamp the threshold: any point in front may be sampled anywhere.
    double zmax = -1e300;
    for (int j = 0; j < 4; ++j) zmax = fmax(zmax, p.z[j]);
    if (!(zmax + 2.0 * dv > 0.0)) return false;
    out = {0u, 0u, cam.width - 1u, cam.height - 1u};
    return true;
  }
  // Usually every corner is in front and projects into the window: no clipping then.
  bool all_front = true;
  for (int j = 0; j < 4; ++j) all_front = all_front && p.z[j] >= z_clip;
  if (!all_front) {
    detail::clip_poly(p, 0.0, 0.0, 1.0, -z_clip, q);
    if (q.n == 0) return false;
  }
  const detail::Poly& front = all_front ? p : q;
  // Project; bound the projection error of float ray sampling.
  detail::Poly img;
  img.n = front.n;
  double zmin = 1e300, lmax = 0.0;
  for (int i = 0; i < front.n; ++i) {
    const double s = h / front.z[i];
    img.x[i] = (pa + s * front.x[i]) / tau;
    img.y[i] = (pb + s * front.y[i]) / tau;
    img.z[i] = 0.0;
    zmin = fmin(zmin, front.z[i]);
    lmax = fmax(lmax, fmax(fabs(front.x[i]), fabs(front.y[i])));
  }
  const double s_max = h / zmin;
  const double err =
      (s_max * dv * (1.0 + lmax / zmin) + 1e-6 * (fabs(pa) + fabs(pb) + s_max * lmax)) / tau + 1e-3;
  // Samples outside [0, W] x [0, H] are transparent and read nothing.
  bool inside = true;
  for (int i = 0; i < img.n; ++i)
    inside = inside && img.x[i] >= -err && img.x[i] <= w + err && img.y[i] >= -err &&
             img.y[i] <= h_img + err;
  if (!inside) {
    detail::clip_poly(img, 1.0, 0.0, 0.0, err, q);
    detail::clip_poly(q, -1.0, 0.0, 0.0, w + err, img);
    detail::clip_poly(img, 0.0, 1.0, 0.0, err, q);
    detail::clip_poly(q, 0.0, -1.0, 0.0, h_img + err, img);
    if (img.n == 0) return false;
  }
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < img.n; ++i) {
    xmin = fmin(xmin, img.x[i]);
    xmax = fmax(xmax, img.x[i]);
    ymin = fmin(ymin, img.y[i]);
    ymax = fmax(ymax, img.y[i]);
  }
  // Bilinear taps of x: floor(x - 0.5) and floor(x - 0.5) + 1, clamped to the image.
  const double lx = floor(xmin - err - 0.5), hx = floor(xmax + err - 0.5) + 1.0;
  const double ly = floor(ymin - err - 0.5), hy = floor(ymax + err - 0.5) + 1.0;
  out.x0 = std::uint32_t(detail::clampd(lx, 0.0, w - 1.0));
  out.x1 = std::uint32_t(detail::clampd(hx, 0.0, w - 1.0));
  out.y0 = std::uint32_t(detail::clampd(ly, 0.0, h_img - 1.0));
  out.y1 = std::uint32_t(detail::clampd(hy, 0.0, h_img - 1.0));
  return true;
}

class LightField;

/// Host page tester with reusable scratch (one per thread).
class PageTester {
 public:
  /// Sorted unique pages that ray sampling with these candidate lists may read.
  void run(const LightField& lf, const RenderParams& params, const TileCandidates& tiles,
           std::vector<PageIndex>& out);
  /// Builds T x T candidate lists first.
  void run(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
           std::vector<PageIndex>& out);
  /// The candidate lists of the last run(..., tile_size, ...).
  const TileCandidates& tiles() const { return tiles_; }

 private:
  /// Smallest side of a sub-rectangle that page testing splits a tile into.
  static constexpr int kMinSplit = 4;
  /// A rectangle is split when its p_i ball radius exceeds this fraction of the reach of
  /// its aperture / nearest-camera test (the ball's slack then dominates the test).
  static constexpr double kSplitSlack = 0.05;
  struct Job {
    int x0, y0, x1, y1;
    std::uint32_t first, count;
  };
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint32_t> words_;
  std::vector<std::uint32_t> scratch_;
  std::vector<Job> jobs_;
  TileCandidates tiles_;
};

/// One-shot page testing of a view at tile size T.
void test_pages(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                std::vector<PageIndex>& out);

}  // namespace lfc
