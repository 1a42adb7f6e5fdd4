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
    const int j = i + 1 == in.n ? 0 : i + 1;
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

/// A polygon in image coordinates.
struct Poly2 {
  double x[16], y[16];
  int n;
};

/// clip_poly for the half-plane sign * coordinate + d >= 0 of one image axis (Y: the y
/// axis), the same arithmetic without the zero terms: s = d - c or c + d.
template <bool Y>
LFC_HOST_DEVICE inline void clip_axis(const Poly2& in, bool negative, double d, Poly2& out) {
  double s[16];
  for (int i = 0; i < in.n; ++i) {
    const double c = Y ? in.y[i] : in.x[i];
    s[i] = negative ? d - c : c + d;
  }
  out.n = 0;
  for (int i = 0; i < in.n; ++i) {
    const int j = i + 1 == in.n ? 0 : i + 1;
    if (s[i] >= 0.0 && out.n < 16) {
      out.x[out.n] = in.x[i];
      out.y[out.n] = in.y[i];
      ++out.n;
    }
    if ((s[i] >= 0.0) != (s[j] >= 0.0) && out.n < 16) {
      const double t = s[i] / (s[i] - s[j]);
      out.x[out.n] = in.x[i] + t * (in.x[j] - in.x[i]);
      out.y[out.n] = in.y[i] + t * (in.y[j] - in.y[i]);
      ++out.n;
    }
  }
}

}  // namespace detail

/// What the footprint needs of camera k, in double (view-independent).
struct FootprintFrame {
  double h;       ///< plane distance dot(o - u, n)
  double pa, pb;  ///< (u - o) . ex, (u - o) . ey
  double tau;     ///< texel size
  double w, h_img;
  double ulen;  ///< |u|, for the float error of f - u
  std::uint32_t width, height;
};
LFC_HOST_DEVICE inline FootprintFrame footprint_frame(const LFCamera& cam) {
  const glm::dvec3 u(cam.centre), o(cam.origin), ex(cam.ex), ey(cam.ey), n(cam.normal);
  FootprintFrame f;
  f.h = glm::dot(o - u, n);
  f.pa = glm::dot(u - o, ex);
  f.pb = glm::dot(u - o, ey);
  f.tau = double(cam.texel);
  f.w = double(cam.width);
  f.h_img = double(cam.height);
  f.ulen = glm::length(u);
  f.width = cam.width;
  f.height = cam.height;
  return f;
}

namespace detail {
/// fmax / fmin with their NaN rule (a NaN operand yields the other) without a libm call.
LFC_HOST_DEVICE inline double maxd(double a, double b) {
  return (a > b || b != b) ? a : b;
}
LFC_HOST_DEVICE inline double mind(double a, double b) {
  return (a < b || b != b) ? a : b;
}

/// How far float ray sampling's image coordinates may stray from the exact projection, in
/// texels, for points whose depth is at least zmin (s_max = h / zmin), frame coordinates
/// at most lmax and error dv.
LFC_HOST_DEVICE inline double projection_error(const FootprintFrame& c, double s_max, double zmin,
                                               double lmax, double dv) {
  return (s_max * dv * (1.0 + lmax / zmin) + 1e-6 * (fabs(c.pa) + fabs(c.pb) + s_max * lmax)) /
             c.tau +
         1e-3;
}

/// The texels the bilinear taps of image points in [xmin, xmax] x [ymin, ymax], each off
/// by up to err, may read: taps of x are floor(x - 0.5) and floor(x - 0.5) + 1, clamped.
LFC_HOST_DEVICE inline void tap_rect(const FootprintFrame& c, double xmin, double xmax,
                                     double ymin, double ymax, double err, TexelRect& out) {
  const double lx = floor(xmin - err - 0.5), hx = floor(xmax + err - 0.5) + 1.0;
  const double ly = floor(ymin - err - 0.5), hy = floor(ymax + err - 0.5) + 1.0;
  out.x0 = std::uint32_t(clampd(lx, 0.0, c.w - 1.0));
  out.x1 = std::uint32_t(clampd(hx, 0.0, c.w - 1.0));
  out.y0 = std::uint32_t(clampd(ly, 0.0, c.h_img - 1.0));
  out.y1 = std::uint32_t(clampd(hy, 0.0, c.h_img - 1.0));
}
}  // namespace detail

