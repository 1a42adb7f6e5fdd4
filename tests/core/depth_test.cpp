// Depth layers and depth-aware ray sampling (vtklfc/core/lightfield/depth_field.h,
// depth_render.h, ray_sampling.h): analytic scenes whose visible surfaces are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "lf_test_scene.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/depth_field.h"
#include "vtklfc/core/lightfield/depth_render.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

namespace lfc {
namespace {

LightField spherical_lf(std::uint32_t n, double texel, std::uint32_t page) {
  return testing::cube_light_field(Parameterization::Spherical, n, texel, page);
}

TEST(DepthField, QuantizesAndInterpolatesWithinACode) {
  const LightField lf = spherical_lf(12, 0.8, 16);
  DepthField field(lf, 4);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(40.f, 70.f);
  std::vector<std::vector<float>> truth(lf.camera_count());
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    if (k == 5) continue;  // camera 5 has no depth image
    truth[k].resize(std::size_t(field.width(k)) * field.height(k));
    for (float& d : truth[k]) d = uni(rng);
    field.set_image(k, truth[k].data());
  }
  EXPECT_FALSE(field.complete());
  const DepthView v = field.view();
  EXPECT_FALSE(v.available(5));
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    if (k == 5) continue;
    ASSERT_TRUE(v.available(k));
    float near, far;
    field.range(k, near, far);
    const float lo = *std::min_element(truth[k].begin(), truth[k].end());
    const float hi = *std::max_element(truth[k].begin(), truth[k].end());
    EXPECT_NEAR(near, lo, 1e-4f);
    EXPECT_NEAR(far, hi, 1e-4f);
    const float code = (hi - lo) / 65535.f;
    for (std::uint32_t y = 0; y < field.height(k); ++y)
      for (std::uint32_t x = 0; x < field.width(k); ++x) {
        // Depth texel centres lie at (i + 0.5) * factor in full-resolution coordinates.
        const float d = v.depth(k, (x + 0.5f) * 4.f, (y + 0.5f) * 4.f);
        ASSERT_NEAR(d, truth[k][std::size_t(y) * field.width(k) + x], 0.51f * code + 1e-5f);
      }
    // Far outside the image: the edge texel, no overflow.
    EXPECT_NEAR(v.depth(k, -1e9f, -1e9f), truth[k][0], 0.51f * code + 1e-5f);
    EXPECT_TRUE(std::isfinite(v.depth(k, 1e30f, 1e30f)));
    EXPECT_TRUE(std::isfinite(v.depth(k, -1e30f, 3.f)));
  }
  std::vector<float> bad(std::size_t(field.width(0)) * field.height(0), 50.f);
  bad[3] = std::nanf("");
  EXPECT_THROW(field.set_image(0, bad.data()), Error);
}

/// A 41^3 uint8 volume holding a ball of value 200 (radius 9 voxels) in 0.
Volume ball_volume(glm::dvec3& centre, double& radius) {
  VolumeGrid g;
  g.nx = g.ny = g.nz = 41;
  g.spacing = glm::dvec3(1.0, 1.0, 1.5);
  Volume v(g, VoxelType::UInt8);
  centre = glm::dvec3(20.0, 20.0, 30.0);
  radius = 13.0;
  auto* p = static_cast<std::uint8_t*>(v.data());
  for (int z = 0; z < 41; ++z)
    for (int y = 0; y < 41; ++y)
      for (int x = 0; x < 41; ++x) {
        const glm::dvec3 w(x * 1.0, y * 1.0, z * 1.5);
        p[(z * 41 + y) * 41 + x] = glm::length(w - centre) <= radius ? 200 : 0;
      }
  return v;
}

OpacityTable step_opacity(float alpha_inside) {
  OpacityTable t;
  t.lo = 0.0;
  t.hi = 255.0;
  t.alpha.resize(256, 0.f);
  for (int i = 100; i < 256; ++i) t.alpha[std::size_t(i)] = alpha_inside;
  t.unit_distance = 1.0;
  return t;
}

