#include "vtklfc/vtk/lightfield_views.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/geometric.hpp>

#include "vtklfc/core/compositor/compositor.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/ray_sampling.h"

namespace lfc::scene {

namespace {

// `x` moved onto U: along the ray from the centre (sphere), perpendicular (plane).
glm::dvec3 onto_surface(const LightField& lf, const glm::dvec3& x) {
  const SurfaceU& s = lf.surface();
  const glm::dvec3 c(s.centre);
  if (lf.parameterization() == Parameterization::Spherical) {
    const glm::dvec3 d = x - c;
    const double len = glm::length(d);
    const glm::dvec3 dir = len > 0.0 ? d / len : glm::dvec3(0.0, 0.0, 1.0);
    return c + double(s.radius) * dir;
  }
  const glm::dvec3 n = glm::normalize(glm::dvec3(s.normal));
  return x - glm::dot(x - c, n) * n;
}

// The points of U equidistant from a, b, c (all on U): two on the sphere (on either side
// of their plane), one on the plane. Returns how many (0 when the three are (nearly)
// collinear).
int surface_circumcentres(const LightField& lf, const glm::dvec3& a, const glm::dvec3& b,
                          const glm::dvec3& c, glm::dvec3 out[2]) {
  const glm::dvec3 ab = b - a, ac = c - a;
  const glm::dvec3 n = glm::cross(ab, ac);
  const double n2 = glm::dot(n, n);
  if (!(n2 > 1e-18 * glm::dot(ab, ab) * glm::dot(ac, ac))) return 0;
  if (lf.parameterization() == Parameterization::Spherical) {
    // Points equidistant from all three lie on the line through the sphere's centre
    // perpendicular to their plane; it meets the sphere on both sides. Which one is a
    // Voronoi vertex depends on the other cameras (with few cameras, the far side can be).
    const SurfaceU& s = lf.surface();
    const glm::dvec3 centre(s.centre);
    const glm::dvec3 dir = n / std::sqrt(n2);
    out[0] = centre + double(s.radius) * dir;
    out[1] = centre - double(s.radius) * dir;
    return 2;
  }
  // Circumcentre of the triangle in its plane (the plane U).
  out[0] = a +
           (glm::dot(ac, ac) * glm::cross(n, ab) + glm::dot(ab, ab) * glm::cross(ac, n)) /
               (2.0 * n2);
  return 1;
}

}  // namespace

glm::dvec3 point_between_cameras(const LightField& lf, const glm::dvec3& near_in,
                                 double* distance) {
  LFC_CHECK_MSG(lf.camera_count() >= 3,
                "a point between cameras needs at least 3 cameras, the light field has "
                    << lf.camera_count());
  const glm::dvec3 near = onto_surface(lf, near_in);
  const CameraIndex& index = lf.index();
  // Candidates from the cameras around `near`; widen until a valid vertex turns up.
  for (std::uint32_t k = std::min<std::uint32_t>(8, lf.camera_count());;
       k = std::min<std::uint32_t>(2 * k, lf.camera_count())) {
    std::vector<std::uint32_t> ids;
    index.k_nearest(near, k, ids);
    bool found = false;
    glm::dvec3 best(0.0);
    double best_to_near = 0.0, best_dist = 0.0;
    for (std::size_t i = 0; i < ids.size(); ++i)
      for (std::size_t j = i + 1; j < ids.size(); ++j)
        for (std::size_t m = j + 1; m < ids.size(); ++m) {
          const glm::dvec3 a = index.point(ids[i]), b = index.point(ids[j]),
                           c = index.point(ids[m]);
          glm::dvec3 vs[2];
          const int nv = surface_circumcentres(lf, a, b, c, vs);
          for (int q = 0; q < nv; ++q) {
            const glm::dvec3 v = vs[q];
            const double r = glm::length(v - a);
            double d = 0.0;
            index.nearest(v, &d);
            // A Voronoi vertex: no camera closer than the three (up to rounding).
            if (d < r * (1.0 - 1e-9) - 1e-12) continue;
            const double to_near = glm::length(v - near);
            if (!found || to_near < best_to_near) {
              found = true;
              best = v;
              best_to_near = to_near;
              best_dist = d;
            }
          }
        }
    if (found) {
      if (distance) *distance = best_dist;
      return best;
    }
    LFC_CHECK_MSG(k < lf.camera_count(), "no point between cameras found (degenerate layout)");
  }
}

ViewParams view_from_eye(const LightField& lf, const glm::dvec3& eye, const ViewParams& base) {
  const glm::dvec3 d = eye - lf.bounds().center();
  const double len = glm::length(d);
  LFC_CHECK_MSG(len > 0.0, "view_from_eye: the eye is at the volume centre");
  const glm::dvec3 dir = d / len;
  ViewParams v = base;
  v.elevation_deg = std::asin(std::clamp(dir.z, -1.0, 1.0)) * 180.0 / M_PI;
  // At the poles the azimuth only turns the image: keep the base's there, also for an eye
  // a float rounding off the pole (a plane camera grid's centre cell), so that the picture
  // keeps its orientation.
  if (std::hypot(dir.x, dir.y) > 1e-5) v.azimuth_deg = std::atan2(dir.y, dir.x) * 180.0 / M_PI;
  v.distance = len / lf.bounding_radius();
  return v;
}

std::vector<std::int32_t> resident_subset(const PageStore& store, double fraction,
                                          std::uint32_t seed) {
  LFC_CHECK_MSG(fraction >= 0.0 && fraction <= 1.0,
                "resident fraction " << fraction << " (0 to 1)");
  std::vector<std::int32_t> table = store.slots();
  if (fraction >= 1.0) return table;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (std::int32_t& e : table)
    if (e >= 0 && !(uni(rng) < fraction)) e = kNotResident;
  return table;
}

ImageRGBA8 sources_map(const LightFieldFrame& frame) {
  const int w = frame.lod.width, h = frame.lod.height;
  LFC_CHECK_MSG(frame.colour.width == w && frame.colour.height == h,
                "sources map: colour and level-of-detail images differ in size");
  ImageRGBA8 out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t lod = *frame.lod.at(x, y);
      const CompositorSource s = lod == kLodFull       ? CompositorSource::FullLightField
                                 : lod == kLodFallback ? CompositorSource::Fallback
                                                       : CompositorSource::None;
      std::uint8_t* p = out.at(x, y);
      source_colour(s, p);
      const double shade = 0.3 + 0.7 * frame.colour.at(x, y)[3] / 255.0;
      for (int c = 0; c < 3; ++c) p[c] = std::uint8_t(std::lround(p[c] * shade));
    }
  return out;
}

ImageGray8 missing_map(const LightFieldFrame& frame) {
  ImageGray8 out(frame.missing.width, frame.missing.height);
  for (std::size_t i = 0; i < out.pixels.size(); ++i)
    out.pixels[i] =
        std::uint8_t(std::lround(std::clamp(frame.missing.pixels[i], 0.f, 1.f) * 255.f));
  return out;
}

}  // namespace lfc::scene
