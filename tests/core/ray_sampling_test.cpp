#include "vtklfc/core/lightfield/ray_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>

#include "lf_test_scene.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/lightfield/page_store_source.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

namespace lfc {
namespace {

using testing::DiscScene;
using testing::RenderedLightField;

constexpr double kPi = 3.14159265358979323846;

LightField spherical_lf(std::uint32_t n, double texel, std::uint32_t page, double ru = 3.0) {
  LightFieldSpec spec;
  spec.camera_count = n;
  spec.texel_size = texel;
  spec.page_size = page;
  spec.surface_distance = ru;
  return build_light_field(testing::cube_grid(33), spec);
}

LightField two_plane_lf(std::uint32_t n, double texel, std::uint32_t page, double dist = 3.0) {
  LightFieldSpec spec;
  spec.parameterization = Parameterization::TwoPlane;
  spec.camera_count = n;
  spec.texel_size = texel;
  spec.page_size = page;
  spec.surface_distance = dist;
  spec.plane_extent = 0.8;
  VolumeGrid g;
  g.nx = g.ny = 33;
  g.nz = 9;
  return build_light_field(g, spec);
}

DiscScene disc_for(const LightField& lf) {
  DiscScene s;
  s.centre = lf.bounds().center();
  s.radius = 0.45 * std::min(lf.bounds().size().x, lf.bounds().size().y);
  s.period = 10.0;
  return s;
}

/// Bilinear of an RGBA8 image at continuous coordinates (texel centres at +0.5), clamped.
glm::dvec4 bilinear(const ImageRGBA8& im, double x, double y) {
  const double gx = x - 0.5, gy = y - 0.5;
  const double fx = gx - std::floor(gx), fy = gy - std::floor(gy);
  auto c = [&](int i, int j) {
    i = std::clamp(i, 0, im.width - 1);
    j = std::clamp(j, 0, im.height - 1);
    const std::uint8_t* p = im.at(i, j);
    return glm::dvec4(p[0], p[1], p[2], p[3]) / 255.0;
  };
  const int ix = int(std::floor(gx)), iy = int(std::floor(gy));
  return (c(ix, iy) * (1 - fx) + c(ix + 1, iy) * fx) * (1 - fy) +
         (c(ix, iy + 1) * (1 - fx) + c(ix + 1, iy + 1) * fx) * fy;
}

struct DProj {
  bool valid = false;
  bool inside = false;
  double x = 0, y = 0;
  double border = 0;  // distance in texels to the window border
};
DProj project_d(const LFCamera& cam, const glm::dvec3& f) {
  DProj r;
  const glm::dvec3 u(cam.centre), o(cam.origin), ex(cam.ex), ey(cam.ey), n(cam.normal);
  const glm::dvec3 v = f - u;
  const double z = glm::dot(v, n), h = glm::dot(o - u, n);
  if (!(z > 1e-4 * h)) return r;
  r.valid = true;
  const double s = h / z;
  r.x = (glm::dot(u - o, ex) + s * glm::dot(v, ex)) / cam.texel;
  r.y = (glm::dot(u - o, ey) + s * glm::dot(v, ey)) / cam.texel;
  r.inside = r.x >= 0 && r.y >= 0 && r.x <= cam.width && r.y <= cam.height;
  r.border = std::min(
      {std::abs(r.x), std::abs(r.y), std::abs(r.x - cam.width), std::abs(r.y - cam.height)});
  return r;
}

/// The rendering camera sitting exactly at a light-field camera, looking along its normal.
PinholeCamera camera_at(const LFCamera& lfc, double fov_deg, int w, int h) {
  PinholeCamera c;
  c.eye = lfc.centre;
  c.forward = lfc.normal;
  c.right = lfc.ex;
  c.up = -lfc.ey;
  c.tan_half_fov_y = float(std::tan(0.5 * fov_deg * kPi / 180.0));
  c.width = w;
  c.height = h;
  return c;
}

/// Renders `params` from a fully rendered light field and checks every pixel against
/// bilinear interpolation of camera k's own image (within rounding) and against the
/// analytic scene (within interpolation error).
void expect_reproduces_camera(const RenderedLightField& r, const DiscScene& scene, std::uint32_t k,
                              const RenderParams& params) {
  TileCandidates tiles;
  build_tile_candidates(r.lf, params, 16, tiles);
  LightFieldFrame frame;
  render_light_field_cpu(r.lf, params, tiles, r.store.table_view(), r.fallback.view(), frame);
  EXPECT_EQ(frame.missing_fraction(), 0.0);
  const LFCamera& cam = r.lf.camera(k);
  const PinholeCamera& pc = params.camera;
  int compared = 0, textured = 0, worst_lsb = 0;
  double err_sum = 0.0, err_max = 0.0;
  for (int y = 0; y < pc.height; ++y)
    for (int x = 0; x < pc.width; ++x) {
      const glm::dvec3 d = pixel_direction_d(pc, x + 0.5, y + 0.5);
      const glm::dvec3 f = glm::dvec3(pc.eye) + double(params.focal_depth) * d;
      const DProj pr = project_d(cam, f);
      ASSERT_TRUE(pr.valid);
      if (pr.border < 1e-2) continue;  // float and double may disagree on "inside"
      const glm::dvec4 expect = pr.inside ? bilinear(r.images[k], pr.x, pr.y) : glm::dvec4(0.0);
      const std::uint8_t* got = frame.colour.at(x, y);
      for (int i = 0; i < 4; ++i) {
        const int diff = std::abs(int(got[i]) - int(std::lround(expect[i] * 255.0)));
        worst_lsb = std::max(worst_lsb, diff);
      }
      ++compared;
      EXPECT_EQ(frame.lod.at(x, y)[0], kLodFull);
      // Analytic truth: the scene along the pixel's ray (the ray from u_k through f).
      const glm::dvec4 truth = scene.trace(glm::dvec3(pc.eye), glm::normalize(d));
      // Away from the disc's edge (alpha step), the error is the bilinear error of a
      // smooth texture: small.
      const glm::dvec3 hit = glm::dvec3(pc.eye) + ((scene.centre.z - pc.eye.z) / d.z) * d;
      const double edge =
          std::abs(glm::length(glm::dvec3(hit.x - scene.centre.x, hit.y - scene.centre.y, 0.0)) -
                   scene.radius);
      // (Cameras that see the disc obliquely compress the texture: compare those facing it.)
      if (pr.inside && edge > 8.0 * r.lf.texel_size() && std::abs(cam.normal.z) > 0.5f) {
        for (int i = 0; i < 4; ++i) {
          const double e = std::abs(got[i] / 255.0 - truth[i]);
          err_sum += e;
          err_max = std::max(err_max, e);
        }
        ++textured;
      }
    }
  EXPECT_GT(compared, pc.width * pc.height / 2);
  EXPECT_LE(worst_lsb, 1) << "camera " << k;
  if (textured > 0) {
    const double mean = err_sum / (4.0 * textured);
    std::printf("camera %u: %d pixels, %d textured: interpolation error mean %.5f max %.5f\n", k,
                compared, textured, mean, err_max);
    EXPECT_LT(mean, 2.0 / 255.0);
    EXPECT_LT(err_max, 12.0 / 255.0);
  }
}

TEST(RaySampling, CameraAtASphericalLightFieldCameraReproducesItsImage) {
  RenderedLightField r{spherical_lf(30, 0.6, 16), {}, {}, {}};
  const DiscScene scene = disc_for(r.lf);
  testing::render_all(r, scene);
  const double radius = r.lf.bounding_radius();
  for (const std::uint32_t k : {0u, 3u, 11u, 26u}) {
    const LFCamera& cam = r.lf.camera(k);
    // Through ViewParams: orbit angles of u_k, distance R_U, focal plane through C.
    const glm::dvec3 dir = glm::normalize(glm::dvec3(cam.centre) - r.lf.bounds().center());
    ViewParams v;
    v.azimuth_deg = std::atan2(dir.y, dir.x) * 180.0 / kPi;
    v.elevation_deg = std::asin(std::clamp(dir.z, -1.0, 1.0)) * 180.0 / kPi;
    v.distance = double(r.lf.surface().radius) / radius;
    v.fov_deg = 2.0 * std::atan(0.5 * cam.height * cam.texel / cam.plane_distance()) * 180.0 / kPi;
    v.focus = 0.0;
    v.aperture = 0.0;
    expect_reproduces_camera(r, scene, k, make_render_params(v, r.lf, 72, 72));
    // Directly, with the light-field camera's own frame and a wider field of view.
    RenderParams p;
    p.camera = camera_at(cam, v.fov_deg * 1.3, 80, 64);
    p.focal_depth = cam.plane_distance();
    p.aperture_radius = 0.f;
    expect_reproduces_camera(r, scene, k, p);
  }
}

TEST(RaySampling, CameraAtATwoPlaneLightFieldCameraReproducesItsImage) {
  RenderedLightField r{two_plane_lf(16, 0.5, 16), {}, {}, {}};
  const DiscScene scene = disc_for(r.lf);
  testing::render_all(r, scene);
  for (const std::uint32_t k : {0u, 5u, 10u, 15u}) {
    const LFCamera& cam = r.lf.camera(k);
    RenderParams p;
    // Off-axis light-field camera, on-axis rendering camera: a field of view that covers
    // the window from u_k.
    p.camera = camera_at(cam, 70.0, 96, 80);
    p.focal_depth = cam.plane_distance();
    p.aperture_radius = 0.f;
    expect_reproduces_camera(r, scene, k, p);
  }
}

/// Mean and max error against the analytic scene for pixels whose ray meets the disc well
/// inside its edge; the focal plane is the disc's plane, so every camera agrees there.
void expect_focused_scene(const RenderedLightField& r, const DiscScene& scene, const ViewParams& v,
                          int w, int h, double mean_tol) {
  LightFieldFrame frame;
  render_view_cpu(r.lf, v, w, h, r.store.table_view(), r.fallback.view(), frame);
  EXPECT_EQ(frame.missing_fraction(), 0.0);
  const RenderParams p = make_render_params(v, r.lf, w, h);
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::dvec3 d = pixel_direction_d(p.camera, x + 0.5, y + 0.5);
      const glm::dvec3 f = glm::dvec3(p.camera.eye) + double(p.focal_depth) * d;
      const double rr = glm::length(glm::dvec3(f.x - scene.centre.x, f.y - scene.centre.y, 0.0));
      if (rr > scene.radius - 3.0) continue;
      const glm::dvec4 truth = scene.colour_at(f);
      const std::uint8_t* got = frame.colour.at(x, y);
      for (int i = 0; i < 4; ++i) {
        const double e = std::abs(got[i] / 255.0 - truth[i]);
        sum += e;
        worst = std::max(worst, e);
      }
      ++n;
    }
  ASSERT_GT(n, 100);
  std::printf("aperture %.2f distance %.2f: %d pixels, error mean %.5f max %.5f\n", v.aperture,
              v.distance, n, sum / (4 * n), worst);
  EXPECT_LT(sum / (4 * n), mean_tol);
  EXPECT_LT(worst, 16.0 / 255.0);
}

TEST(RaySampling, FocalPlaneOnTheSceneReproducesItAtEveryAperture) {
  RenderedLightField r{spherical_lf(60, 0.6, 16), {}, {}, {}};
  const DiscScene scene = disc_for(r.lf);
  testing::render_all(r, scene);
  for (const double a : {0.0, 0.7, 1.5, kFullAperture})
    for (const double dist : {3.0, 1.8, 4.5}) {
      ViewParams v;
      v.elevation_deg = 90.0;  // F through C perpendicular to z: the disc's plane
      v.azimuth_deg = 10.0;
      v.distance = dist;
      v.fov_deg = 40.0;
      v.aperture = a;
      expect_focused_scene(r, scene, v, 64, 48, 2.5 / 255.0);
    }
  RenderedLightField t{two_plane_lf(25, 0.5, 16), {}, {}, {}};
  testing::render_all(t, disc_for(t.lf));
  for (const double a : {0.0, 1.0, kFullAperture})
    for (const double dist : {3.0, 2.0, 5.0}) {
      ViewParams v;
      v.elevation_deg = 90.0;
      v.distance = dist;
      v.fov_deg = 30.0;
      v.aperture = a;
      expect_focused_scene(t, disc_for(t.lf), v, 64, 48, 2.5 / 255.0);
    }
}

/// Camera k's images and fallback all one constant colour.
glm::dvec4 camera_colour(std::uint32_t k) {
  return {((k * 37) % 200 + 30) / 255.0, ((k * 91) % 200 + 30) / 255.0,
          ((k * 53) % 200 + 30) / 255.0, 1.0};
}
RenderedLightField constant_colour_lf(LightField lf) {
  RenderedLightField r{std::move(lf), {}, {}, {}};
  r.store = PageStore(r.lf.layout());
  r.fallback = FallbackLightField(r.lf);
  for (std::uint32_t k = 0; k < r.lf.camera_count(); ++k) {
    const glm::dvec4 c = camera_colour(k);
    auto fill = [&](int w, int h) {
      ImageRGBA8 im(w, h);
      for (int i = 0; i < w * h; ++i)
        for (int j = 0; j < 4; ++j) im.pixels[std::size_t(i) * 4 + j] = testing::to_u8(c[j]);
      return im;
    };
    r.store.put_camera_image(k, fill(int(r.lf.camera(k).width), int(r.lf.camera(k).height)));
    r.fallback.set_image(k, fill(int(r.lf.fallback_width(k)), int(r.lf.fallback_height(k))));
  }
  return r;
}

/// Double-precision ray sampling over the whole camera set (no candidate lists).
struct BrutePixel {
  bool rays = false;
  bool ambiguous = false;  // within float error of a decision boundary
  glm::dvec4 colour{0.0};
  double weight = 0.0, required = 0.0, missing = 0.0;
  double spread = 0.0;  ///< weighted luminance standard deviation of the samples, bytes
  double sum_l = 0.0, sum_l2 = 0.0;  ///< sums of w l and w l^2 over the samples
};
BrutePixel brute_pixel(const LightField& lf, const RenderParams& p,
                       const std::vector<std::int32_t>* slots, int x, int y) {
  BrutePixel out;
  const glm::dvec3 c(p.camera.eye);
  const glm::dvec3 d = pixel_direction_d(p.camera, x + 0.5, y + 0.5);
  const glm::dvec3 f = c + double(p.focal_depth) * d;
  const glm::dvec3 dn = glm::normalize(d);
  double t = 0.0;
  const SurfaceU& s = lf.surface();
  if (s.kind == Parameterization::Spherical) {
    const glm::dvec3 m = glm::dvec3(s.centre) - c;
    const double b = glm::dot(m, dn), k = glm::dot(m, m) - double(s.radius) * s.radius;
    const double disc = b * b - k;
    if (disc < 0.0) return out;
    if (std::abs(disc) < 1e-3 * (b * b + std::abs(k))) out.ambiguous = true;
    const double sq = std::sqrt(disc);
    if (b > 0.0) {
      t = k / (b + sq);
    } else {
      if (k >= 0.0) return out;
      t = b - sq;
    }
    if (std::abs(k) < 1e-4 * double(s.radius) * s.radius) out.ambiguous = true;
  } else {
    const double e = glm::dot(dn, glm::dvec3(s.normal));
    if (e <= 0.0) return out;
    if (e < 1e-3) out.ambiguous = true;
    t = glm::dot(glm::dvec3(s.centre) - c, glm::dvec3(s.normal)) / e;
  }
  out.rays = true;
  const glm::dvec3 pi = c + t * dn;
  const double r = double(p.aperture_radius);
  std::vector<std::pair<std::uint32_t, double>> contrib;
  const double tol =
      1e-4 * (glm::length(c) + glm::length(glm::dvec3(s.centre)) + double(s.radius) + std::abs(t));
  if (r > 0.0)
    for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
      const double dist = glm::length(glm::dvec3(lf.camera(k).centre) - pi);
      if (std::abs(dist - r) < tol) out.ambiguous = true;
      if (dist < r) contrib.push_back({k, 1.0 - dist / r});
    }
  if (contrib.empty()) {
    double best = 1e300, second = 1e300;
    std::uint32_t bk = 0;
    for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
      const double dist = glm::length(glm::dvec3(lf.camera(k).centre) - pi);
      if (dist < best) {
        second = best;
        best = dist;
        bk = k;
      } else if (dist < second) {
        second = dist;
      }
    }
    if (second - best < tol) out.ambiguous = true;
    contrib.push_back({bk, 1.0});
  }
  for (const auto& [k, w] : contrib) {
    out.weight += w;
    const LFCamera& cam = lf.camera(k);
    const DProj pr = project_d(cam, f);
    if (!pr.valid || !pr.inside) {
      if (pr.valid && pr.border < 1e-2) out.ambiguous = true;
      continue;
    }
    if (pr.border < 1e-2) out.ambiguous = true;
    out.required += w;
    out.colour += w * camera_colour(k);
    {
      // The samples' bytes, as the images hold them.
      const glm::dvec4 kc = camera_colour(k);
      const double l = 0.299 * testing::to_u8(kc[0]) + 0.587 * testing::to_u8(kc[1]) +
                       0.114 * testing::to_u8(kc[2]);
      out.sum_l += w * l;
      out.sum_l2 += w * l * l;
    }
    if (slots) {
      const double gx = pr.x - 0.5, gy = pr.y - 0.5;
      if (std::abs(gx - std::round(gx)) < 1e-3 || std::abs(gy - std::round(gy)) < 1e-3)
        out.ambiguous = true;
      const int ix = int(std::floor(gx)), iy = int(std::floor(gy));
      bool missing = false;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const std::uint32_t tx = std::uint32_t(std::clamp(ix + dx, 0, int(cam.width) - 1));
          const std::uint32_t ty = std::uint32_t(std::clamp(iy + dy, 0, int(cam.height) - 1));
          if ((*slots)[lf.layout().view().page_of_texel(k, tx, ty)] == kNotResident) missing = true;
        }
      if (missing) out.missing += w;
    }
  }
  if (out.weight > 0.0) out.colour /= out.weight;
  if (out.required > 0.0) {
    const double m = out.sum_l / out.required;
    out.spread = std::sqrt(std::max(0.0, out.sum_l2 / out.required - m * m));
  }
  return out;
}

