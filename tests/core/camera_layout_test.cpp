#include "vtklfc/core/lightfield/camera_layout.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {
namespace {

constexpr double kPi = 3.14159265358979323846;

Box test_box() {
  return Box{{0.0, 0.0, 0.0}, {40.0, 30.0, 20.0}};
}

glm::dvec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return glm::normalize(glm::dvec3(n(rng), n(rng), n(rng)));
}

void expect_corners_inside(const LFCamera& cam, const Box& box, double slack) {
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (int c = 0; c < 8; ++c) {
    const glm::vec3 x{float((c & 1) ? box.hi.x : box.lo.x), float((c & 2) ? box.hi.y : box.lo.y),
                      float((c & 4) ? box.hi.z : box.lo.z)};
    glm::vec2 im;
    ASSERT_TRUE(cam.project(x, im));
    xmin = std::min(xmin, double(im.x));
    xmax = std::max(xmax, double(im.x));
    ymin = std::min(ymin, double(im.y));
    ymax = std::max(ymax, double(im.y));
  }
  EXPECT_GE(xmin, -slack);
  EXPECT_GE(ymin, -slack);
  EXPECT_LE(xmax, cam.width + slack);
  EXPECT_LE(ymax, cam.height + slack);
  // Tight: the whole-texel window is centred, so at most one texel is left over per axis.
  EXPECT_LE(cam.width - (xmax - xmin), 1.0 + slack);
  EXPECT_LE(cam.height - (ymax - ymin), 1.0 + slack);
}

TEST(CameraLayout, FibonacciLayoutIsNearUniform) {
  for (const std::uint32_t n : {12u, 50u, 200u, 1000u, 3000u}) {
    const std::vector<glm::dvec3> dirs = fibonacci_directions(n);
    ASSERT_EQ(dirs.size(), n);
    for (const glm::dvec3& d : dirs) EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
    const LayoutStats s = layout_stats(CameraIndex(dirs));
    std::printf("N=%u spacing min %.4f max %.4f mean %.4f uniformity %.3f\n", n, s.min_spacing,
                s.max_spacing, s.mean_spacing, s.uniformity());
    EXPECT_LT(s.uniformity(), 1.3) << n;
    // Near-hexagonal: mean nearest-neighbour distance ~ sqrt(2 A / sqrt 3), A = 4 pi / N.
    // (Chords of few, widely spaced cameras fall short of the flat value.)
    const double hex = std::sqrt(2.0 * 4.0 * kPi / n / std::sqrt(3.0));
    if (n >= 50) {
      EXPECT_NEAR(s.mean_spacing / hex, 0.95, 0.1) << n;
    }
  }
}

TEST(CameraLayout, CoveringRadiusBoundIsNeverExceeded) {
  std::mt19937 rng(7);
  for (const std::uint32_t n : {10u, 100u, 400u}) {
    const glm::dvec3 c(3.0, -2.0, 1.0);
    const double radius = 5.0;
    std::vector<glm::dvec3> pts;
    for (const glm::dvec3& d : fibonacci_directions(n)) pts.push_back(c + radius * d);
    const CameraIndex index(pts);
    const LayoutStats s = layout_stats(index);
    const double bound = sphere_covering_radius_bound(index, c, radius, 0.02 * s.mean_spacing);
    double worst = 0.0;
    for (int i = 0; i < 100000; ++i) {
      double d = 0.0;
      index.nearest(c + radius * random_unit(rng), &d);
      worst = std::max(worst, d);
    }
    std::printf("N=%u covering radius: sampled max %.5f, bound %.5f (mean spacing %.5f)\n", n,
                worst, bound, s.mean_spacing);
    EXPECT_LE(worst, bound);
    // The bound is within its tolerance of the true covering radius (>= the sampled max).
    EXPECT_LE(bound, worst + 0.05 * s.mean_spacing);
  }
}

TEST(CameraLayout, SphericalCamerasLookAtTheCentreAndJustIncludeTheBox) {
  const Box box = test_box();
  const glm::dvec3 c = box.center();
  const double radius = 3.0 * box.radius();
  const std::vector<LFCamera> cams =
      spherical_cameras(box, c, radius, fibonacci_directions(40), 0.25);
  ASSERT_EQ(cams.size(), 40u);
  for (const LFCamera& cam : cams) {
    EXPECT_NEAR(glm::length(glm::dvec3(cam.centre) - c), radius, 1e-4 * radius);
    const glm::dvec3 to_c = glm::normalize(c - glm::dvec3(cam.centre));
    EXPECT_NEAR(glm::dot(to_c, glm::dvec3(cam.normal)), 1.0, 1e-6);
    // S_k passes through C, so the plane distance is R_U.
    EXPECT_NEAR(cam.plane_distance(), radius, 1e-4 * radius);
    EXPECT_NEAR(glm::dot(glm::dvec3(cam.origin) - c, glm::dvec3(cam.normal)), 0.0, 1e-3);
    EXPECT_NEAR(glm::length(glm::cross(cam.ex, cam.ey) - cam.normal), 0.f, 1e-5f);
    expect_corners_inside(cam, box, 1e-2);
  }
}

