#include "vtklfc/core/view.h"

#include <cmath>

#include <gtest/gtest.h>

namespace lfc {

namespace {
Box unit_cube() {
  Box b;
  b.lo = glm::dvec3(-1.0);
  b.hi = glm::dvec3(1.0);
  return b;
}
}  // namespace

TEST(View, EyeLooksAtCentreFromOrbitDistance) {
  ViewParams v;
  v.azimuth_deg = 40;
  v.elevation_deg = -20;
  v.distance = 2.5;
  const PinholeCamera cam = make_pinhole(v, unit_cube(), 64, 48);
  EXPECT_NEAR(glm::length(cam.eye), 2.5 * std::sqrt(3.0), 1e-5);
  EXPECT_NEAR(glm::dot(glm::normalize(-cam.eye), cam.forward), 1.0, 1e-6);
  // The centre pixel ray passes through the volume centre.
  const glm::vec3 d = cam.direction(32.f, 24.f);
  EXPECT_NEAR(glm::length(glm::cross(glm::normalize(d), cam.forward)), 0.0, 1e-6);
}

TEST(View, BasisIsOrthonormalThroughThePoles) {
  for (double el : {-90.0, -89.9, 0.0, 45.0, 89.9, 90.0}) {
    ViewParams v;
    v.elevation_deg = el;
    const PinholeCamera c = make_pinhole(v, unit_cube(), 10, 10);
    EXPECT_NEAR(glm::dot(c.forward, c.up), 0.0, 1e-6) << el;
    EXPECT_NEAR(glm::dot(c.forward, c.right), 0.0, 1e-6) << el;
    EXPECT_NEAR(glm::length(c.up), 1.0, 1e-6) << el;
    EXPECT_NEAR(glm::length(c.right), 1.0, 1e-6) << el;
  }
}

TEST(View, EdgePixelsSpanTheFieldOfView) {
  ViewParams v;
  v.fov_deg = 60;
  const PinholeCamera c = make_pinhole(v, unit_cube(), 100, 50);
  const glm::vec3 top = c.direction(50.f, 0.f);
  const double angle = std::acos(glm::dot(glm::normalize(top), c.forward));
  EXPECT_NEAR(angle * 180.0 / M_PI, 30.0, 1e-4);
  EXPECT_GT(glm::dot(top, c.up), 0.f);                      // row 0 is the top
  EXPECT_GT(glm::dot(c.direction(100.f, 25.f), c.right), 0.f);  // last column is right
}

TEST(View, ParameterArrayRoundTrips) {
  ViewParams v;
  for (int i = 0; i < ViewParams::kCount; ++i) v.set(i, 10.0 + i);
  for (int i = 0; i < ViewParams::kCount; ++i) EXPECT_EQ(v.get(i), 10.0 + i);
  EXPECT_STREQ(ViewParams::name(5), "aperture");
}

}  // namespace lfc