TEST(DepthRenderer, FindsTheSurfaceOfAnOpaqueBall) {
  glm::dvec3 centre;
  double radius;
  const Volume vol = ball_volume(centre, radius);
  LightFieldSpec spec;
  spec.camera_count = 20;
  spec.texel_size = 0.5;
  spec.page_size = 32;
  spec.surface_distance = 3.0;
  const LightField lf = build_light_field(vol.grid(), spec);
  for (const DepthEstimate est : {DepthEstimate::MeanDepth, DepthEstimate::HalfOpacity}) {
    DepthRenderOptions o;
    o.factor = 4;
    o.estimate = est;
    o.threads = 2;
    const DepthField field = render_depth_field(vol, step_opacity(1.f), lf, o);
    ASSERT_TRUE(field.complete());
    const DepthView v = field.view();
    int hits = 0;
    double worst = 0.0;
    for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
      const LFCamera& cam = lf.camera(k);
      const glm::dvec3 u(cam.centre), n(cam.normal);
      for (std::uint32_t y = 0; y < field.height(k); ++y)
        for (std::uint32_t x = 0; x < field.width(k); ++x) {
          const float ix = (x + 0.5f) * 4.f, iy = (y + 0.5f) * 4.f;
          const glm::dvec3 d = glm::normalize(glm::dvec3(cam.unproject(ix, iy)) - u);
          const glm::dvec3 m = centre - u;
          const double b = glm::dot(m, d), disc = b * b - (glm::dot(m, m) - radius * radius);
          if (disc < 4.0 * radius) continue;  // misses or grazes the ball
          const double truth = (b - std::sqrt(disc)) * glm::dot(d, n);
          worst = std::max(worst, std::abs(double(v.depth(k, ix, iy)) - truth));
          ++hits;
        }
    }
    std::printf("%s: %d texels on the ball, worst depth error %.3f voxels\n", to_string(est),
                hits, worst);
    ASSERT_GT(hits, 500);
    // Opaque at the first sample inside: within a step (1 voxel) plus half the coarsest
    // spacing (1.5 / 2: where the trilinear edge of the voxelized ball lies).
    EXPECT_LT(worst, 1.8);
  }
}

/// Four two-plane cameras close together above the volume, looking down z, one texel per
/// voxel: their centre rays run nearly along z.
LightField looking_down_z(const VolumeGrid& g) {
  LightFieldSpec spec;
  spec.parameterization = Parameterization::TwoPlane;
  spec.camera_count = 4;
  spec.texel_size = 1.0;
  spec.page_size = 16;
  spec.surface_distance = 3.0;
  spec.plane_extent = 0.05;
  return build_light_field(g, spec);
}