TEST(RaySampling, TentWeightsAndNearestCameraFallback) {
  std::mt19937 rng(5);
  for (int param = 0; param < 2; ++param) {
    const RenderedLightField r =
        constant_colour_lf(param == 0 ? spherical_lf(60, 1.0, 16) : two_plane_lf(25, 0.8, 16));
    int checked = 0, nearest_only = 0, blended = 0;
    for (int view = 0; view < 40; ++view) {
      ViewParams v = testing::random_view(rng);
      if (param == 1) v.elevation_deg = 50.0 + 40.0 * (view % 5) / 4.0;
      if (view % 4 == 0) v.aperture = 0.25;  // below the spacing: mostly the nearest alone
      const RenderParams p = make_render_params(v, r.lf, 40, 30);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      LightFieldFrame frame;
      render_light_field_cpu(r.lf, p, tiles, r.store.table_view(), r.fallback.view(), frame,
                             {1, true});
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          const BrutePixel b = brute_pixel(r.lf, p, nullptr, x, y);
          if (b.ambiguous) continue;
          const float* got = frame.colour_float.at(x, y);
          if (!b.rays) {
            EXPECT_EQ(got[3], 0.f);
            continue;
          }
          for (int i = 0; i < 4; ++i)
            ASSERT_NEAR(got[i], b.colour[i], 2e-4) << view << " " << x << "," << y;
          ++checked;
          (b.weight == 1.0 ? nearest_only : blended)++;
        }
    }
    std::printf("%s: %d pixels checked, %d nearest camera only, %d blended\n",
                param == 0 ? "spherical" : "two-plane", checked, nearest_only, blended);
    EXPECT_GT(nearest_only, 1000);
    EXPECT_GT(blended, 1000);
  }
}