namespace detail {
/// The texels bilinear ray sampling may read for image points in the convex polygon `img`
/// (projected vertices, each off by up to `err` texels). Samples outside [0, W] x [0, H]
/// are transparent and read nothing: `img` is clipped (in place) against the sides some
/// vertex lies beyond (the others keep every vertex); all vertices beyond one side:
/// nothing is read (false).
LFC_HOST_DEVICE inline bool window_footprint(const FootprintFrame& c, Poly2& img, double err,
                                             TexelRect& out) {
  const double w = c.w, h_img = c.h_img;
  int beyond[4] = {0, 0, 0, 0};
  for (int i = 0; i < img.n; ++i) {
    beyond[0] += !(img.x[i] >= -err);
    beyond[1] += !(img.x[i] <= w + err);
    beyond[2] += !(img.y[i] >= -err);
    beyond[3] += !(img.y[i] <= h_img + err);
  }
  const Poly2* poly = &img;
  Poly2 tmp;
  if (beyond[0] | beyond[1] | beyond[2] | beyond[3]) {
    for (int side = 0; side < 4; ++side)
      if (beyond[side] == img.n) return false;
    Poly2* a = &img;
    Poly2* b = &tmp;
    for (int side = 0; side < 4; ++side) {
      if (!beyond[side]) continue;
      if (side < 2)
        clip_axis<false>(*a, side == 1, side == 1 ? w + err : err, *b);
      else
        clip_axis<true>(*a, side == 3, side == 3 ? h_img + err : err, *b);
      Poly2* t = a;
      a = b;
      b = t;
    }
    if (a->n == 0) return false;
    poly = a;
  }
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < poly->n; ++i) {
    xmin = mind(xmin, poly->x[i]);
    xmax = maxd(xmax, poly->x[i]);
    ymin = mind(ymin, poly->y[i]);
    ymax = maxd(ymax, poly->y[i]);
  }
  tap_rect(c, xmin, xmax, ymin, ymax, err, out);
  return true;
}
}  // namespace detail

/// The texels of a camera that bilinear ray sampling may read for focal-plane points in
/// the convex polygon `p` (1 to 4 vertices, as f - u_k in the camera frame (ex, ey, n)),
/// whose coordinates float ray sampling may get wrong by up to `dv` (clamped to the
/// image). False when it reads none.
LFC_HOST_DEVICE inline bool polygon_footprint(const FootprintFrame& c, const detail::Poly& p,
                                              double dv, TexelRect& out) {
  using detail::maxd;
  using detail::mind;
  const double h = c.h, pa = c.pa, pb = c.pb, tau = c.tau;
  detail::Poly q;
  // Ray sampling accepts float depth > 1e-4 h; keep every exact point it may accept.
  const double z_clip = double(LFCamera::kMinDepthFraction) * h * (1.0 - 1e-5) - 2.0 * dv;
  if (!(z_clip > 0.0)) {
    // Depth errors swamp the threshold: any point in front may be sampled anywhere.
    double zmax = -1e300;
    for (int j = 0; j < p.n; ++j) zmax = maxd(zmax, p.z[j]);
    if (!(zmax + 2.0 * dv > 0.0)) return false;
    out = {0u, 0u, c.width - 1u, c.height - 1u};
    return true;
  }
  // Usually every corner is in front and projects into the window: no clipping then.
  bool all_front = true;
  for (int j = 0; j < p.n; ++j) all_front = all_front && p.z[j] >= z_clip;
  if (!all_front) {
    detail::clip_poly(p, 0.0, 0.0, 1.0, -z_clip, q);
    if (q.n == 0) return false;
  }
  const detail::Poly& front = all_front ? p : q;
  // Project; bound the projection error of float ray sampling.
  detail::Poly2 img;
  img.n = front.n;
  double zmin = 1e300, lmax = 0.0;
  for (int i = 0; i < front.n; ++i) {
    const double s = h / front.z[i];
    img.x[i] = (pa + s * front.x[i]) / tau;
    img.y[i] = (pb + s * front.y[i]) / tau;
    zmin = mind(zmin, front.z[i]);
    lmax = maxd(lmax, maxd(fabs(front.x[i]), fabs(front.y[i])));
  }
  return detail::window_footprint(c, img, detail::projection_error(c, h / zmin, zmin, lmax, dv),
                                   out);
}