TEST(DepthRenderer, TranslucentMediumGivesTheWeightedMeanAndHalfOpacityDepths) {
  // A uniform slab of opacity a per unit length seen along its normal: the weights
  // decay as (1 - a)^i, so the mean depth lies (1 - a) / a behind the entry (within a
  // step), the half-opacity depth log(0.5 (1 + T)) / log(1 - a) steps behind it.
  VolumeGrid g;
  g.nx = g.ny = 33;
  g.nz = 65;
  Volume vol(g, VoxelType::UInt8);
  std::fill_n(static_cast<std::uint8_t*>(vol.data()), vol.bytes(), std::uint8_t(200));
  const LightField lf = looking_down_z(g);
  DepthRenderOptions o;
  o.factor = 2;
  o.threads = 1;
  o.estimate = DepthEstimate::MeanDepth;
  const float a = 0.1f;
  const DepthField field = render_depth_field(vol, step_opacity(a), lf, o);
  o.estimate = DepthEstimate::HalfOpacity;
  const DepthField half = render_depth_field(vol, step_opacity(a), lf, o);
  const LFCamera& cam = lf.camera(0);
  const glm::dvec3 u(cam.centre), n(cam.normal);
  // The centre texel's ray: nearly along the normal; entry at the box's near face.
  const float ix = 0.5f * float(cam.width), iy = 0.5f * float(cam.height);
  const glm::dvec3 d = glm::normalize(glm::dvec3(cam.unproject(ix, iy)) - u);
  const double entry_t = (64.0 - u.z) / d.z;  // the top face z = 64 (cameras above)
  ASSERT_GT(entry_t, 0.0);
  const double entry = entry_t * glm::dot(d, n);
  const double mean = field.view().depth(0, ix, iy);
  // Samples at entry + 0.5, 1.5, ...: mean offset 0.5 + (1 - a) / a (65 samples: T ~ 1e-3).
  EXPECT_NEAR(mean - entry, (0.5 + (1.0 - a) / a) * glm::dot(d, n), 0.3);
  // Half-opacity: the first sample m whose cumulative weight 1 - (1 - a)^(m + 1) reaches
  // half the total (the total is ~1 here: 65 samples at a = 0.1 leave T ~ 1e-3).
  int m = 0;
  while (1.0 - std::pow(1.0 - a, m + 1) < 0.5 * (1.0 - std::pow(1.0 - a, 65))) ++m;
  EXPECT_NEAR(half.view().depth(0, ix, iy) - entry, (m + 0.5) * glm::dot(d, n), 0.3);
  // The quartile planes: the first samples whose cumulative weight reaches a quarter and
  // three quarters of the total; plane 0 stays the estimate (within a code: one range
  // quantizes all planes).
  o.quartiles = true;
  const DepthField quart = render_depth_field(vol, step_opacity(a), lf, o);
  ASSERT_EQ(quart.planes(), DepthField::kPlanesWithQuartiles);
  EXPECT_EQ(quart.view().planes, DepthField::kPlanesWithQuartiles);
  EXPECT_NEAR(quart.view().depth(0, ix, iy, 0), half.view().depth(0, ix, iy),
              quart.image(0).zscale + half.image(0).zscale);
  const double total = 1.0 - std::pow(1.0 - a, 65);
  for (int q = 1; q <= 2; ++q) {
    const double share = q == 1 ? 0.25 : 0.75;
    int mq = 0;
    while (1.0 - std::pow(1.0 - a, mq + 1) < share * total) ++mq;
    EXPECT_NEAR(quart.view().depth(0, ix, iy, std::uint32_t(q)) - entry,
                (mq + 0.5) * glm::dot(d, n), 0.3)
        << "quartile plane " << q;
  }
  EXPECT_LT(quart.view().depth(0, ix, iy, 1), quart.view().depth(0, ix, iy, 2));
  EXPECT_EQ(quart.bytes() - quart.camera_count() * sizeof(DepthImageInfo),
            3 * (half.bytes() - half.camera_count() * sizeof(DepthImageInfo)));
  // An opaque surface: every plane on it (the quartiles coincide, no spread).
  glm::dvec3 centre;
  double radius = 0.0;
  const Volume ball = ball_volume(centre, radius);
  const LightField blf = looking_down_z(ball.grid());
  const DepthField opaque = render_depth_field(ball, step_opacity(1.f), blf, o);
  for (std::uint32_t k = 0; k < blf.camera_count(); ++k)
    EXPECT_NEAR(opaque.view().depth(k, ix, iy, 1), opaque.view().depth(k, ix, iy, 2), 1e-3);
}

// The chord of the ray from camera u through the box centre c, found by bisection on
// "inside the box" (independent of the slab test in depth_slab.h): depths along n of
// where it enters and leaves.
void central_chord(const glm::dvec3& u, const glm::dvec3& n, const Box& box, double& lo,
                   double& hi) {
  const glm::dvec3 c = box.center();
  const glm::dvec3 d = glm::normalize(c - u);
  auto inside = [&](double t) {
    const glm::dvec3 x = u + t * d;
    return x.x >= box.lo.x && x.x <= box.hi.x && x.y >= box.lo.y && x.y <= box.hi.y &&
           x.z >= box.lo.z && x.z <= box.hi.z;
  };
  const double tc = glm::length(c - u);
  double a = 0.0, b = tc;  // a outside, b inside
  for (int i = 0; i < 200; ++i) (inside(0.5 * (a + b)) ? b : a) = 0.5 * (a + b);
  const double t0 = b;
  a = tc;
  b = 4.0 * tc;  // a inside, b outside
  for (int i = 0; i < 200; ++i) (inside(0.5 * (a + b)) ? a : b) = 0.5 * (a + b);
  lo = t0 * glm::dot(d, n);
  hi = a * glm::dot(d, n);
}