TEST(CameraLayout, TwoPlaneGridSharesOneImagePlane) {
  const Box box = test_box();
  TwoPlaneGrid g;
  g.distance = 2.5 * box.radius();
  g.extent = box.radius();
  g.grid = 5;
  const std::vector<LFCamera> cams = two_plane_cameras(box, g, 0.2);
  ASSERT_EQ(cams.size(), 25u);
  const glm::dvec3 c = box.center();
  for (std::uint32_t k = 0; k < cams.size(); ++k) {
    const LFCamera& cam = cams[k];
    EXPECT_NEAR(glm::length(glm::dvec3(cam.normal) - glm::dvec3(0, 0, -1)), 0.0, 1e-7);
    EXPECT_NEAR(cam.centre.z - c.z, g.distance, 1e-4);
    EXPECT_NEAR(cam.origin.z, c.z, 1e-4);  // S through C
    const std::uint32_t row = k / 5, col = k % 5;
    EXPECT_NEAR(cam.centre.x - c.x, -g.extent + col * g.spacing(), 1e-4);
    EXPECT_NEAR(cam.centre.y - c.y, g.extent - row * g.spacing(), 1e-4);  // rows go along ey = -y
    expect_corners_inside(cam, box, 1e-2);
  }
  EXPECT_NEAR(grid_covering_radius(g), g.spacing() * std::sqrt(0.5), 1e-12);
  g.distance = 0.5 * box.size().z;  // U through the top face
  EXPECT_THROW(two_plane_cameras(box, g, 0.2), Error);
}

TEST(CameraLayout, ProjectionRoundTrips) {
  const Box box = test_box();
  std::vector<LFCamera> cams =
      spherical_cameras(box, box.center(), 2.0 * box.radius(), fibonacci_directions(16), 0.1);
  TwoPlaneGrid g;
  g.distance = 2.0 * box.radius();
  g.extent = box.radius();
  g.grid = 3;
  for (const LFCamera& c : two_plane_cameras(box, g, 0.1)) cams.push_back(c);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  for (const LFCamera& cam : cams) {
    for (int i = 0; i < 200; ++i) {
      const float x = uni(rng) * cam.width, y = uni(rng) * cam.height;
      const glm::vec3 s = cam.unproject(x, y);
      glm::vec2 im;
      ASSERT_TRUE(cam.project(s, im));
      EXPECT_NEAR(im.x, x, 2e-3f * (1.f + cam.width * 1e-3f));
      EXPECT_NEAR(im.y, y, 2e-3f * (1.f + cam.height * 1e-3f));
      // Any point on the ray from the centre through s projects to the same coordinates.
      const float t = 0.3f + 2.f * uni(rng);
      const glm::vec3 x2 = cam.centre + t * (s - cam.centre);
      ASSERT_TRUE(cam.project(x2, im));
      EXPECT_NEAR(im.x, x, 5e-3f * (1.f + cam.width * 1e-3f));
      EXPECT_NEAR(im.y, y, 5e-3f * (1.f + cam.height * 1e-3f));
      // Behind the camera: no projection.
      EXPECT_FALSE(cam.project(cam.centre - t * (s - cam.centre), im));
    }
    // The principal point is the foot of the perpendicular from the centre.
    const glm::vec2 pp = cam.principal_point();
    const glm::vec3 foot = cam.unproject(pp.x, pp.y);
    EXPECT_NEAR(glm::length(glm::cross(foot - cam.centre, cam.normal)), 0.f,
                1e-4f * glm::length(foot - cam.centre));
  }
}

