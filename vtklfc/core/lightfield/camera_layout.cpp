#include "vtklfc/core/lightfield/camera_layout.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Largest camera image side; larger windows mean a texel size far below the scene's needs.
constexpr double kMaxImageSide = 65536.0;

glm::vec3 to_float(const glm::dvec3& v) {
  return glm::vec3(v);
}
}  // namespace

std::vector<glm::dvec3> fibonacci_directions(std::uint32_t n) {
  std::vector<glm::dvec3> dirs;
  dirs.reserve(n);
  const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
  for (std::uint32_t i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / double(n);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * double(i);
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return dirs;
}

LFCamera make_window_camera(const glm::dvec3& centre, const glm::dvec3& view_dir,
                            const glm::dvec3& plane_point, const glm::dvec3& right_hint,
                            const Box& box, double texel) {
  LFC_CHECK_MSG(texel > 0.0 && std::isfinite(texel), "texel size " << texel);
  const glm::dvec3 n = glm::normalize(view_dir);
  glm::dvec3 ex = right_hint - glm::dot(right_hint, n) * n;
  LFC_CHECK_MSG(glm::length(ex) > 1e-12, "image x axis parallel to the view direction");
  ex = glm::normalize(ex);
  const glm::dvec3 ey = glm::cross(n, ex);
  const double h = glm::dot(plane_point - centre, n);
  LFC_CHECK_MSG(h > 0.0, "image plane behind the camera");
  double amin = std::numeric_limits<double>::infinity(), amax = -amin, bmin = amin, bmax = -amin;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 x{(c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y,
                       (c & 4) ? box.hi.z : box.lo.z};
    const double z = glm::dot(x - centre, n);
    LFC_CHECK_MSG(z > 1e-9 * h, "volume box corner behind light-field camera");
    const glm::dvec3 q = centre + (h / z) * (x - centre) - plane_point;
    amin = std::min(amin, glm::dot(q, ex));
    amax = std::max(amax, glm::dot(q, ex));
    bmin = std::min(bmin, glm::dot(q, ey));
    bmax = std::max(bmax, glm::dot(q, ey));
  }
  const double w = std::max(1.0, std::ceil((amax - amin) / texel - 1e-9));
  const double hgt = std::max(1.0, std::ceil((bmax - bmin) / texel - 1e-9));
  if (w > kMaxImageSide || hgt > kMaxImageSide)
    throw Error("light-field camera image of " + std::to_string(w) + " x " + std::to_string(hgt) +
                " texels is too large (texel size " + std::to_string(texel) + ")");
  // Centre the whole-texel window on the projected box.
  const double a0 = 0.5 * (amin + amax) - 0.5 * w * texel;
  const double b0 = 0.5 * (bmin + bmax) - 0.5 * hgt * texel;
  LFCamera cam;
  cam.centre = to_float(centre);
  cam.origin = to_float(plane_point + a0 * ex + b0 * ey);
  cam.ex = to_float(ex);
  cam.ey = to_float(ey);
  cam.normal = to_float(n);
  cam.texel = float(texel);
  cam.width = std::uint32_t(w);
  cam.height = std::uint32_t(hgt);
  return cam;
}

std::vector<LFCamera> spherical_cameras(const Box& box, const glm::dvec3& centre, double radius,
                                        const std::vector<glm::dvec3>& dirs, double texel,
                                        const Box* window) {
  double box_radius = 0.0;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 x{(c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y,
                       (c & 4) ? box.hi.z : box.lo.z};
    box_radius = std::max(box_radius, glm::length(x - centre));
  }
  LFC_CHECK_MSG(radius > box_radius, "sphere U (radius " << radius
                                                         << ") must enclose the volume box (radius "
                                                         << box_radius << ")");
  std::vector<LFCamera> cams;
  cams.reserve(dirs.size());
  for (const glm::dvec3& d : dirs) {
    const glm::dvec3 u = centre + radius * d;
    const glm::dvec3 n = -d;
    // right = forward x up with up = the stack axis, as for the rendering camera.
    glm::dvec3 right = glm::cross(n, glm::dvec3(0.0, 0.0, 1.0));
    if (glm::length(right) < 1e-9) right = glm::dvec3(1.0, 0.0, 0.0);
    cams.push_back(make_window_camera(u, n, centre, right, window ? *window : box, texel));
  }
  return cams;
}

void TwoPlaneGrid::plane_axes(glm::dvec3& ex, glm::dvec3& ey) const {
  const glm::dvec3 n = -glm::normalize(axis);
  const glm::dvec3 hint =
      std::abs(n.x) < 0.9 ? glm::dvec3(1.0, 0.0, 0.0) : glm::dvec3(0.0, 1.0, 0.0);
  ex = glm::normalize(hint - glm::dot(hint, n) * n);
  ey = glm::cross(n, ex);
}

std::vector<LFCamera> two_plane_cameras(const Box& box, const TwoPlaneGrid& g, double texel,
                                        const Box* window) {
  LFC_CHECK_MSG(g.grid >= 1, "two-plane grid of " << g.grid << " cameras per side");
  LFC_CHECK_MSG(glm::length(g.axis) > 0.0, "two-plane axis is zero");
  const glm::dvec3 a = glm::normalize(g.axis);
  const glm::dvec3 c = box.center();
  // Every box corner must lie strictly below U (on the scene side).
  double top = 0.0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 x{(k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y,
                       (k & 4) ? box.hi.z : box.lo.z};
    top = std::max(top, glm::dot(x - c, a));
  }
  LFC_CHECK_MSG(g.distance > top * 1.0001 + 1e-12,
                "camera plane U (at " << g.distance
                                      << " from the centre) must lie above the volume box (top at "
                                      << top << ")");
  LFC_CHECK_MSG(g.extent >= 0.0 && std::isfinite(g.extent), "two-plane extent " << g.extent);
  glm::dvec3 ex, ey;
  g.plane_axes(ex, ey);
  const double s = g.spacing();
  std::vector<LFCamera> cams;
  cams.reserve(std::size_t(g.grid) * g.grid);
  for (std::uint32_t row = 0; row < g.grid; ++row)
    for (std::uint32_t col = 0; col < g.grid; ++col) {
      const double ox = g.grid > 1 ? -g.extent + s * col : 0.0;
      const double oy = g.grid > 1 ? -g.extent + s * row : 0.0;
      const glm::dvec3 u = c + g.distance * a + ox * ex + oy * ey;
      cams.push_back(make_window_camera(u, -a, c, ex, window ? *window : box, texel));
    }
  return cams;
}

LayoutStats layout_stats(const CameraIndex& index) {
  LayoutStats s;
  if (index.size() < 2) return s;
  s.min_spacing = std::numeric_limits<double>::infinity();
  double sum = 0.0;
  std::vector<std::uint32_t> nn;
  for (std::uint32_t k = 0; k < index.size(); ++k) {
    index.k_nearest(index.point(k), 2, nn);
    // nn[0] is k itself unless another camera coincides with it (distance 0 either way).
    const std::uint32_t other = nn[0] == k ? nn[1] : nn[0];
    const double d = glm::length(index.point(other) - index.point(k));
    s.min_spacing = std::min(s.min_spacing, d);
    s.max_spacing = std::max(s.max_spacing, d);
    sum += d;
  }
  s.mean_spacing = sum / index.size();
  return s;
}

double sphere_covering_radius_bound(const CameraIndex& index, const glm::dvec3& centre,
                                    double radius, double tolerance) {
  LFC_CHECK_MSG(index.size() > 0, "covering radius of an empty layout");
  LFC_CHECK_MSG(radius > 0.0 && tolerance > 0.0, "radius " << radius << " tolerance " << tolerance);
  struct Cell {
    double t0, t1, p0, p1;  // colatitude and azimuth ranges
  };
  auto cell_centre = [&](const Cell& c) {
    const double t = 0.5 * (c.t0 + c.t1), p = 0.5 * (c.p0 + c.p1);
    return centre +
           radius * glm::dvec3(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
  };
  auto cell_radius = [&](const Cell& c) {
    return radius * (std::sin(0.5 * (c.t0 + c.t1)) * 0.5 * (c.p1 - c.p0) + 0.5 * (c.t1 - c.t0));
  };
  // Initial cells about one tenth of the expected camera spacing across.
  const double area_per_camera = 4.0 * kPi * radius * radius / index.size();
  const double h0 = std::min(kPi / 8.0, 0.3 * std::sqrt(area_per_camera) / radius);
  std::vector<Cell> stack;
  const int bands = int(std::ceil(kPi / h0));
  for (int i = 0; i < bands; ++i) {
    const double t0 = kPi * i / bands, t1 = kPi * (i + 1) / bands;
    const double smax =
        (t0 <= 0.5 * kPi && t1 >= 0.5 * kPi) ? 1.0 : std::max(std::sin(t0), std::sin(t1));
    const int sectors = std::max(1, int(std::ceil(2.0 * kPi * smax / h0)));
    for (int j = 0; j < sectors; ++j)
      stack.push_back({t0, t1, 2.0 * kPi * j / sectors, 2.0 * kPi * (j + 1) / sectors});
  }
  double lower = 0.0;
  std::vector<double> dist(stack.size());
  for (std::size_t i = 0; i < stack.size(); ++i) {
    index.nearest(cell_centre(stack[i]), &dist[i]);
    lower = std::max(lower, dist[i]);
  }
  double upper = lower;
  // Depth-first branch and bound; the initial distances are reused once.
  std::vector<std::pair<Cell, double>> work;
  work.reserve(stack.size());
  for (std::size_t i = 0; i < stack.size(); ++i) work.push_back({stack[i], dist[i]});
  while (!work.empty()) {
    const auto [cell, d] = work.back();
    work.pop_back();
    const double rc = cell_radius(cell);
    if (d + rc <= lower) continue;  // nothing in this cell is farther than a known point
    if (rc <= tolerance) {
      upper = std::max(upper, d + rc);
      continue;
    }
    // Split the longer side (in arc length) in two.
    const double along_phi = std::sin(0.5 * (cell.t0 + cell.t1)) * (cell.p1 - cell.p0);
    Cell a = cell, b = cell;
    if (along_phi > cell.t1 - cell.t0) {
      a.p1 = b.p0 = 0.5 * (cell.p0 + cell.p1);
    } else {
      a.t1 = b.t0 = 0.5 * (cell.t0 + cell.t1);
    }
    for (const Cell& c : {a, b}) {
      double dc = 0.0;
      index.nearest(cell_centre(c), &dc);
      lower = std::max(lower, dc);
      work.push_back({c, dc});
    }
  }
  return std::max(upper, lower);
}

}  // namespace lfc