/// The texels of camera `cam` that bilinear ray sampling of any pixel of the tile may read
/// (clamped to the image). False when it reads none.
LFC_HOST_DEVICE inline bool tile_footprint(const LFCamera& cam, const TileFocalQuad& quad,
                                           TexelRect& out) {
  const FootprintFrame c = footprint_frame(cam);
  const glm::dvec3 u(cam.centre), ex(cam.ex), ey(cam.ey), n(cam.normal);
  detail::Poly p;
  double fmax_len = 0.0;
  p.n = 4;
  for (int j = 0; j < 4; ++j) {
    const glm::dvec3 v = quad.f[j] - u;
    p.x[j] = glm::dot(v, ex);
    p.y[j] = glm::dot(v, ey);
    p.z[j] = glm::dot(v, n);
    fmax_len = detail::maxd(fmax_len, glm::length(quad.f[j]));
  }
  // Error of v = f - u as ray sampling computes it (f's own error plus roundings).
  const double dv = quad.error + 1e-6 * (fmax_len + c.ulen);
  return polygon_footprint(c, p, dv, out);
}

/// Camera k's footprint for one view as affine functions of the continuous pixel position
/// (px, py): f - u_k = a0 + px * ax + py * ay (PinholeCamera::direction at depth t_F), in
/// the camera frame. The same polygon as tile_footprint's, without forming f per corner.
struct FootprintCamera {
  FootprintFrame frame;
  double x[3], y[3], z[3];  ///< coefficients of px, py, 1 of the frame's x, y and z
  /// eye - u_k in the frame: the pixel's ray is e + sigma (f - u_k - e), f at sigma = 1.
  double e[3];
  /// The camera's depth range (LFCamera::depth_near/far) widened by ray sampling's float
  /// error; far <= 0: no depth layer (samples only on the focal plane).
  double depth_near, depth_far;
};
LFC_HOST_DEVICE inline FootprintCamera footprint_camera(const LFCamera& cam,
                                                        const PinholeCamera& view,
                                                        double focal_depth) {
  FootprintCamera fc;
  fc.frame = footprint_frame(cam);
  const glm::dvec3 u(cam.centre), ex(cam.ex), ey(cam.ey), n(cam.normal);
  // pixel_direction_d: forward + ((2 px / W - 1) t aspect) right + ((1 - 2 py / H) t) up,
  // and t aspect 2 / W = 2 t / H.
  const double t = double(view.tan_half_fov_y);
  const double aspect = double(view.width) / double(view.height);
  const double k = 2.0 * t / double(view.height);
  const glm::dvec3 right(view.right), up(view.up);
  const glm::dvec3 a0 = glm::dvec3(view.eye) - u +
                        focal_depth * (glm::dvec3(view.forward) - (t * aspect) * right + t * up);
  const glm::dvec3 ax = (focal_depth * k) * right, ay = (-focal_depth * k) * up;
  const glm::dvec3 axes[3] = {ex, ey, n};
  double* rows[3] = {fc.x, fc.y, fc.z};
  const glm::dvec3 e = glm::dvec3(view.eye) - u;
  for (int i = 0; i < 3; ++i) {
    rows[i][0] = glm::dot(ax, axes[i]);
    rows[i][1] = glm::dot(ay, axes[i]);
    rows[i][2] = glm::dot(a0, axes[i]);
    fc.e[i] = glm::dot(e, axes[i]);
  }
  fc.depth_near = fc.depth_far = 0.0;
  if (cam.has_depth()) {
    fc.depth_near = double(cam.depth_near) * (1.0 - 1e-5);
    fc.depth_far = double(cam.depth_far) * (1.0 + 1e-5);
  }
  return fc;
}