TEST(CameraLayout, CameraIndexAgreesWithBruteForce) {
  std::mt19937 rng(11);
  std::vector<glm::dvec3> pts;
  for (const glm::dvec3& d : fibonacci_directions(300)) pts.push_back(4.0 * d);
  pts.push_back(pts[5]);  // a duplicate: ties go to the lower index
  const CameraIndex index(pts);
  std::vector<std::uint32_t> got;
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 q =
        4.0 * random_unit(rng) * (0.5 + std::uniform_real_distribution<double>(0, 1)(rng));
    std::vector<std::pair<double, std::uint32_t>> all;
    for (std::uint32_t k = 0; k < pts.size(); ++k) all.push_back({glm::length(pts[k] - q), k});
    std::sort(all.begin(), all.end());
    double d = 0.0;
    EXPECT_EQ(index.nearest(q, &d), all[0].second);
    EXPECT_DOUBLE_EQ(d, all[0].first);
    index.k_nearest(q, 7, got);
    ASSERT_EQ(got.size(), 7u);
    for (int j = 0; j < 7; ++j) EXPECT_EQ(got[j], all[j].second);
    const double r = 0.5 * (all[11].first + all[12].first);
    index.within(q, r, got);
    std::vector<std::uint32_t> expect;
    for (const auto& a : all)
      if (a.first < r) expect.push_back(a.second);
    std::sort(expect.begin(), expect.end());
    EXPECT_EQ(got, expect);
  }
  double d = 0.0;
  EXPECT_EQ(index.nearest(pts[5], &d), 5u);
}

TEST(LightFieldSpec, ResolutionAndPageSizeFollowSceneAndViewport) {
  VolumeGrid grid;
  grid.nx = 257;
  grid.ny = 257;
  grid.nz = 65;
  grid.spacing = {0.5, 0.5, 2.0};
  LightFieldSpec spec;
  spec.camera_count = 64;
  spec.viewport_width = 640;
  spec.viewport_height = 360;
  const LightField lf = build_light_field(grid, spec);
  const double radius = grid.bounds().radius();
  const double footprint = 2.0 * 3.0 * radius * std::tan(15.0 * kPi / 180.0) / 360.0;
  EXPECT_NEAR(lf.texel_size(), std::max(footprint, 0.5), 1e-9);
  EXPECT_NEAR(lf.surface().radius, 3.0 * radius, 1e-3);
  EXPECT_EQ(lf.camera_count(), 64u);
  // Page size: power of two in [32, 256] nearest to W / 8.
  std::vector<std::uint32_t> sides;
  for (const LFCamera& c : lf.cameras()) sides.push_back(std::max(c.width, c.height));
  std::sort(sides.begin(), sides.end());
  const std::uint32_t p = lf.page_size();
  EXPECT_TRUE(p == 32 || p == 64 || p == 128 || p == 256);
  EXPECT_LE(std::abs(std::log2(double(p)) - std::log2(sides[32] / 8.0)), 0.5 + 1e-9);
  EXPECT_EQ(choose_page_size(100), 32u);
  EXPECT_EQ(choose_page_size(1000), 128u);
  EXPECT_EQ(choose_page_size(1400), 128u);  // 175: log2 7.45
  EXPECT_EQ(choose_page_size(1500), 256u);  // 187.5: log2 7.55
  EXPECT_EQ(choose_page_size(100000), 256u);
  // Fallback: ceil(W / 8).
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    EXPECT_EQ(lf.fallback_width(k), (lf.camera(k).width + 7) / 8);
    EXPECT_EQ(lf.fallback_camera(k).height, (lf.camera(k).height + 7) / 8);
  }
  EXPECT_GT(lf.covering_radius_bound(), 0.5 * lf.mean_spacing());
  EXPECT_LT(lf.covering_radius_bound(), 1.5 * lf.mean_spacing());
  // Data-limited: a coarse grid caps the resolution.
  grid.spacing = {8.0, 8.0, 8.0};
  EXPECT_NEAR(choose_texel_size(grid, spec), 8.0, 1e-12);
  // Overrides.
  spec.texel_size = 3.0;
  spec.page_size = 48;
  spec.surface_distance = 2.0;
  const LightField lf2 = build_light_field(grid, spec);
  EXPECT_EQ(lf2.texel_size(), 3.0);
  EXPECT_EQ(lf2.page_size(), 48u);
  EXPECT_NEAR(lf2.surface().radius, 2.0 * grid.bounds().radius(), 1e-2);
}

TEST(LightFieldSpec, TwoPlaneLightField) {
  LightFieldSpec spec;
  spec.parameterization = Parameterization::TwoPlane;
  spec.camera_count = 50;  // rounds to 7 x 7
  spec.viewport_width = 320;
  spec.viewport_height = 240;
  VolumeGrid grid;
  grid.nx = grid.ny = 101;
  grid.nz = 21;
  const LightField lf = build_light_field(grid, spec);
  EXPECT_EQ(lf.camera_count(), 49u);
  EXPECT_EQ(lf.parameterization(), Parameterization::TwoPlane);
  const double s = 2.0 * grid.bounds().radius() / 6.0;
  EXPECT_NEAR(lf.mean_spacing(), s, 1e-3 * s);
  EXPECT_NEAR(lf.covering_radius_bound(), s * std::sqrt(0.5), 1e-3 * s);
  EXPECT_EQ(std::string(to_string(lf.parameterization())), "two-plane");
  EXPECT_EQ(parse_parameterization("two-plane"), Parameterization::TwoPlane);
  EXPECT_THROW(parse_parameterization("cylinder"), Error);
}

