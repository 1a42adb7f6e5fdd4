// check_view_servable (core/lightfield/view_check.h): each silent failure of issue 14 item
// 5 is refused or warned, ordinary views pass, and the refusals of the focal plane are
// justified by rendering: a view refused for its focus renders (nearly) empty, a view
// accepted renders the object.
#include "vtklfc/core/lightfield/view_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "lf_test_scene.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/view.h"

namespace lfc {
namespace {

LightField spherical(std::uint32_t cameras, double ru = 3.0) {
  LightFieldSpec spec;
  spec.camera_count = cameras;
  spec.texel_size = 0.6;
  spec.page_size = 16;
  spec.surface_distance = ru;
  return build_light_field(testing::cube_grid(33), spec);
}

std::vector<std::string> kinds(const std::vector<ViewProblem>& problems) {
  std::vector<std::string> out;
  for (const ViewProblem& p : problems) out.push_back(p.kind + (p.error() ? " (error)" : ""));
  return out;
}

bool has(const std::vector<ViewProblem>& problems, const std::string& kind, bool error) {
  return std::any_of(problems.begin(), problems.end(), [&](const ViewProblem& p) {
    return p.kind == kind && p.error() == error && !p.message.empty();
  });
}

std::string joined(const std::vector<ViewProblem>& problems) {
  std::string s;
  for (const std::string& k : kinds(problems)) s += k + "; ";
  return s;
}

TEST(ViewCheck, OrdinaryViewsHaveNoProblems) {
  const LightField lf = spherical(256);
  for (double aperture : {0.0, 0.5, 1.5, kFullAperture})
    for (double focus : {-1.0, -0.3, 0.0, 0.5, 1.0})
      for (double elevation : {-89.0, 0.0, 35.0, 89.0}) {
        ViewParams v;
        v.aperture = aperture;
        v.focus = focus;
        v.elevation_deg = elevation;
        const auto p = check_view_servable(lf, v);
        EXPECT_TRUE(p.empty()) << "aperture " << aperture << " focus " << focus << ": "
                               << joined(p);
      }
  // Farther away than U and a focus far behind the volume: served (it blurs, no refusal).
  ViewParams far;
  far.distance = 8.0;
  far.focus = -6.0;
  EXPECT_TRUE(check_view_servable(lf, far).empty()) << joined(check_view_servable(lf, far));
}

TEST(ViewCheck, AperturesAboveTheFullApertureOrNegativeAreRefused) {
  const LightField lf = spherical(64);
  for (double a : {kFullAperture * 1.001, 3.5, 100.0}) {
    ViewParams v;
    v.aperture = a;
    EXPECT_TRUE(has(check_view_servable(lf, v), "aperture-above-full", true)) << a;
  }
  ViewParams v;
  v.aperture = -0.5;
  EXPECT_TRUE(has(check_view_servable(lf, v), "aperture-negative", true));
  v.aperture = kFullAperture;
  EXPECT_TRUE(check_view_servable(lf, v).empty()) << joined(check_view_servable(lf, v));
}

TEST(ViewCheck, FocalPlaneAtOrBehindTheEyeIsRefused) {
  const LightField lf = spherical(64);
  for (double focus : {3.0, 3.5, 10.0}) {
    ViewParams v;
    v.focus = focus;  // distance 3
    const auto p = check_view_servable(lf, v);
    EXPECT_TRUE(has(p, "focus-behind-eye", true)) << focus << ": " << joined(p);
  }
  // Inside the sphere the cameras are behind the eye, but the plane still must not be.
  ViewParams inside;
  inside.distance = 1.5;
  inside.focus = 1.6;
  EXPECT_TRUE(has(check_view_servable(lf, inside), "focus-behind-eye", true));
}

TEST(ViewCheck, FocalPlaneBetweenTheEyeAndTheCamerasIsRefused) {
  const LightField lf = spherical(64);
  ViewParams v;
  v.distance = 5.0;  // U (radius 3) lies 2 bounding radii in front of the eye
  v.focus = 4.0;     // the plane 1 radius in front of the eye: before U
  EXPECT_TRUE(has(check_view_servable(lf, v), "focus-before-cameras", true))
      << joined(check_view_servable(lf, v));
}

// The one seen in issue 14: focus 2.9 at distance 3 rendered all black and reported 0 %
// missing. Swept over the focus, every refused view renders (nearly) nothing of the disc,
// every view without an error renders most of it; a warning lies in between.
TEST(ViewCheck, RefusedFocalPlanesAreExactlyThoseThatRenderEmpty) {
  testing::RenderedLightField r{spherical(100), {}, {}, {}};
  testing::DiscScene scene;
  scene.centre = r.lf.bounds().center();
  scene.radius = 0.45 * r.lf.bounds().size().x;
  scene.period = 10.0;
  testing::render_all(r, scene);
  const int w = 64, h = 48;
  auto coverage = [&](const ViewParams& v) {
    LightFieldFrame frame;
    render_view_cpu(r.lf, v, w, h, r.store.table_view(), r.fallback.view(), frame);
    double alpha = 0.0;
    for (std::size_t i = 3; i < frame.colour.pixels.size(); i += 4)
      alpha += frame.colour.pixels[i] / 255.0;
    return alpha;
  };
  for (double aperture : {0.0, 1.5}) {
    ViewParams v;
    v.elevation_deg = 90.0;
    v.azimuth_deg = 10.0;
    v.fov_deg = 40.0;
    v.aperture = aperture;
    const double in_focus = coverage(v);
    ASSERT_GT(in_focus, 0.08 * w * h);  // the disc covers about 13 % of the frame
    int refused = 0, accepted = 0;
    for (double focus : {0.5, 1.0, 1.5, 2.0, 2.3, 2.5, 2.7, 2.8, 2.9, 2.95}) {
      v.focus = focus;
      const auto p = check_view_servable(r.lf, v);
      const bool error = std::any_of(p.begin(), p.end(), [](auto& q) { return q.error(); });
      const double share = coverage(v) / in_focus;
      std::printf("aperture %.1f focus %.2f: coverage %.3f of the focused frame; %s %s\n", aperture,
                  focus, share, joined(p).c_str(), p.empty() ? "" : p.front().message.c_str());
      if (error) {
        ++refused;
        EXPECT_LT(share, 0.1) << "refused, yet renders: focus " << focus;
      } else {
        ++accepted;
        if (p.empty()) {
          EXPECT_GT(share, 0.5) << "accepted silently, yet empty: focus " << focus;
        }
      }
    }
    EXPECT_GE(refused, 1);
    EXPECT_GE(accepted, 3);
    v.focus = 2.9;
    EXPECT_TRUE(has(check_view_servable(r.lf, v), "focus-near-cameras", true));
  }
}

TEST(ViewCheck, FewCamerasWarnAtAperturesAboveZero) {
  for (std::uint32_t n : {8u, 16u}) {
    const LightField lf = spherical(n);
    ViewParams v;
    v.aperture = 1.5;
    EXPECT_TRUE(has(check_view_servable(lf, v), "few-cameras", false)) << n;
    v.aperture = 0.0;
    EXPECT_FALSE(has(check_view_servable(lf, v), "few-cameras", false)) << n;
  }
  for (std::uint32_t n : {48u, 256u}) {
    ViewParams v;
    v.aperture = kFullAperture;
    EXPECT_FALSE(has(check_view_servable(spherical(n), v), "few-cameras", false)) << n;
  }
}

TEST(ViewCheck, LightFieldsOfFewerThanThreeCamerasAreRefused) {
  for (std::uint32_t n : {1u, 2u}) {
    try {
      spherical(n);
      FAIL() << n << " cameras built";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("at least 3"), std::string::npos) << e.what();
    }
  }
  // A light field of one camera assembled from its parts (as an old store might hold; its
  // covering radius, the sphere's diameter, given as a store gives it).
  const LightField three = spherical(3);
  const LightField one(three.parameterization(), three.surface(), three.bounds(), {three.camera(0)},
                       three.texel_size(), three.page_size(), three.fallback_factor(),
                       2.0 * double(three.surface().radius));
  EXPECT_TRUE(has(check_view_servable(one, ViewParams{}), "no-camera-spacing", true));
  EXPECT_TRUE(check_view_servable(three, ViewParams{}).size() <= 1);  // at most few-cameras
}

TEST(ViewCheck, EyeInsideTheCameraSphereWarns) {
  const LightField lf = spherical(256);
  ViewParams v;
  v.distance = 2.0;
  EXPECT_TRUE(has(check_view_servable(lf, v), "eye-inside-cameras", false));
  for (double d : {3.0, 5.0}) {
    v.distance = d;
    EXPECT_TRUE(check_view_servable(lf, v).empty()) << d;
  }
  // Two-plane: the eye between the camera plane (3 radii above C) and the volume.
  const LightField plane = testing::cube_light_field(Parameterization::TwoPlane, 25, 0.5, 16, 1.0);
  ViewParams top;
  top.elevation_deg = 90.0;
  top.distance = 2.0;
  EXPECT_TRUE(has(check_view_servable(plane, top), "eye-before-camera-plane", false))
      << joined(check_view_servable(plane, top));
  top.distance = 3.5;
  EXPECT_TRUE(check_view_servable(plane, top).empty()) << joined(check_view_servable(plane, top));
  // Seen from below the stack, no camera of the plane looks that way.
  top.elevation_deg = -90.0;
  EXPECT_TRUE(has(check_view_servable(plane, top), "no-light-field-rays", true));
}

TEST(ViewCheck, NonFiniteViewsAreRefused) {
  const LightField lf = spherical(64);
  ViewParams v;
  v.focus = std::nan("");
  EXPECT_TRUE(has(check_view_servable(lf, v), "view-not-finite", true));
  v = ViewParams{};
  v.distance = 0.0;
  EXPECT_TRUE(has(check_view_servable(lf, v), "view-not-finite", true));
}

TEST(ViewCheck, RequireServableThrowsTheFirstErrorAndReturnsTheWarnings) {
  const LightField lf = spherical(16);
  ViewParams v;
  v.aperture = 1.5;
  v.distance = 2.0;
  const auto warnings = require_servable(check_view_servable(lf, v), "view 3");
  EXPECT_EQ(warnings.size(), 2u) << joined(warnings);  // few cameras, eye inside
  v.aperture = 7.0;
  try {
    require_servable(check_view_servable(lf, v), "view 3");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("view 3: aperture 7", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace lfc
