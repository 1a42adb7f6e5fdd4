// Analytic scenes and small light fields for the light-field tests: camera images are
// ray-cast on the CPU from procedural scenes, so every expected value is known exactly.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/depth_field.h"
#include "vtklfc/core/lightfield/depth_slab.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"

namespace lfc::testing {

/// A scene answers the premultiplied RGBA seen along a ray (origin, unit direction).
struct Scene {
  virtual ~Scene() = default;
  virtual glm::dvec4 trace(const glm::dvec3& o, const glm::dvec3& d) const = 0;
  /// Ray parameter of the visible surface along the ray (opaque scenes), false: none.
  virtual bool hit(const glm::dvec3& o, const glm::dvec3& d, double& t) const {
    (void)o, (void)d, (void)t;
    return false;
  }
  /// What the ray sees of the part of the scene at depths [near, far) along `n` (a depth
  /// slab, depth_slab.h). The default suits one surface: all of it or nothing.
  virtual glm::dvec4 trace_within(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& n,
                                  double near, double far) const {
    double t;
    if (!hit(o, d, t)) return trace(o, d);
    const double depth = t * glm::dot(d, n);
    return depth >= near && depth < far ? trace(o, d) : glm::dvec4(0.0);
  }
  /// The visible surface inside the slab [near, far), as hit() finds it in the whole scene.
  virtual bool hit_within(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& n,
                          double near, double far, double& t) const {
    if (!hit(o, d, t)) return false;
    const double depth = t * glm::dot(d, n);
    return depth >= near && depth < far;
  }
};

/// A textured disc in the plane z = centre.z (through the volume centre): smooth colour
/// pattern of period `period`, alpha 1 inside the disc, 0 outside.
struct DiscScene : Scene {
  glm::dvec3 centre{0.0};
  double radius = 1.0;
  double period = 1.0;
  glm::dvec4 colour_at(const glm::dvec3& x) const {
    const double k = 2.0 * 3.14159265358979 / period;
    const double r = 0.5 + 0.4 * std::sin(k * (x.x - centre.x));
    const double g = 0.5 + 0.4 * std::cos(k * (x.y - centre.y));
    const double b = 0.5 + 0.3 * std::sin(k * 0.7 * (x.x + x.y));
    return {r, g, b, 1.0};
  }
  glm::dvec4 trace(const glm::dvec3& o, const glm::dvec3& d) const override {
    double t;
    return hit(o, d, t) ? colour_at(o + t * d) : glm::dvec4(0.0);
  }
  bool hit(const glm::dvec3& o, const glm::dvec3& d, double& t) const override {
    if (std::abs(d.z) < 1e-12) return false;
    t = (centre.z - o.z) / d.z;
    if (t <= 0.0) return false;
    const glm::dvec3 x = o + t * d;
    return glm::length(glm::dvec3(x.x - centre.x, x.y - centre.y, 0.0)) <= radius;
  }
};

/// A few opaque spheres, Lambert-shaded by a fixed light, nearest hit wins.
struct SpheresScene : Scene {
  struct Ball {
    glm::dvec3 c;
    double r;
    glm::dvec3 colour;
  };
  std::vector<Ball> balls;
  /// A texture on the balls (period in world units; 0: plain Lambert shading).
  double stripes = 0.0;
  int nearest(const glm::dvec3& o, const glm::dvec3& d, double& best) const {
    best = 1e300;
    int which = -1;
    for (std::size_t i = 0; i < balls.size(); ++i) {
      const Ball& b = balls[i];
      const glm::dvec3 m = b.c - o;
      const double bb = glm::dot(m, d), disc = bb * bb - (glm::dot(m, m) - b.r * b.r);
      if (disc < 0.0) continue;
      const double t = bb - std::sqrt(disc);
      if (t <= 0.0 || t >= best) continue;
      best = t;
      which = int(i);
    }
    return which;
  }
  glm::dvec4 trace(const glm::dvec3& o, const glm::dvec3& d) const override {
    double t;
    const int i = nearest(o, d, t);
    if (i < 0) return glm::dvec4(0.0);
    const Ball& b = balls[std::size_t(i)];
    const glm::dvec3 x = o + t * d;
    const glm::dvec3 n = glm::normalize(x - b.c);
    double shade =
        0.35 + 0.65 * std::max(0.0, glm::dot(n, glm::normalize(glm::dvec3(0.3, -0.5, 0.8))));
    if (stripes > 0.0)
      shade *= 0.6 + 0.4 * std::sin(2.0 * 3.14159265358979 * (x.x + 0.7 * x.y + 0.4 * x.z) / stripes);
    return glm::dvec4(b.colour * shade, 1.0);
  }
  bool hit(const glm::dvec3& o, const glm::dvec3& d, double& t) const override {
    return nearest(o, d, t) >= 0;
  }
};

inline std::uint8_t to_u8(double v) {
  return std::uint8_t(std::lround(std::min(1.0, std::max(0.0, v)) * 255.0));
}

/// Camera image of `cam` ray-cast from `scene` (one ray through each texel centre).
inline ImageRGBA8 render_camera(const LFCamera& cam, const Scene& scene) {
  ImageRGBA8 img(int(cam.width), int(cam.height));
  const glm::dvec3 u(cam.centre);
  for (std::uint32_t y = 0; y < cam.height; ++y)
    for (std::uint32_t x = 0; x < cam.width; ++x) {
      const glm::dvec3 s(cam.unproject(float(x) + 0.5f, float(y) + 0.5f));
      const glm::dvec4 c = scene.trace(u, glm::normalize(s - u));
      std::uint8_t* p = img.at(int(x), int(y));
      for (int i = 0; i < 4; ++i) p[i] = to_u8(c[i]);
    }
  return img;
}

/// Image j of `lf` through `cam` (the image's camera, or its fallback camera): with depth
/// slabs, the part of the scene in image j's slab.
inline ImageRGBA8 render_image(const LightField& lf, std::uint32_t j, const LFCamera& cam,
                               const Scene& scene) {
  if (lf.slab_count() <= 1) return render_camera(cam, scene);
  double near, far;
  slab_depths(cam, lf.bounds(), lf.slab_of_image(j), near, far);
  ImageRGBA8 img(int(cam.width), int(cam.height));
  const glm::dvec3 u(cam.centre), n(cam.normal);
  for (std::uint32_t y = 0; y < cam.height; ++y)
    for (std::uint32_t x = 0; x < cam.width; ++x) {
      const glm::dvec3 s(cam.unproject(float(x) + 0.5f, float(y) + 0.5f));
      const glm::dvec4 c = scene.trace_within(u, glm::normalize(s - u), n, near, far);
      std::uint8_t* p = img.at(int(x), int(y));
      for (int i = 0; i < 4; ++i) p[i] = to_u8(c[i]);
    }
  return img;
}

/// A light field with every page rendered and a complete fallback.
struct RenderedLightField {
  LightField lf;
  PageStore store;
  FallbackLightField fallback;
  std::vector<ImageRGBA8> images;  ///< full-resolution camera images
};

inline void render_all(RenderedLightField& r, const Scene& scene) {
  r.store = PageStore(r.lf.layout());
  r.fallback = FallbackLightField(r.lf);
  r.images.clear();
  for (std::uint32_t k = 0; k < r.lf.image_count(); ++k) {
    r.images.push_back(render_image(r.lf, k, r.lf.camera(k), scene));
    r.store.put_camera_image(k, r.images.back());
    r.fallback.set_image(k, render_image(r.lf, k, r.lf.fallback_camera(k), scene));
  }
}

/// Camera k's depth layer at `factor` from an opaque scene's surfaces (texels that miss
/// every surface hold the volume centre's depth), into `field`; sets the light field's
/// depth ranges from the field when it is complete.
/// Camera k's depth layer as w x h floats at `factor` (w x h as DepthField makes them).
inline std::vector<float> depth_layer_values(const LightField& lf, std::uint32_t k,
                                             const Scene& scene, std::uint32_t factor,
                                             std::uint32_t w, std::uint32_t h) {
  const LFCamera& cam = lf.camera(k);
  const glm::dvec3 u(cam.centre), n(cam.normal);
  double centre_depth = glm::dot(lf.bounds().center() - u, n);
  double near = -1e300, far = 1e300;  // with depth slabs: image k's slab
  if (lf.slab_count() > 1) {
    slab_depths(cam, lf.bounds(), lf.slab_of_image(k), near, far);
    centre_depth = std::min(std::max(centre_depth, near), std::nextafter(far, near));
  }
  std::vector<float> depth(std::size_t(w) * h);
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x) {
      const glm::dvec3 s(cam.unproject(float((x + 0.5) * factor), float((y + 0.5) * factor)));
      const glm::dvec3 d = glm::normalize(s - u);
      double t;
      const bool found =
          lf.slab_count() > 1 ? scene.hit_within(u, d, n, near, far, t) : scene.hit(u, d, t);
      depth[std::size_t(y) * w + x] = float(found ? t * glm::dot(d, n) : centre_depth);
    }
  return depth;
}

