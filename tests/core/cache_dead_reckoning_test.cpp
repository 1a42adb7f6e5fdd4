// Dead reckoning (paper eq. 1): finite-difference motion reproduces quadratic paths
// exactly, at any frame spacing, and the azimuth is handled across +-180 degrees.
#include <gtest/gtest.h>

#include <cmath>

#include "vtklfc/core/cache/dead_reckoning.h"

namespace lfc {
namespace {

struct Quadratic {
  double a, v, c;  // a(t) = a + v t + c t^2 / 2
  double at(double t) const { return a + v * t + 0.5 * c * t * t; }
};

// One quadratic per parameter, staying inside every parameter's domain over [0, 2] s.
const Quadratic kPaths[ViewParams::kCount] = {
    {-40.0, 35.0, 12.0},  // azimuth
    {10.0, -8.0, 6.0},    // elevation
    {3.0, 0.4, -0.3},     // distance
    {30.0, -4.0, 2.5},    // fov
    {0.1, 0.2, -0.15},    // focus
    {1.0, 0.5, 0.25},     // aperture
};

ViewParams on_paths(double t) {
  ViewParams v;
  for (int i = 0; i < ViewParams::kCount; ++i) v.set(i, kPaths[i].at(t));
  return v;
}

TEST(CacheDeadReckoning, ReproducesQuadraticPathsExactly) {
  // Uneven frame spacing: the estimate must not assume a constant frame time.
  const double times[] = {0.10, 0.13, 0.21, 0.25, 0.31};
  ViewHistory h(4);
  for (const double t : times) h.push(t, on_paths(t));
  ParamMotion m[ViewParams::kCount];
  estimate_motion(h, m);
  const double t0 = times[4];
  for (int i = 0; i < ViewParams::kCount; ++i) {
    const Quadratic& q = kPaths[i];
    EXPECT_NEAR(m[i].value, q.at(t0), 1e-12) << ViewParams::name(i);
    EXPECT_NEAR(m[i].velocity, q.v + q.c * t0, 1e-9) << ViewParams::name(i);
    EXPECT_NEAR(m[i].acceleration, q.c, 1e-7) << ViewParams::name(i);
  }
  for (const double dt : {0.0, 0.04, 0.2, 0.5}) {
    const ViewParams p = extrapolate(m, dt), want = on_paths(t0 + dt);
    for (int i = 0; i < ViewParams::kCount; ++i)
      EXPECT_NEAR(p.get(i), want.get(i), 1e-8) << ViewParams::name(i) << " at +" << dt;
  }
}

TEST(CacheDeadReckoning, FewerFramesMeanLowerOrder) {
  ViewHistory h;
  ParamMotion m[ViewParams::kCount];
  estimate_motion(h, m);  // no history: at rest, no crash
  EXPECT_EQ(m[0].velocity, 0.0);
  ViewParams a, b;
  a.azimuth_deg = 10.0;
  b.azimuth_deg = 14.0;
  h.push(1.0, a);
  estimate_motion(h, m);
  EXPECT_EQ(m[0].value, 10.0);
  EXPECT_EQ(m[0].velocity, 0.0);
  EXPECT_EQ(m[0].acceleration, 0.0);
  h.push(1.5, b);
  estimate_motion(h, m);
  EXPECT_DOUBLE_EQ(m[0].velocity, 8.0);  // 4 degrees in half a second
  EXPECT_EQ(m[0].acceleration, 0.0);
  EXPECT_DOUBLE_EQ(extrapolate(m, 0.25).azimuth_deg, 16.0);
}

// A click to another view after a rest is a jump: the motion starts afresh from the new
// view instead of running on along the jump; a fast spin keeps its motion.
TEST(CacheDeadReckoning, AJumpStartsTheMotionAfresh) {
  auto at = [](double az, double el) {
    ViewParams v;
    v.azimuth_deg = az;
    v.elevation_deg = el;
    return v;
  };
  ParamMotion m[ViewParams::kCount];
  ViewHistory h(4);
  for (int i = 0; i < 3; ++i) h.push(0.04 * i, at(10.0, 20.0));
  h.push(0.12, at(100.0, -30.0));  // the jump
  EXPECT_TRUE(is_view_jump(h, 0));
  estimate_motion(h, m);
  EXPECT_EQ(m[0].value, 100.0);
  EXPECT_EQ(m[0].velocity, 0.0);
  EXPECT_EQ(m[1].velocity, 0.0);
  EXPECT_EQ(extrapolate(m, 0.2).azimuth_deg, 100.0);
  h.push(0.16, at(100.0, -30.0));  // resting after it: still at rest, not half the jump
  EXPECT_FALSE(is_view_jump(h, 0));
  EXPECT_TRUE(is_view_jump(h, 1));
  estimate_motion(h, m);
  EXPECT_EQ(m[0].velocity, 0.0);
  EXPECT_EQ(m[1].velocity, 0.0);
  // A spin of 29 degrees a frame at 25 frames/s: steady steps, no jump.
  ViewHistory spin(4);
  for (int i = 0; i < 4; ++i) spin.push(0.04 * i, at(-60.0 + 29.0 * i, 0.0));
  for (std::size_t k = 0; k < 2; ++k) EXPECT_FALSE(is_view_jump(spin, k)) << k;
  estimate_motion(spin, m);
  EXPECT_NEAR(m[0].velocity, 725.0, 1e-6);
  // Small steps are never jumps, however much faster than the frame before.
  ViewHistory slow(4);
  slow.push(0.0, at(0.0, 0.0));
  slow.push(0.04, at(0.1, 0.0));
  slow.push(0.08, at(5.0, 0.0));
  EXPECT_FALSE(is_view_jump(slow, 0));
}

TEST(CacheDeadReckoning, IgnoresFramesWhoseTimeDoesNotIncrease) {
  ViewHistory h;
  ViewParams v;
  v.azimuth_deg = 0.0;
  h.push(1.0, v);
  v.azimuth_deg = 50.0;
  h.push(1.0, v);  // same time: no usable difference
  ParamMotion m[ViewParams::kCount];
  estimate_motion(h, m);
  EXPECT_EQ(m[0].value, 50.0);
  EXPECT_EQ(m[0].velocity, 0.0);
  for (int i = 0; i < ViewParams::kCount; ++i) EXPECT_TRUE(std::isfinite(m[i].velocity));
}

TEST(CacheDeadReckoning, AzimuthWrapsAroundPlusMinus180) {
  EXPECT_DOUBLE_EQ(wrap_degrees(180.0), 180.0);
  EXPECT_DOUBLE_EQ(wrap_degrees(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(wrap_degrees(190.0), -170.0);
  EXPECT_DOUBLE_EQ(wrap_degrees(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(wrap_degrees(725.0), 5.0);
  // Orbit at +4 deg/frame, accelerating by 1 deg/frame^2, across +180.
  ViewHistory h;
  const double az[] = {172.0, 177.0, -177.0};  // steps +5, +6
  for (int i = 0; i < 3; ++i) {
    ViewParams v;
    v.azimuth_deg = az[i];
    h.push(i * 0.04, v);
  }
  ParamMotion m[ViewParams::kCount];
  estimate_motion(h, m);
  EXPECT_NEAR(m[0].velocity * 0.04, 6.5, 1e-9);  // derivative at the newest frame
  EXPECT_NEAR(m[0].acceleration * 0.04 * 0.04, 1.0, 1e-9);
  // Next frame: -177 + 7 = -170, not a swing back through 0.
  EXPECT_NEAR(extrapolate(m, 0.04).azimuth_deg, -170.0, 1e-9);
  EXPECT_NEAR(extrapolate(m, 0.08).azimuth_deg, -162.0, 1e-9);
  // The same going the other way.
  ViewHistory r;
  for (int i = 0; i < 3; ++i) {
    ViewParams v;
    v.azimuth_deg = -az[i];
    r.push(i * 0.04, v);
  }
  estimate_motion(r, m);
  EXPECT_NEAR(extrapolate(m, 0.04).azimuth_deg, 170.0, 1e-9);
}

TEST(CacheDeadReckoning, PredictionsStayInTheParameterDomain) {
  ViewHistory h;
  ViewParams v;
  v.aperture = 1.0;
  v.distance = 0.5;
  v.elevation_deg = 80.0;
  h.push(0.0, v);
  v.aperture = 0.2;
  v.distance = 0.1;
  v.elevation_deg = 88.0;
  h.push(0.04, v);
  ParamMotion m[ViewParams::kCount];
  estimate_motion(h, m);
  const ViewParams p = extrapolate(m, 1.0);
  EXPECT_EQ(p.aperture, 0.0);
  EXPECT_EQ(p.distance, 0.01);
  EXPECT_EQ(p.elevation_deg, 90.0);
  EXPECT_EQ(offset_param(v, 3, -500.0).fov_deg, 0.5);
  EXPECT_DOUBLE_EQ(offset_param(v, 0, 365.0).azimuth_deg, wrap_degrees(v.azimuth_deg + 5.0));
}

TEST(CacheDeadReckoning, ExtremeFrameTimesGiveFiniteBoundedPredictions) {
  for (int variant = 0; variant < 3; ++variant) {
    ViewHistory h(4);
    for (int i = 0; i < 3; ++i) {
      ViewParams v;
      v.azimuth_deg = 10.0 * i * (i % 2 ? 1 : -1);
      v.distance = 3.0 + i;
      v.fov_deg = 30.0 + 5.0 * i;
      const double t = variant == 0   ? (i + 1) * 1e-300
                       : variant == 1 ? (i < 2 ? i * 0.04 : 1e308)
                                      : (i + 1) * 1e-150;
      h.push(t, v);
    }
    ParamMotion m[ViewParams::kCount];
    estimate_motion(h, m);
    for (const ParamMotion& pm : m) {
      EXPECT_TRUE(std::isfinite(pm.velocity)) << variant;
      EXPECT_TRUE(std::isfinite(pm.acceleration)) << variant;
    }
    for (const double t : {0.04, 0.32, 1e300}) {
      const ViewParams p = extrapolate(m, t);
      for (int i = 0; i < ViewParams::kCount; ++i) {
        EXPECT_TRUE(std::isfinite(p.get(i))) << variant << " " << ViewParams::name(i);
        if (i != 1 && i != 3) {  // elevation and fov: clamped into their ranges
          EXPECT_LE(std::abs(p.get(i) - h.back().view.get(i)), 360.0)
              << variant << " " << ViewParams::name(i);
        }
      }
      EXPECT_GT(p.distance, 0.0);
    }
  }
}

}  // namespace
}  // namespace lfc