TEST(DepthSlabs, CutTheCentralChordIntoEqualSlabsThatHoldEverything) {
  // A flat stack (as microscope stacks are), so the chord and the corners' extent differ.
  LightFieldSpec spec;
  spec.camera_count = 12;
  spec.texel_size = 0.5;
  spec.page_size = 16;
  spec.surface_distance = 3.0;
  VolumeGrid g;
  g.nx = g.ny = 64;
  g.nz = 8;
  const LightField lf = build_light_field(g, spec);
  const Box& box = lf.bounds();
  int oblique = 0;
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    const LFCamera& cam = lf.camera(k);
    double near0, far0, near1, far1, near2, far2;
    slab_depths(cam, box, DepthSlab{0, 3}, near0, far0);
    slab_depths(cam, box, DepthSlab{1, 3}, near1, far1);
    slab_depths(cam, box, DepthSlab{2, 3}, near2, far2);
    EXPECT_LT(near0, -1e299);  // open toward the camera
    EXPECT_GT(far2, 1e299);    // and away from it
    EXPECT_EQ(far0, near1);
    EXPECT_EQ(far1, near2);
    // Two slabs: the cut is the plane through the box centre (a box is symmetric about it).
    double n2, f2;
    slab_depths(cam, box, DepthSlab{0, 2}, n2, f2);
    EXPECT_NEAR(f2, cam.depth(glm::vec3(box.center())), 1e-4 * lf.bounding_radius());
    // Equal thirds of the central ray's chord through the box.
    const glm::dvec3 u(cam.centre), n(cam.normal);
    double lo, hi;
    central_chord(u, n, box, lo, hi);
    EXPECT_NEAR(far0, lo + (hi - lo) / 3.0, 1e-6 * (hi - lo));
    EXPECT_NEAR(far1, lo + 2.0 * (hi - lo) / 3.0, 1e-6 * (hi - lo));
    // Against the corners' extent, which oblique views of a flat box overstate.
    double clo = 1e300, chi = -1e300;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 x((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y,
                         (c & 4) ? box.hi.z : box.lo.z);
      clo = std::min(clo, glm::dot(x - u, n));
      chi = std::max(chi, glm::dot(x - u, n));
    }
    EXPECT_LE(hi - lo, chi - clo + 1e-9);
    oblique += hi - lo < 0.5 * (chi - clo);
  }
  EXPECT_GT(oblique, 3);
  // A ray's parameter range split by the slabs: the pieces tile the original range.
  const glm::dvec3 n(0, 0, 1), d = glm::normalize(glm::dvec3(0.2, -0.1, 1.0));
  double a0 = 0.5, a1 = 9.0, b0 = 0.5, b1 = 9.0;
  ASSERT_TRUE(clip_to_slab(-1e300, 4.0, d, n, a0, a1));
  ASSERT_TRUE(clip_to_slab(4.0, 1e300, d, n, b0, b1));
  EXPECT_DOUBLE_EQ(a0, 0.5);
  EXPECT_DOUBLE_EQ(a1, b0);
  EXPECT_DOUBLE_EQ(b1, 9.0);
  EXPECT_NEAR(a1 * glm::dot(d, n), 4.0, 1e-12);
  double c0 = 0.5, c1 = 3.0;  // a ray ending before the cut has nothing behind it
  EXPECT_FALSE(clip_to_slab(4.0, 1e300, d, n, c0, c1));
}

TEST(DepthRenderer, EachSlabGetsTheDepthOfItsOwnLayer) {
  // Two translucent plates, z in [8, 12) and [50, 54), seen from above: the whole ray's
  // half-opacity depth lies on one plate; the front slab's on the near plate (z ~ 52), the
  // back slab's on the far one (z ~ 10).
  VolumeGrid g;
  g.nx = g.ny = 33;
  g.nz = 65;
  Volume vol(g, VoxelType::UInt8);
  auto* v = static_cast<std::uint8_t*>(vol.data());
  std::fill_n(v, vol.bytes(), std::uint8_t(0));  // a new volume is not zeroed
  for (std::int64_t z = 0; z < g.nz; ++z)
    if ((z >= 8 && z < 12) || (z >= 50 && z < 54))
      std::fill_n(v + z * g.nx * g.ny, g.nx * g.ny, std::uint8_t(200));
  const LightField lf = looking_down_z(g);
  DepthRenderOptions o;
  o.factor = 2;
  o.threads = 1;
  const LFCamera& cam = lf.camera(0);
  const glm::dvec3 u(cam.centre), n(cam.normal);
  const float ix = 0.5f * float(cam.width), iy = 0.5f * float(cam.height);
  const glm::dvec3 d = glm::normalize(glm::dvec3(cam.unproject(ix, iy)) - u);
  const auto depth_at_z = [&](double z) { return (z - u.z) / d.z * glm::dot(d, n); };
  const double tol = 1.5 * glm::dot(d, n) / std::abs(d.z) + 0.3;
  o.slab = DepthSlab{0, 2};
  const DepthField front = render_depth_field(vol, step_opacity(0.3f), lf, o);
  o.slab = DepthSlab{1, 2};
  const DepthField back = render_depth_field(vol, step_opacity(0.3f), lf, o);
  EXPECT_NEAR(front.view().depth(0, ix, iy), depth_at_z(52.0), tol);
  EXPECT_NEAR(back.view().depth(0, ix, iy), depth_at_z(10.0), tol);
}