// The sample spread (PixelSample::spread, what the compositor blends the preview by) is the
// weighted standard deviation of the contributing samples' luminance: 0 for one sample,
// the brute-force value where several cameras of different colours blend.
TEST(RaySampling, SpreadIsTheWeightedLuminanceDeviationOfTheSamples) {
  std::mt19937 rng(11);
  const RenderedLightField r = constant_colour_lf(spherical_lf(60, 1.0, 16));
  int single = 0, blended = 0, uncertain = 0;
  for (int view = 0; view < 24; ++view) {
    ViewParams v = testing::random_view(rng);
    v.aperture = view % 3 == 0 ? 0.0 : 1.5;
    const RenderParams p = make_render_params(v, r.lf, 40, 30);  // as render_view_cpu's
    LightFieldFrame frame;
    render_view_cpu(r.lf, v, 40, 30, r.store.table_view(), r.fallback.view(), frame, 16,
                    {1, false});
    std::uint64_t over = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        const std::uint8_t got = *frame.spread.at(x, y);
        over += got >= 3 ? 1u : 0u;  // kUncertainSpread 2.55 rounds to 3
        const BrutePixel b = brute_pixel(r.lf, p, nullptr, x, y);
        if (b.ambiguous || !b.rays) continue;
        if (b.weight == 1.0) {
          EXPECT_EQ(got, 0) << view << " " << x << "," << y;
          ++single;
        } else {
          EXPECT_NEAR(double(got), b.spread, 0.51 + 1e-3 * b.spread)
              << view << " " << x << "," << y;
          ++blended;
        }
      }
    // The frame's count uses the unrounded spread: it can differ from the rounded codes
    // only at the threshold.
    EXPECT_NEAR(double(frame.uncertain_pixels), double(over), 0.02 * 1200.0) << view;
    uncertain += int(frame.uncertain_pixels);
  }
  EXPECT_GT(single, 1000);
  EXPECT_GT(blended, 1000);
  EXPECT_GT(uncertain, 1000);  // cameras of different colours disagree
  // One colour everywhere: no spread.
  RenderedLightField same = constant_colour_lf(spherical_lf(60, 1.0, 16));
  for (std::uint32_t k = 0; k < same.lf.camera_count(); ++k) {
    ImageRGBA8 im(int(same.lf.camera(k).width), int(same.lf.camera(k).height));
    std::fill(im.pixels.begin(), im.pixels.end(), std::uint8_t(120));
    same.store.put_camera_image(k, im);
  }
  ViewParams v;
  v.aperture = 1.5;
  LightFieldFrame frame;
  render_view_cpu(same.lf, v, 40, 30, same.store.table_view(), same.fallback.view(), frame);
  for (std::uint8_t s : frame.spread.pixels) EXPECT_EQ(s, 0);
  EXPECT_EQ(frame.uncertain_pixels, 0u);
}