/// Pixel-centre polygon of a pixel rectangle (or one pixel centre) and the float error of
/// its focal-plane points, as tile_footprint bounds it, less the camera's own term.
struct FocalRect {
  double px[4], py[4];
  int n;
  double error;  ///< TileFocalQuad::error + 1e-6 max |f|
};
/// The pixel-centre rectangle of pixels [x0, x1) x [y0, y1); `quad` its focal quad.
LFC_HOST_DEVICE inline FocalRect focal_rect(int x0, int y0, int x1, int y1,
                                            const TileFocalQuad& quad) {
  FocalRect r;
  const double ax = x0 + 0.5, bx = x1 - 0.5, ay = y0 + 0.5, by = y1 - 0.5;
  r.px[0] = ax, r.py[0] = ay;
  r.px[1] = bx, r.py[1] = ay;
  r.px[2] = bx, r.py[2] = by;
  r.px[3] = ax, r.py[3] = by;
  r.n = 4;
  double fmax_len = 0.0;
  for (int j = 0; j < 4; ++j) fmax_len = detail::maxd(fmax_len, glm::length(quad.f[j]));
  r.error = quad.error + 1e-6 * fmax_len;
  return r;
}

/// The rectangle's (or pixel's) focal-plane polygon in camera `fc`'s frame, as
/// polygon_footprint takes it; returns its error bound dv.
LFC_HOST_DEVICE inline double rect_polygon(const FootprintCamera& fc, const FocalRect& r,
                                           detail::Poly& p) {
  p.n = r.n;
  for (int j = 0; j < r.n; ++j) {
    p.x[j] = fc.x[0] * r.px[j] + fc.x[1] * r.py[j] + fc.x[2];
    p.y[j] = fc.y[0] * r.px[j] + fc.y[1] * r.py[j] + fc.y[2];
    p.z[j] = fc.z[0] * r.px[j] + fc.z[1] * r.py[j] + fc.z[2];
  }
  return r.error + 1e-6 * fc.frame.ulen;
}

/// tile_footprint of the rectangle (or pixel) for camera `fc`. A four-corner rectangle
/// wholly in front of the camera, the usual case, is projected with scalar vertices (the
/// general polygon code keeps its vertices in arrays: local memory on the GPU), the same
/// expressions in the same order as polygon_footprint, so the same bits; only a rectangle
/// beyond a side of the image goes on to window_footprint's clipping, and only one that
/// needs clipping in depth (or has NaNs) to polygon_footprint.
LFC_HOST_DEVICE LFC_INLINE bool rect_footprint_focal(const FootprintCamera& fc,
                                                     const FocalRect& r, TexelRect& out) {
  using detail::maxd;
  using detail::mind;
  const FootprintFrame& c = fc.frame;
  const double dv = r.error + 1e-6 * c.ulen;
  const double z_clip = double(LFCamera::kMinDepthFraction) * c.h * (1.0 - 1e-5) - 2.0 * dv;
  auto polygon = [&] {
    detail::Poly p;
    const double pdv = rect_polygon(fc, r, p);
    return polygon_footprint(c, p, pdv, out);
  };
  if (!(r.n == 4 && z_clip > 0.0)) return polygon();
  double x[4], y[4], z[4];
  bool all_front = true;
  LFC_UNROLL for (int j = 0; j < 4; ++j) {
    x[j] = fc.x[0] * r.px[j] + fc.x[1] * r.py[j] + fc.x[2];
    y[j] = fc.y[0] * r.px[j] + fc.y[1] * r.py[j] + fc.y[2];
    z[j] = fc.z[0] * r.px[j] + fc.z[1] * r.py[j] + fc.z[2];
    all_front = all_front && z[j] >= z_clip;
  }
  if (!all_front) return polygon();
  double ix[4], iy[4];
  double zmin = 1e300, lmax = 0.0;
  LFC_UNROLL for (int i = 0; i < 4; ++i) {
    const double s = c.h / z[i];
    ix[i] = (c.pa + s * x[i]) / c.tau;
    iy[i] = (c.pb + s * y[i]) / c.tau;
    zmin = mind(zmin, z[i]);
    lmax = maxd(lmax, maxd(fabs(x[i]), fabs(y[i])));
  }
  const double err = detail::projection_error(c, c.h / zmin, zmin, lmax, dv);
  bool inside = true;
  LFC_UNROLL for (int i = 0; i < 4; ++i)
    inside = inside && ix[i] >= -err && ix[i] <= c.w + err && iy[i] >= -err &&
             iy[i] <= c.h_img + err;
  if (!inside) {
    detail::Poly2 img;
    img.n = 4;
    LFC_UNROLL for (int i = 0; i < 4; ++i) {
      img.x[i] = ix[i];
      img.y[i] = iy[i];
    }
    return detail::window_footprint(c, img, err, out);
  }
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  LFC_UNROLL for (int i = 0; i < 4; ++i) {
    xmin = mind(xmin, ix[i]);
    xmax = maxd(xmax, ix[i]);
    ymin = mind(ymin, iy[i]);
    ymax = maxd(ymax, iy[i]);
  }
  detail::tap_rect(c, xmin, xmax, ymin, ymax, err, out);
  return true;
}