/// The rendering views of the registration test: between cameras, focal plane through
/// the volume centre, the balls in front of and behind it.
testing::SpheresScene deep_balls(const LightField& lf) {
  testing::SpheresScene s;
  const glm::dvec3 c = lf.bounds().center();
  const double r = lf.bounding_radius();
  s.balls.push_back({c + glm::dvec3(-0.25, -0.1, 0.35) * r, 0.22 * r, {0.9, 0.4, 0.2}});
  s.balls.push_back({c + glm::dvec3(0.3, 0.15, -0.3) * r, 0.25 * r, {0.3, 0.8, 0.5}});
  s.balls.push_back({c + glm::dvec3(0.05, 0.3, 0.1) * r, 0.15 * r, {0.4, 0.5, 0.95}});
  s.stripes = 0.12 * r;
  return s;
}

/// Mean absolute error (per channel, 0..1) of a light-field frame against the analytic
/// scene traced from the eye.
double frame_error(const LightFieldFrame& f, const PinholeCamera& cam, const testing::Scene& s) {
  double sum = 0.0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const glm::dvec3 d = glm::normalize(pixel_direction_d(cam, x + 0.5, y + 0.5));
      const glm::dvec4 truth = s.trace(glm::dvec3(cam.eye), d);
      const std::uint8_t* got = f.colour.at(x, y);
      for (int i = 0; i < 4; ++i) sum += std::abs(got[i] / 255.0 - truth[i]);
    }
  return sum / (4.0 * cam.width * cam.height);
}

TEST(DepthRenderer, OpaqueBoundsHoldEverySampleWithOpacityAndLittleElse) {
  VolumeGrid g;
  g.nx = 64;
  g.ny = 48;
  g.nz = 40;
  g.spacing = glm::dvec3(0.5, 0.5, 2.0);
  Volume v(g, VoxelType::UInt8);
  auto* p = static_cast<std::uint8_t*>(v.data());
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> faint(0, 99);  // below the step opacity's 100
  for (std::int64_t i = 0; i < g.voxel_count(); ++i) p[i] = std::uint8_t(faint(rng));
  // Opaque voxels scattered over [10, 30] x [5, 20] x [12, 33].
  const int lo[3] = {10, 5, 12}, hi[3] = {30, 20, 33};
  auto at = [&](int x, int y, int z) -> std::uint8_t& { return p[(z * 48 + y) * 64 + x]; };
  at(lo[0], 9, 20) = at(hi[0], 7, 15) = at(17, lo[1], 30) = at(12, hi[1], 13) = 200;
  at(25, 11, lo[2]) = at(14, 18, hi[2]) = 255;
  const OpacityTable t = step_opacity(0.3f);
  const Box b = opaque_bounds(v, t);
  for (int a = 0; a < 3; ++a) {
    const double sp = g.spacing[a];
    EXPECT_LE(b.lo[a], lo[a] * sp) << "axis " << a;
    EXPECT_GE(b.hi[a], hi[a] * sp) << "axis " << a;
    // Within a brick (8 voxels) and its border of the content.
    EXPECT_GE(b.lo[a], (lo[a] - 9) * sp) << "axis " << a;
    EXPECT_LE(b.hi[a], (hi[a] + 9) * sp) << "axis " << a;
  }
  // Nothing opaque: the whole box.
  for (std::int64_t i = 0; i < g.voxel_count(); ++i) p[i] = std::uint8_t(faint(rng));
  const Box none = opaque_bounds(v, t);
  EXPECT_EQ(none.lo, g.bounds().lo);
  EXPECT_EQ(none.hi, g.bounds().hi);
  // A band-pass opacity (only 100..150): one voxel of 255 in 0 is transparent itself, but
  // the samples between it and its neighbours pass through the band.
  std::fill(p, p + g.voxel_count(), std::uint8_t(0));
  at(40, 30, 25) = 255;
  OpacityTable band = t;
  std::fill(band.alpha.begin(), band.alpha.end(), 0.f);
  for (int i = 100; i <= 150; ++i) band.alpha[std::size_t(i)] = 0.5f;
  const Box around = opaque_bounds(v, band);
  const glm::dvec3 voxel(40 * 0.5, 30 * 0.5, 25 * 2.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(around.lo[a], voxel[a] - g.spacing[a]) << "axis " << a;
    EXPECT_GE(around.hi[a], voxel[a] + g.spacing[a]) << "axis " << a;
    EXPECT_LT(around.hi[a] - around.lo[a], 0.6 * g.bounds().size()[a]) << "axis " << a;
  }
}