TEST(RaySampling, MissingContributionIsZeroWithEveryPageAndFullWithNone) {
  RenderedLightField r{spherical_lf(40, 0.8, 16), {}, {}, {}};
  testing::SpheresScene scene;
  const glm::dvec3 c = r.lf.bounds().center();
  scene.balls = {{c, 8.0, {0.9, 0.3, 0.2}}, {c + glm::dvec3(9, 4, 3), 4.0, {0.2, 0.8, 0.3}}};
  testing::render_all(r, scene);
  EXPECT_GT(r.store.empty_count(), 0u);  // corners of the windows show no sphere
  EXPECT_GT(r.store.stored_count(), 0u);
  EXPECT_EQ(r.store.missing_count(), 0u);
  const std::vector<std::int32_t> none(r.lf.layout().page_count(), kNotResident);
  const PageTableView none_table{none.data(), nullptr, r.lf.page_size()};
  std::mt19937 rng(9);
  for (int i = 0; i < 25; ++i) {
    const ViewParams v = testing::random_view(rng);
    LightFieldFrame all, empty, lost;
    render_view_cpu(r.lf, v, 48, 36, r.store.table_view(), r.fallback.view(), all);
    render_view_cpu(r.lf, v, 48, 36, none_table, r.fallback.view(), empty);
    render_view_cpu(r.lf, v, 48, 36, none_table, FallbackView{}, lost);
    EXPECT_EQ(all.weight_missing, 0.0);
    EXPECT_DOUBLE_EQ(empty.weight_missing, empty.weight_required);
    if (all.weight_required > 0.0) {
      EXPECT_EQ(all.missing_fraction(), 0.0);
      EXPECT_DOUBLE_EQ(empty.missing_fraction(), 1.0);
    }
    for (int y = 0; y < 36; ++y)
      for (int x = 0; x < 48; ++x) {
        EXPECT_EQ(all.lod.at(x, y)[0], kLodFull);
        EXPECT_EQ(all.missing.at(x, y)[0], 0.f);
        const bool has_rays = empty.missing.at(x, y)[0] > 0.f;
        EXPECT_EQ(empty.lod.at(x, y)[0], has_rays ? kLodFallback : kLodFull);
        EXPECT_EQ(lost.lod.at(x, y)[0], has_rays ? kLodNone : kLodFull);
        if (has_rays) {
          EXPECT_EQ(empty.missing.at(x, y)[0], 1.f);
        }
        EXPECT_EQ(lost.colour.at(x, y)[3], 0);  // nothing to show without pages or fallback
      }
  }
}