/// rect_footprint of the single pixel centre (px, py), with the error bound of a
/// FocalRect holding it (the same arithmetic as a one-vertex polygon).
LFC_HOST_DEVICE inline bool point_footprint_focal(const FootprintCamera& fc, double px,
                                                  double py, double rect_error, TexelRect& out) {
  const FootprintFrame& c = fc.frame;
  const double x = fc.x[0] * px + fc.x[1] * py + fc.x[2];
  const double y = fc.y[0] * px + fc.y[1] * py + fc.y[2];
  const double z = fc.z[0] * px + fc.z[1] * py + fc.z[2];
  const double dv = rect_error + 1e-6 * c.ulen;
  const double z_clip = double(LFCamera::kMinDepthFraction) * c.h * (1.0 - 1e-5) - 2.0 * dv;
  if (!(z_clip > 0.0)) {
    if (!(z + 2.0 * dv > 0.0)) return false;
    out = {0u, 0u, c.width - 1u, c.height - 1u};
    return true;
  }
  if (!(z >= z_clip)) return false;
  const double s = c.h / z;
  const double ix = (c.pa + s * x) / c.tau, iy = (c.pb + s * y) / c.tau;
  const double lmax = detail::maxd(fabs(x), fabs(y));
  const double err = detail::projection_error(c, s, z, lmax, dv);
  if (!(ix >= -err && ix <= c.w + err && iy >= -err && iy <= c.h_img + err)) return false;
  detail::tap_rect(c, ix, ix, iy, iy, err, out);
  return true;
}

namespace detail {
/// Adds to `out` (a footprint when `any`) the texels depth-aware ray sampling of camera
/// fc may read for the pixel centres (px[i], py[i]), i < n, the corners of a rectangle
/// (or one pixel): its samples lie on the pixels' rays between the camera depths
/// depth_near and depth_far, i.e. in the convex hull of the 2n points where the corner
/// rays cross those two depths (all in front of the camera), whose projection is the
/// hull of theirs; its box, widened by the float error, clamped to the window. A corner
/// ray that does not move away from the camera's plane (or nearly so) makes the whole
/// window possible. Returns whether any texel may be read.
LFC_HOST_DEVICE inline bool add_depth_slab(const FootprintCamera& fc, const double* px,
                                           const double* py, int n, double dv, bool any,
                                           TexelRect& out) {
  const FootprintFrame& c = fc.frame;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  double lmax = 0.0, smax = 1.0;
  const double elen = fabs(fc.e[0]) + fabs(fc.e[1]) + fabs(fc.e[2]);
  const double depths[2] = {fc.depth_near, fc.depth_far};
  for (int i = 0; i < n; ++i) {
    const double fx = fc.x[0] * px[i] + fc.x[1] * py[i] + fc.x[2];
    const double fy = fc.y[0] * px[i] + fc.y[1] * py[i] + fc.y[2];
    const double fz = fc.z[0] * px[i] + fc.z[1] * py[i] + fc.z[2];
    const double dx = fx - fc.e[0], dy = fy - fc.e[1], dz = fz - fc.e[2];
    if (!(dz > 1e-3 * (fabs(dx) + fabs(dy) + dz))) {
      out = {0u, 0u, c.width - 1u, c.height - 1u};
      return true;
    }
    for (int j = 0; j < 2; ++j) {
      const double s = (depths[j] - fc.e[2]) / dz;
      const double x = fc.e[0] + s * dx, y = fc.e[1] + s * dy;
      const double ix = (c.pa + (c.h / depths[j]) * x) / c.tau;
      const double iy = (c.pb + (c.h / depths[j]) * y) / c.tau;
      xmin = mind(xmin, ix);
      xmax = maxd(xmax, ix);
      ymin = mind(ymin, iy);
      ymax = maxd(ymax, iy);
      lmax = maxd(lmax, maxd(fabs(x), fabs(y)));
      smax = maxd(smax, fabs(s));
    }
  }
  // Float sampling: the focal point's error dv (and the eye terms') grows with sigma; the
  // depth point's own roundings are relative to the coordinates.
  const double dvs = (dv + 1e-6 * elen) * (1.0 + smax) + 1e-5 * (fc.depth_far + lmax + elen);
  const double err = projection_error(c, c.h / fc.depth_near, fc.depth_near, lmax, dvs);
  if (!(xmax >= -err && xmin <= c.w + err && ymax >= -err && ymin <= c.h_img + err)) return any;
  TexelRect slab;
  tap_rect(c, xmin, xmax, ymin, ymax, err, slab);
  if (!any) {
    out = slab;
    return true;
  }
  out.x0 = out.x0 < slab.x0 ? out.x0 : slab.x0;
  out.y0 = out.y0 < slab.y0 ? out.y0 : slab.y0;
  out.x1 = out.x1 > slab.x1 ? out.x1 : slab.x1;
  out.y1 = out.y1 > slab.y1 ? out.y1 : slab.y1;
  return true;
}
}  // namespace detail