TEST(DepthSampling, RegistersSurfacesOffTheFocalPlane) {
  testing::RenderedLightField r{spherical_lf(80, 0.35, 32), {}, {}, {}};
  const testing::SpheresScene scene = deep_balls(r.lf);
  testing::render_all(r, scene);
  // The error hardly depends on the factor (1 to 8) or the iterations (1 to 6) here: what
  // is left is the light field's own resampling and the occlusion edges.
  DepthField field(r.lf, 4);
  testing::render_depth_layers(r.lf, scene, field);
  r.fallback.set_depth(std::move(field));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  double focal_sum = 0.0, depth_sum = 0.0;
  int views = 0;
  for (const double aperture : {0.0, 1.5})
    for (int i = 0; i < 4; ++i) {
      ViewParams v;
      v.azimuth_deg = 360.0 * uni(rng);
      v.elevation_deg = -60.0 + 120.0 * uni(rng);
      v.distance = 3.0;
      v.fov_deg = 30.0;
      v.aperture = aperture;
      const RenderParams p0 = make_render_params(v, r.lf, 96, 72);
      TileCandidates tiles;
      build_tile_candidates(r.lf, p0, 16, tiles);
      RenderParams focal = p0, depth = p0;
      focal.depth_iterations = 0;
      LightFieldFrame a, b;
      render_light_field_cpu(r.lf, focal, tiles, r.store.table_view(), r.fallback.view(), a);
      render_light_field_cpu(r.lf, depth, tiles, r.store.table_view(), r.fallback.view(), b);
      for (float m : b.missing.pixels) ASSERT_TRUE(std::isfinite(m));
      ASSERT_TRUE(std::isfinite(b.weight_required) && std::isfinite(b.weight_missing));
      const double ea = frame_error(a, p0.camera, scene), eb = frame_error(b, p0.camera, scene);
      std::printf("aperture %.1f view %d: mean error focal %.4f depth %.4f\n", aperture, i, ea,
                  eb);
      focal_sum += ea;
      depth_sum += eb;
      ++views;
      EXPECT_LT(eb, ea) << "view " << i << " aperture " << aperture;
    }
  std::printf("mean over %d views: focal %.4f, depth %.4f\n", views, focal_sum / views,
              depth_sum / views);
  // Measured: 0.0083 against 0.0164.
  EXPECT_LT(depth_sum, 0.6 * focal_sum);
}