TEST(RaySampling, MissingContributionMatchesBruteForceOnRandomResidency) {
  std::mt19937 rng(21);
  for (int param = 0; param < 2; ++param) {
    const RenderedLightField r =
        constant_colour_lf(param == 0 ? spherical_lf(50, 0.9, 8) : two_plane_lf(16, 0.7, 8));
    double worst = 0.0;
    int compared = 0;
    for (int view = 0; view < 30; ++view) {
      ViewParams v = testing::random_view(rng);
      if (param == 1)
        v.elevation_deg = 45.0 + 45.0 * std::uniform_real_distribution<double>(0, 1)(rng);
      std::vector<std::int32_t> slots = r.store.slots();
      const double keep = std::uniform_real_distribution<double>(0.1, 0.9)(rng);
      for (std::int32_t& s : slots)
        if (std::uniform_real_distribution<double>(0, 1)(rng) > keep) s = kNotResident;
      const PageTableView table{slots.data(), r.store.slot_data().data(), r.lf.page_size()};
      const RenderParams p = make_render_params(v, r.lf, 40, 30);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p, 16, tiles);
      LightFieldFrame frame;
      render_light_field_cpu(r.lf, p, tiles, table, r.fallback.view(), frame);
      double bw = 0.0, bm = 0.0, sw = 0.0, sm = 0.0;
      int pixels = 0;
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          const BrutePixel b = brute_pixel(r.lf, p, &slots, x, y);
          if (b.ambiguous || !b.rays) continue;
          bw += b.required;
          bm += b.missing;
          const double frac = b.required > 0.0 ? b.missing / b.required : 0.0;
          EXPECT_NEAR(frame.missing.at(x, y)[0], frac, 1e-5) << view << " " << x << "," << y;
          ++pixels;
        }
      // Frame totals as the launcher reports them include every pixel; compare the
      // fraction over the unambiguous ones, recomputed from the per-pixel map and weights.
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          const BrutePixel b = brute_pixel(r.lf, p, &slots, x, y);
          if (b.ambiguous || !b.rays) continue;
          sw += b.required;
          sm += frame.missing.at(x, y)[0] * b.required;
        }
      if (bw > 0.0) {
        worst = std::max(worst, std::abs(sm / sw - bm / bw));
        compared += pixels;
      }
    }
    std::printf("%s: %d pixels compared, worst frame difference %.2e\n",
                param == 0 ? "spherical" : "two-plane", compared, worst);
    EXPECT_LT(worst, 1e-5);
    EXPECT_GT(compared, 10000);
  }
}