TEST(LightFieldSpec, ContentWindowCoversTheContentAloneAndKeepsTheGeometry) {
  VolumeGrid grid;
  grid.nx = 201;
  grid.ny = 161;
  grid.nz = 41;
  grid.spacing = {0.5, 0.5, 1.5};
  for (Parameterization kind : {Parameterization::Spherical, Parameterization::TwoPlane}) {
    LightFieldSpec spec;
    spec.parameterization = kind;
    spec.camera_count = 49;
    spec.viewport_width = 640;
    spec.viewport_height = 360;
    const LightField whole = build_light_field(grid, spec);
    Box content;
    content.lo = {20.0, 10.0, 15.0};
    content.hi = {60.0, 45.0, 40.0};
    spec.content = content;
    const LightField fitted = build_light_field(grid, spec);
    ASSERT_EQ(fitted.camera_count(), whole.camera_count());
    EXPECT_EQ(fitted.texel_size(), whole.texel_size());
    EXPECT_EQ(fitted.surface().centre, whole.surface().centre);
    EXPECT_EQ(fitted.surface().radius, whole.surface().radius);
    EXPECT_EQ(fitted.bounds().lo, whole.bounds().lo);  // the views' frame is the volume's
    EXPECT_EQ(fitted.bounds().hi, whole.bounds().hi);
    std::uint64_t texels_whole = 0, texels_fitted = 0;
    for (std::uint32_t k = 0; k < fitted.camera_count(); ++k) {
      const LFCamera& a = whole.camera(k);
      const LFCamera& b = fitted.camera(k);
      EXPECT_EQ(a.centre, b.centre);
      EXPECT_EQ(a.normal, b.normal);
      EXPECT_LE(b.width, a.width);
      EXPECT_LE(b.height, a.height);
      texels_whole += std::uint64_t(a.width) * a.height;
      texels_fitted += std::uint64_t(b.width) * b.height;
      // Every corner of the content projects inside the fitted window.
      for (int c = 0; c < 8; ++c) {
        const glm::dvec3 x{(c & 1) ? content.hi.x : content.lo.x,
                           (c & 2) ? content.hi.y : content.lo.y,
                           (c & 4) ? content.hi.z : content.lo.z};
        glm::vec2 im;
        ASSERT_TRUE(b.project(glm::vec3(x), im));
        const float ix = im.x, iy = im.y;
        EXPECT_GE(ix, -1e-3f * float(b.width));
        EXPECT_GE(iy, -1e-3f * float(b.height));
        EXPECT_LE(ix, float(b.width) * (1.f + 1e-3f));
        EXPECT_LE(iy, float(b.height) * (1.f + 1e-3f));
      }
    }
    // The content is about a tenth of the box: far fewer texels.
    EXPECT_LT(double(texels_fitted), 0.5 * double(texels_whole));
    EXPECT_LT(fitted.layout().page_count(), whole.layout().page_count());
  }
  // Clipped to the box; an inverted box is refused.
  LightFieldSpec spec;
  spec.camera_count = 12;
  Box beyond;
  beyond.lo = glm::dvec3(-100.0);
  beyond.hi = glm::dvec3(1000.0);
  spec.content = beyond;
  const Box w = light_field_window(grid, spec);
  EXPECT_EQ(w.lo, grid.bounds().lo);
  EXPECT_EQ(w.hi, grid.bounds().hi);
  Box inverted;
  inverted.lo = glm::dvec3(30.0);
  inverted.hi = glm::dvec3(10.0);
  spec.content = inverted;
  EXPECT_THROW(build_light_field(grid, spec), Error);
}

TEST(LightFieldSpec, BadSpecsAreRefused) {
  const VolumeGrid grid = [] {
    VolumeGrid g;
    g.nx = g.ny = g.nz = 32;
    return g;
  }();
  LightFieldSpec spec;
  spec.camera_count = 0;
  EXPECT_THROW(build_light_field(grid, spec), Error);
  spec.camera_count = 10;
  spec.surface_distance = 0.9;  // sphere inside the box
  EXPECT_THROW(build_light_field(grid, spec), Error);
  spec.surface_distance = 0.0;
  spec.texel_size = 1e-6;  // absurd resolution
  EXPECT_THROW(build_light_field(grid, spec), Error);
  spec.texel_size = 0.0;
  spec.viewport_height = 0;
  EXPECT_THROW(build_light_field(grid, spec), Error);
  VolumeGrid empty;
  EXPECT_THROW(build_light_field(empty, LightFieldSpec{}), Error);
}

}  // namespace
}  // namespace lfc