/// The same depth in each of `planes` planes (an opaque scene's quartiles are its surface).
inline std::vector<float> depth_planes(std::vector<float> one, std::uint32_t planes) {
  const std::size_t n = one.size();
  one.resize(n * planes);
  for (std::uint32_t p = 1; p < planes; ++p)
    std::copy(one.begin(), one.begin() + std::ptrdiff_t(n), one.begin() + std::ptrdiff_t(p * n));
  return one;
}

inline void render_depth_layer(const LightField& lf, std::uint32_t k, const Scene& scene,
                               DepthField& field) {
  field.set_image(k, depth_planes(depth_layer_values(lf, k, scene, field.factor(), field.width(k),
                                                     field.height(k)),
                                  field.planes())
                         .data());
}

inline void render_depth_layers(LightField& lf, const Scene& scene, DepthField& field) {
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) render_depth_layer(lf, k, scene, field);
  std::vector<float> near(lf.image_count()), far(lf.image_count());
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) field.range(k, near[k], far[k]);
  lf.set_depth_ranges(near, far);
}

/// A cube volume grid of n^3 unit voxels.
inline VolumeGrid cube_grid(std::int64_t n) {
  VolumeGrid g;
  g.nx = g.ny = g.nz = n;
  return g;
}

/// A light field around a 33^3 cube (a 33 x 33 x 9 slab for the two-plane
/// parameterization, as for a stack seen from above), U at 3 bounding radii.
inline LightField cube_light_field(Parameterization kind, std::uint32_t cameras, double texel,
                                   std::uint32_t page, double plane_extent = 1.0) {
  LightFieldSpec spec;
  spec.parameterization = kind;
  spec.camera_count = cameras;
  spec.texel_size = texel;
  spec.page_size = page;
  spec.surface_distance = 3.0;
  spec.plane_extent = plane_extent;
  VolumeGrid g = cube_grid(33);
  if (kind == Parameterization::TwoPlane) g.nz = 9;
  return build_light_field(g, spec);
}

/// Random view parameters: eye inside and outside U (distance 0.4 .. 7 bounding radii),
/// every orbit direction, apertures 0 .. full, focus offsets, fov 10 .. 90 degrees.
inline ViewParams random_view(std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  ViewParams v;
  v.azimuth_deg = 360.0 * uni(rng);
  v.elevation_deg = -89.0 + 178.0 * uni(rng);
  const double pick = uni(rng);
  v.distance = pick < 0.15 ? 2.9 + 0.2 * uni(rng)  // near U (R_U = 3)
                           : 0.4 + 6.6 * uni(rng);
  v.fov_deg = 10.0 + 80.0 * uni(rng);
  v.focus = (uni(rng) - 0.3) * 1.5 * v.distance;
  const double a = uni(rng);
  v.aperture = a < 0.2 ? 0.0 : (a < 0.3 ? kFullAperture : kFullAperture * uni(rng));
  return v;
}

}  // namespace lfc::testing