TEST(RaySampling, EmptyPagesArePresentWithZeroColour) {
  RenderedLightField r{spherical_lf(20, 0.8, 16), {}, {}, {}};
  testing::SpheresScene scene;
  scene.balls = {{r.lf.bounds().center(), 6.0, {0.7, 0.6, 0.2}}};
  testing::render_all(r, scene);
  ASSERT_GT(r.store.empty_count(), 0u);
  // The same light field with EMPTY pages held as real all-zero pages in a slot.
  std::vector<std::int32_t> slots = r.store.slots();
  std::vector<std::uint8_t> data = r.store.slot_data();
  const std::int32_t zero_slot = std::int32_t(data.size() / r.store.page_bytes());
  data.resize(data.size() + r.store.page_bytes(), 0);
  for (std::int32_t& s : slots)
    if (s == kEmptyPage) s = zero_slot;
  const PageTableView zeros{slots.data(), data.data(), r.lf.page_size()};
  std::mt19937 rng(4);
  for (int i = 0; i < 20; ++i) {
    const ViewParams v = testing::random_view(rng);
    LightFieldFrame a, b;
    render_view_cpu(r.lf, v, 40, 32, r.store.table_view(), FallbackView{}, a);
    render_view_cpu(r.lf, v, 40, 32, zeros, FallbackView{}, b);
    EXPECT_EQ(a.colour.pixels, b.colour.pixels);
    EXPECT_EQ(a.weight_missing, 0.0);
  }
  // Page store bookkeeping.
  PageStore& st = r.store;
  const std::uint32_t stored = st.stored_count();
  PageIndex some = 0;
  while (st.state(some) != PageState::Stored) ++some;
  std::vector<std::uint8_t> zero(st.page_bytes(), 0);
  st.put(some, zero.data());
  EXPECT_EQ(st.state(some), PageState::Empty);
  EXPECT_EQ(st.stored_count(), stored - 1);
  EXPECT_EQ(st.texels(some), nullptr);
  zero[3] = 1;  // one texel with alpha: not empty
  st.put(some, zero.data());
  EXPECT_EQ(st.state(some), PageState::Stored);
  EXPECT_EQ(st.stored_count(), stored);
  EXPECT_EQ(st.texels(some)[3], 1);
  // The cache's view of the store.
  const PageStoreSource source(st);
  std::vector<std::uint8_t> got(st.page_bytes(), 7);
  source.read_page(some, got.data());
  EXPECT_EQ(std::memcmp(got.data(), st.texels(some), st.page_bytes()), 0);
  PageIndex empty = 0;
  while (st.state(empty) != PageState::Empty) ++empty;
  EXPECT_TRUE(source.page_is_empty(empty));
  source.read_page(empty, got.data());
  EXPECT_TRUE(is_empty_page(got.data(), st.page_size()));
  st.erase(some);
  EXPECT_EQ(st.state(some), PageState::Missing);
  EXPECT_EQ(st.missing_count(), 1u);
  EXPECT_FALSE(source.page_is_empty(some));
  EXPECT_THROW(source.read_page(some, got.data()), Error);
}