/// The texels of camera fc that ray sampling of any pixel of the rectangle may read:
/// its focal-plane footprint, and where the camera has a depth layer, its depth slab.
LFC_HOST_DEVICE LFC_INLINE bool rect_footprint(const FootprintCamera& fc, const FocalRect& r,
                                               TexelRect& out) {
  const bool any = rect_footprint_focal(fc, r, out);
  if (!(fc.depth_far > 0.0)) return any;
  return detail::add_depth_slab(fc, r.px, r.py, r.n, r.error + 1e-6 * fc.frame.ulen, any, out);
}

/// rect_footprint of the single pixel centre (px, py).
LFC_HOST_DEVICE inline bool point_footprint(const FootprintCamera& fc, double px, double py,
                                            double rect_error, TexelRect& out) {
  const bool any = point_footprint_focal(fc, px, py, rect_error, out);
  if (!(fc.depth_far > 0.0)) return any;
  return detail::add_depth_slab(fc, &px, &py, 1, rect_error + 1e-6 * fc.frame.ulen, any, out);
}

/// The rectangle tree of page testing (README "Page testing"), one rectangle at a time:
/// the rules PageTester::run (CPU, depth first) and cuda::DevicePageTester (one warp per
/// rectangle, level by level) share, so both take the same decisions on the same doubles.
/// A rectangle with the cameras that may serve its pixels (a superset of what each pixel
/// needs) filters its list with its own region (list_filter); when the region's ball is
/// loose against the reach of the aperture or nearest-camera test it is split
/// (wants_split) and the cameras whose pages a split can still save go down (stays_open);
/// the others are settled: marked with their footprint (whole, or per pixel where a pixel
/// step may jump pages: marks_whole_footprint) or reading nothing.
namespace page_tree {

/// Smallest side of a sub-rectangle that page testing splits a tile into.
constexpr int kMinSplit = 4;
/// A rectangle is split when its p_i ball radius exceeds this fraction of the reach of
/// its aperture / nearest-camera test (the ball's slack then dominates the test).
constexpr double kSplitSlack = 0.05;
/// A camera whose aperture holds a rectangle's whole ball is marked with the rectangle's
/// footprint, not split further, when the footprint has at least this many pixels per
/// page (sparser ones may need the per-pixel path).
constexpr std::uint64_t kDensePixels = 16;
/// Candidate list entries with this bit are settled: their pages are marked (or they
/// read none) for the whole rectangle; they stay in the list for the dmin bound only.
constexpr std::uint32_t kSettled = 0x80000000u;

/// Pixels [x0, x1) x [y0, y1) of the view.
struct PixelRect {
  int x0, y0, x1, y1;
};

/// Tile t's pixels at tile size T in a W x H view.
LFC_HOST_DEVICE inline PixelRect tile_pixels(std::uint32_t t, std::uint32_t tiles_x,
                                             std::uint32_t T, int W, int H) {
  const int x0 = int(t % tiles_x * T), y0 = int(t / tiles_x * T);
  const int x1 = x0 + int(T) < W ? x0 + int(T) : W, y1 = y0 + int(T) < H ? y0 + int(T) : H;
  return {x0, y0, x1, y1};
}

/// |a - b|^2, as CameraIndex computes it.
LFC_HOST_DEVICE inline double distance2(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = a - b;
  return glm::dot(d, d);
}

/// A rectangle's list filter: camera k stays when distance2(u_k, q) < limit2. `dub2` is
/// the smallest distance2 over the incoming list (settled entries included: it bounds
/// dmin). Squared distances; the test keeps a relative 1e-9 more than limit, far below
/// the eps of the region, so rounding cannot drop a camera the exact test keeps.
struct ListFilter {
  double reach;   ///< of the aperture / nearest-camera test
  double limit2;  ///< (reach + ball radius)^2, widened
};
LFC_HOST_DEVICE inline ListFilter list_filter(double aperture_radius, const TileRegion& reg,
                                              double dub2) {
  const double eps = 1e-5 * reg.scale;
  const double dub = sqrt(dub2) * (1.0 + 1e-12);
  const double a = aperture_radius + eps, b = dub + reg.radius + eps;
  ListFilter f;
  f.reach = a < b ? b : a;
  const double limit = f.reach + reg.radius;
  f.limit2 = limit * limit * (1.0 + 1e-9);
  return f;
}

/// Whether a filtered rectangle of w x h pixels keeping `count` cameras is split.
LFC_HOST_DEVICE inline bool wants_split(std::uint32_t count, const TileRegion& reg, double reach,
                                        int w, int h) {
  return count > 1 && reg.radius > kSplitSlack * reach &&
         (w >= 2 * kMinSplit || h >= 2 * kMinSplit);
}

/// Pages of footprint `rect` at page size P.
LFC_HOST_DEVICE inline std::uint64_t footprint_pages(const TexelRect& rect, std::uint32_t P) {
  return std::uint64_t(rect.x1 / P - rect.x0 / P + 1) * (rect.y1 / P - rect.y0 / P + 1);
}

/// Whether camera k (centre u), whose footprint on a rectangle of `pixels` pixels is
/// `rect`, goes down to the quadrants of a split rectangle (else it is marked now): unless
/// its aperture holds the rectangle's whole ball and the footprint is dense (every pixel
/// may read it, and the quadrants' boxes would cover about the same pages).
LFC_HOST_DEVICE inline bool stays_open(bool split, const TexelRect& rect, std::uint32_t P,
                                       std::uint64_t pixels, const glm::dvec3& u,
                                       const TileRegion& reg, double aperture_radius) {
  if (!split) return false;
  const bool dense = kDensePixels * footprint_pages(rect, P) <= pixels;
  return !(dense && glm::length(u - reg.q) + reg.radius <= aperture_radius);
}

/// Whether a settled camera's pages are its footprint's rectangle; otherwise one pixel
/// step may jump pages (a focal plane through the cameras magnifies F onto S_k without
/// bound) and the rectangle's pixels are projected one by one (point_footprint: the same
/// bound for a single ray, so still conservative, and as tight as sampling).
LFC_HOST_DEVICE inline bool marks_whole_footprint(std::uint64_t pages, std::uint64_t pixels) {
  return pages <= 2 * pixels + 4;
}

/// The quadrants of a split rectangle (sides halved where at least 2 kMinSplit), in the
/// host's order; returns how many (1 to 4).
LFC_HOST_DEVICE inline int quadrants(const PixelRect& r, PixelRect out[4]) {
  const int w = r.x1 - r.x0, h = r.y1 - r.y0;
  const int mx = w >= 2 * kMinSplit ? r.x0 + w / 2 : r.x1;
  const int my = h >= 2 * kMinSplit ? r.y0 + h / 2 : r.y1;
  int n = 0;
  out[n++] = {r.x0, r.y0, mx, my};
  if (mx < r.x1) out[n++] = {mx, r.y0, r.x1, my};
  if (my < r.y1) out[n++] = {r.x0, my, mx, r.y1};
  if (mx < r.x1 && my < r.y1) out[n++] = {mx, my, r.x1, r.y1};
  return n;
}

/// Levels of the tree of a T x T tile, the tile (level 0) included: a side splits while
/// it has at least 2 kMinSplit pixels (5 levels at T = 64: sides 64, 32, 16, 8, 4).
LFC_HOST_DEVICE inline int tree_levels(std::uint32_t tile_size) {
  int levels = 1;
  for (std::uint32_t s = tile_size; s >= 2 * kMinSplit; s -= s / 2) ++levels;
  return levels;
}

}  // namespace page_tree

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

  /// Work of the last run (for benchmarks and the README's cost section).
  struct Stats {
    std::uint64_t rects = 0;             ///< tiles and sub-rectangles visited
    std::uint64_t footprints = 0;        ///< (rectangle, camera) footprints projected
    std::uint64_t pixel_footprints = 0;  ///< single-pixel footprints (per-pixel path)
    std::uint64_t covered = 0;           ///< footprints whose pages were all marked already
  };
  const Stats& stats() const { return stats_; }

 private:
  struct Job {
    page_tree::PixelRect px;
    std::uint32_t first, count;  ///< its candidate list in scratch_
  };
  /// What every step of one run reads.
  struct Run {
    const LightField* lf;
    const RenderParams* params;
    const TileCandidates* tiles;
    std::uint32_t page_size;
    double focal_depth, aperture_radius;
    bool have_regions;  ///< tiles carry their regions (build_tile_candidates)
  };
  /// Checks the lists against the view, clears the bitset, computes this view's footprint
  /// records of the listed cameras (page testing projects no other).
  Run begin(const LightField& lf, const RenderParams& params, const TileCandidates& tiles);
  /// The rectangle tree of tile t, depth first (scratch_ only grows within a tile).
  void test_tile(const Run& run, std::uint32_t t);
  /// One rectangle: filter its list, settle or open each camera, push its quadrants.
  void test_rect(const Run& run, const Job& j, const TileRegion& reg);
  /// Marks camera k's pages for footprint `rect` of the rectangle (or per pixel).
  void mark(const Run& run, std::uint32_t k, const TexelRect& rect, const FocalRect& fr,
            const page_tree::PixelRect& px);
  void mark_rect(const CameraPages& c, const TexelRect& rect, std::uint32_t P);
  /// Whether every page of the footprint is marked already (the CPU's extra settle rule:
  /// the quadrants' footprints lie inside it, so they could add none).
  bool covered(const CameraPages& c, const TexelRect& rect, std::uint32_t P) const;
  /// The marked pages in increasing order; clears the bitset.
  void collect(std::vector<PageIndex>& out);

  std::vector<std::uint64_t> bits_;
  std::vector<std::uint32_t> words_;
  std::vector<std::uint32_t> scratch_;
  std::vector<Job> jobs_;
  std::vector<FootprintCamera> fcams_;  ///< this view's footprint records, by camera
  std::vector<std::uint32_t> fstamp_;   ///< run number for which fcams_[k] is valid
  std::uint32_t run_ = 0;
  Stats stats_;
  TileCandidates tiles_;
};

/// Camera k as page testing projects it in a light field of depth slabs: its depth range
/// widened to the union of its slab images' (camera k itself without slabs).
LFCamera slab_union_camera(const LightField& lf, std::uint32_t k);
/// Pages found for the cameras (slab 0's images) name the same tile of every slab: appends
/// page p + s * B (B the pages of one slab) for each page p and slab s >= 1.
void add_slab_pages(const LightField& lf, std::vector<PageIndex>& pages);

/// One-shot page testing of a view at tile size T.
void test_pages(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                std::vector<PageIndex>& out);

}  // namespace lfc