// With one sample per pixel (aperture 0), the spread is the difference between the camera's
// samples where the ray meets its quartile planes: 0 on an opaque scene (the quartiles are
// the surface), > 0 where they lie apart over a textured image; the colour is plane 0's.
TEST(DepthSampling, QuartilePlanesGiveTheSpreadOfOneSample) {
  testing::RenderedLightField r{spherical_lf(40, 0.5, 16), {}, {}, {}};
  const testing::SpheresScene scene = deep_balls(r.lf);
  testing::render_all(r, scene);
  DepthField one(r.lf, 4), three(r.lf, 4, DepthField::kPlanesWithQuartiles);
  testing::render_depth_layers(r.lf, scene, one);
  testing::render_depth_layers(r.lf, scene, three);  // opaque: all planes the surface
  ViewParams v;
  v.azimuth_deg = 41.0;
  v.elevation_deg = 23.0;
  v.aperture = 0.0;
  const RenderParams p = make_render_params(v, r.lf, 64, 48);
  TileCandidates tiles;
  build_tile_candidates(r.lf, p, 16, tiles);
  auto render = [&](DepthField field) {
    r.fallback.set_depth(std::move(field));
    LightFieldFrame f;
    render_light_field_cpu(r.lf, p, tiles, r.store.table_view(), r.fallback.view(), f);
    return f;
  };
  const LightFieldFrame a = render(one), b = render(three);
  int close = 0;
  for (std::size_t i = 0; i < a.colour.pixels.size(); ++i)
    close += std::abs(int(a.colour.pixels[i]) - int(b.colour.pixels[i])) <= 1;
  EXPECT_EQ(close, int(a.colour.pixels.size()));  // plane 0: the same depth within a code
  for (std::uint8_t s : a.spread.pixels) EXPECT_EQ(s, 0);  // one plane, one sample: none
  std::uint64_t opaque_uncertain = b.uncertain_pixels;
  // Quartiles pulled apart by a sixth of the volume's radius in front and behind.
  DepthField apart(r.lf, 4, DepthField::kPlanesWithQuartiles);
  const float shift = float(r.lf.bounding_radius() / 6.0);
  for (std::uint32_t k = 0; k < r.lf.camera_count(); ++k) {
    std::vector<float> d = testing::depth_planes(
        testing::depth_layer_values(r.lf, k, scene, 4, apart.width(k), apart.height(k)), 3);
    const std::size_t n = std::size_t(apart.width(k)) * apart.height(k);
    for (std::size_t i = 0; i < n; ++i) {
      d[n + i] -= shift;
      d[2 * n + i] += shift;
    }
    apart.set_image(k, d.data());
  }
  set_depth_ranges(apart, r.lf);
  const LightFieldFrame c = render(std::move(apart));
  std::uint64_t spread_pixels = 0;
  for (std::size_t i = 0; i < c.spread.pixels.size(); ++i) spread_pixels += c.spread.pixels[i] > 0;
  std::printf("pixels with spread: opaque quartiles %zu uncertain, pulled apart %zu of %zu "
              "(%zu uncertain)\n",
              std::size_t(opaque_uncertain), std::size_t(spread_pixels), c.spread.pixels.size(),
              std::size_t(c.uncertain_pixels));
  EXPECT_LT(double(opaque_uncertain), 0.02 * double(a.spread.pixels.size()));
  EXPECT_GT(double(c.uncertain_pixels), 5.0 * double(opaque_uncertain) + 50.0);
}

TEST(DepthSampling, WithoutIterationsIsTheFocalPlaneBitForBit) {
  testing::RenderedLightField r{spherical_lf(40, 0.5, 16), {}, {}, {}};
  const testing::SpheresScene scene = deep_balls(r.lf);
  testing::render_all(r, scene);
  LightFieldFrame plain;
  ViewParams v;
  v.azimuth_deg = 33.0;
  v.elevation_deg = 21.0;
  v.aperture = 1.0;
  RenderParams p = make_render_params(v, r.lf, 64, 48);
  TileCandidates tiles;
  build_tile_candidates(r.lf, p, 16, tiles);
  render_light_field_cpu(r.lf, p, tiles, r.store.table_view(), r.fallback.view(), plain);
  DepthField field(r.lf, 2);
  testing::render_depth_layers(r.lf, scene, field);
  r.fallback.set_depth(std::move(field));
  p.depth_iterations = 0;
  build_tile_candidates(r.lf, p, 16, tiles);  // the records now carry the depth ranges
  LightFieldFrame off;
  render_light_field_cpu(r.lf, p, tiles, r.store.table_view(), r.fallback.view(), off);
  EXPECT_EQ(plain.colour.pixels, off.colour.pixels);
}

}  // namespace
}  // namespace lfc