TEST(RaySampling, CpuLauncherOutputDoesNotDependOnThreads) {
  RenderedLightField r{spherical_lf(40, 0.8, 16), {}, {}, {}};
  testing::render_all(r, disc_for(r.lf));
  std::vector<std::int32_t> slots = r.store.slots();
  for (std::size_t i = 0; i < slots.size(); i += 3) slots[i] = kNotResident;
  const PageTableView table{slots.data(), r.store.slot_data().data(), r.lf.page_size()};
  ViewParams v;
  v.aperture = 2.0;
  v.distance = 2.2;
  LightFieldFrame one, many;
  render_view_cpu(r.lf, v, 61, 47, table, r.fallback.view(), one, 16, {1, true});
  render_view_cpu(r.lf, v, 61, 47, table, r.fallback.view(), many, 16, {5, true});
  EXPECT_EQ(one.colour.pixels, many.colour.pixels);
  EXPECT_EQ(one.colour_float.pixels, many.colour_float.pixels);
  EXPECT_EQ(one.missing.pixels, many.missing.pixels);
  EXPECT_EQ(one.lod.pixels, many.lod.pixels);
  EXPECT_EQ(one.weight_required, many.weight_required);
  EXPECT_EQ(one.weight_missing, many.weight_missing);
  EXPECT_GT(one.missing_fraction(), 0.0);
  EXPECT_LT(one.missing_fraction(), 1.0);
}

// The launcher's row loop is compiled for AVX2 + FMA where the CPU has it (cpu_dispatch.h);
// this file is compiled for the baseline ISA. With floating-point contraction off the two
// agree bit for bit, which is what lets CUDA's exact kernel match the CPU on any machine.
TEST(RaySampling, CpuLauncherMatchesTheSharedBodyBitForBit) {
  RenderedLightField r{spherical_lf(40, 0.8, 16), {}, {}, {}};
  testing::render_all(r, disc_for(r.lf));
  std::vector<std::int32_t> slots = r.store.slots();
  for (std::size_t i = 0; i < slots.size(); i += 4) slots[i] = kNotResident;
  const PageTableView table{slots.data(), r.store.slot_data().data(), r.lf.page_size()};
  for (const double aperture : {0.0, 1.3, 3.0}) {
    ViewParams v;
    v.aperture = aperture;
    v.distance = 2.4;
    v.azimuth_deg = 17.0;
    const int w = 53, h = 41;
    const RenderParams params = make_render_params(v, r.lf, w, h);
    TileCandidates tiles;
    build_tile_candidates(r.lf, params, 16, tiles);
    LightFieldFrame got;
    render_light_field_cpu(r.lf, params, tiles, table, r.fallback.view(), got, {1, true});
    const RaySamplingInputs in =
        make_ray_sampling_inputs(r.lf, params, tiles, table, r.fallback.view());
    double total = 0.0, missing = 0.0;
    std::size_t differ = 0;
    for (int y = 0; y < h; ++y) {
      double row_total = 0.0, row_missing = 0.0;
      for (int x = 0; x < w; ++x) {
        const PixelSample s = sample_pixel(in, x, y);
        for (int i = 0; i < 4; ++i) differ += got.colour_float.at(x, y)[i] != s.rgba[i];
        const float m = s.required > 0.f ? s.missing / s.required : 0.f;
        differ += *got.missing.at(x, y) != m;
        row_total += s.required;
        row_missing += s.missing;
      }
      total += row_total;
      missing += row_missing;
    }
    EXPECT_EQ(differ, 0u) << "aperture " << aperture;
    EXPECT_EQ(got.weight_required, total) << "aperture " << aperture;
    EXPECT_EQ(got.weight_missing, missing) << "aperture " << aperture;
    EXPECT_GT(total, 0.0);
  }
}

// Depth slabs (README "Depth slabs"): the premultiplied colour of `base` times `alpha` (a
// translucent version of it), and a scene of nothing.
struct TranslucentScene : testing::Scene {
  const testing::Scene* base;
  double alpha;
  TranslucentScene(const testing::Scene& b, double a) : base(&b), alpha(a) {}
  glm::dvec4 trace(const glm::dvec3& o, const glm::dvec3& d) const override {
    return base->trace(o, d) * alpha;
  }
};
struct NothingScene : testing::Scene {
  glm::dvec4 trace(const glm::dvec3&, const glm::dvec3&) const override { return glm::dvec4(0.0); }
};

// Every image j of `lf` (pages and fallback) rendered from the scene of its slab.
RenderedLightField slab_light_field(LightField lf, const std::vector<const testing::Scene*>& scenes) {
  RenderedLightField r{std::move(lf), {}, {}, {}};
  r.store = PageStore(r.lf.layout());
  r.fallback = FallbackLightField(r.lf);
  for (std::uint32_t j = 0; j < r.lf.image_count(); ++j) {
    const testing::Scene& scene = *scenes[r.lf.slab_of_image(j).index];
    r.store.put_camera_image(j, testing::render_camera(r.lf.camera(j), scene));
    r.fallback.set_image(j, testing::render_camera(r.lf.fallback_camera(j), scene));
  }
  return r;
}

LightFieldFrame render_frame(const RenderedLightField& r, const ViewParams& v, int w, int h,
                             const PageTableView& table) {
  LightFieldFrame f;
  render_view_cpu(r.lf, v, w, h, table, r.fallback.view(), f, 16, {0, true});
  return f;
}

// A slab light field samples each candidate's slabs at the same point (no depth layers)
// and composites them front to back before the tent blend: at aperture 0 (one candidate)
// a pixel is the front slab's light field over the back slab's; with a transparent front
// slab it is the back slab's light field at every aperture, bit for bit.
TEST(RaySampling, DepthSlabsCompositeEachCandidateFrontToBack) {
  const LightField whole = spherical_lf(48, 0.7, 8);
  const DiscScene disc = disc_for(whole);
  testing::SpheresScene balls;
  balls.balls = {{whole.bounds().center() + glm::dvec3(3.0, -2.0, 1.0), 7.0, {0.2, 0.7, 0.5}}};
  balls.stripes = 3.0;
  const TranslucentScene front(disc, 0.55);
  const NothingScene nothing;
  const RenderedLightField two = slab_light_field(whole.with_slabs(2), {&front, &balls});
  const RenderedLightField only_front = slab_light_field(whole, {&front});
  const RenderedLightField only_back = slab_light_field(whole, {&balls});
  const RenderedLightField clear_front = slab_light_field(whole.with_slabs(2), {&nothing, &balls});
  ASSERT_EQ(two.lf.image_count(), 96u);
  ASSERT_EQ(two.lf.layout().page_count(), 2u * whole.layout().page_count());
  std::mt19937 rng(77);
  int compared = 0;
  double worst = 0.0;
  for (int i = 0; i < 12; ++i) {
    ViewParams v = testing::random_view(rng);
    v.aperture = 0.0;
    const LightFieldFrame f = render_frame(two, v, 48, 36, two.store.table_view());
    const LightFieldFrame a = render_frame(only_front, v, 48, 36, only_front.store.table_view());
    const LightFieldFrame b = render_frame(only_back, v, 48, 36, only_back.store.table_view());
    EXPECT_EQ(f.missing_fraction(), 0.0);
    for (int y = 0; y < 36; ++y)
      for (int x = 0; x < 48; ++x) {
        const float* pf = f.colour_float.at(x, y);
        const float* pa = a.colour_float.at(x, y);
        const float* pb = b.colour_float.at(x, y);
        for (int c = 0; c < 4; ++c) {
          const double want = double(pa[c]) + (1.0 - double(pa[3])) * double(pb[c]);
          worst = std::max(worst, std::abs(double(pf[c]) - want));
        }
        EXPECT_EQ(f.lod.at(x, y)[0], b.lod.at(x, y)[0]);
        compared += pa[3] > 0.f && pb[3] > 0.f;
      }
    v.aperture = i % 2 ? 1.5 : kFullAperture;
    const LightFieldFrame c = render_frame(clear_front, v, 48, 36, clear_front.store.table_view());
    const LightFieldFrame d = render_frame(only_back, v, 48, 36, only_back.store.table_view());
    EXPECT_EQ(c.colour.pixels, d.colour.pixels) << "view " << i;
    EXPECT_EQ(c.lod.pixels, d.lod.pixels);
  }
  std::printf("%d pixels with both slabs seen; worst |slabs - front over back| %.2e\n", compared,
              worst);
  EXPECT_GT(compared, 500);
  EXPECT_LT(worst, 1e-5);
}

// A slab whose page is not resident is read from its own fallback image and the pixel's
// ray counts as missing: with every back-slab page evicted, a view reads fallback wherever
// it reads a page at all, and the composite over the back slab's fallback agrees.
TEST(RaySampling, DepthSlabsWithoutTheirPagesReadTheirOwnFallback) {
  const LightField whole = spherical_lf(40, 0.8, 8);
  const DiscScene disc = disc_for(whole);
  const TranslucentScene front(disc, 0.5);
  const RenderedLightField two = slab_light_field(whole.with_slabs(2), {&front, &disc});
  std::vector<std::int32_t> slots = two.store.slots();
  const PageIndex per_slab = two.lf.layout().page_count() / 2;
  for (PageIndex p = per_slab; p < slots.size(); ++p) slots[p] = kNotResident;
  const PageTableView table{slots.data(), two.store.slot_data().data(), two.lf.page_size()};
  std::mt19937 rng(78);
  int reading = 0;
  for (int i = 0; i < 10; ++i) {
    const ViewParams v = testing::random_view(rng);
    const LightFieldFrame f = render_frame(two, v, 40, 30, table);
    if (f.weight_required <= 0.0) continue;
    ++reading;
    EXPECT_NEAR(f.missing_fraction(), 1.0, 1e-6) << "view " << i;
    const LightFieldFrame all = render_frame(two, v, 40, 30, two.store.table_view());
    EXPECT_EQ(all.missing_fraction(), 0.0);
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x)
        if (all.colour.at(x, y)[3] > 0) {
          EXPECT_EQ(f.lod.at(x, y)[0], kLodFallback);
        }
  }
  EXPECT_GT(reading, 4);
}

}  // namespace
}  // namespace lfc
