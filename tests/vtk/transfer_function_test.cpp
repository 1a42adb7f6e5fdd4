// Transfer-function defaults: the percentile window against analytic percentiles, a
// mostly dark stack, constant and float volumes with NaN, presets and their names.
#include "vtklfc/vtk/transfer_function.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>

#include "tests/support/synthetic_volumes.h"
#include "vtklfc/core/error.h"

namespace lfc::scene {
namespace {

using lfc::testing::make_volume;

TEST(TransferFunction, PercentileWindowOfARamp) {
  // Values 0..9999, each once: the p-th percentile is the value at rank ceil(p N) - 1.
  VolumePtr v = make_volume(100, 100, 1, {1, 1, 1}, [](int x, int y, int) { return 100 * y + x; });
  const Window w = percentile_window(*v, 0.5, 99.8);
  EXPECT_DOUBLE_EQ(w.lo, 49.0);
  EXPECT_DOUBLE_EQ(w.hi, 9979.0);
  const Window full = percentile_window(*v, 0.0, 100.0);
  EXPECT_DOUBLE_EQ(full.lo, 0.0);
  EXPECT_DOUBLE_EQ(full.hi, 9999.0);
}

TEST(TransferFunction, HotPixelsDoNotSetTheWindow) {
  // A dim ramp with 0.1 % saturated hot pixels: the window ends in the ramp, not at 65535.
  VolumePtr v = make_volume(100, 100, 10, {1, 1, 1}, [](int x, int y, int z) {
    return (x * 7 + y * 13 + z) % 1000 == 0 ? 65535.0 : 100.0 + x + y;
  });
  const Window w = percentile_window(*v);
  EXPECT_LT(w.hi, 400.0);
  EXPECT_GE(w.lo, 100.0);
}

TEST(TransferFunction, MostlyDarkStackStillShowsItsStructures) {
  // 99.95 % black with a small bright object of values 500..1500: both percentiles of the
  // whole stack are 0, the window must still cover the object.
  VolumePtr v = make_volume(64, 64, 32, {1, 1, 1}, [](int x, int y, int z) {
    return (x < 4 && y < 4 && z < 4) ? 500.0 + 1000.0 * (x + y + z) / 9.0 : 0.0;
  });
  const Window w = percentile_window(*v);
  EXPECT_DOUBLE_EQ(w.lo, 0.0);
  EXPECT_GT(w.hi, 1000.0);
  EXPECT_LE(w.hi, 1500.0);
}

TEST(TransferFunction, ConstantVolumeGetsAUnitWindow) {
  VolumePtr v = make_volume(8, 8, 8, {1, 1, 1}, [](int, int, int) { return 42.0; });
  const Window w = percentile_window(*v);
  EXPECT_DOUBLE_EQ(w.lo, 42.0);
  EXPECT_DOUBLE_EQ(w.hi, 43.0);
}

TEST(TransferFunction, FloatVolumeIgnoresNaN) {
  VolumeGrid g;
  g.nx = 1000;
  g.ny = 1;
  g.nz = 1;
  Volume v(g, VoxelType::Float32);
  float* p = static_cast<float*>(v.data());
  for (int i = 0; i < 1000; ++i) p[i] = i % 2 ? std::numeric_limits<float>::quiet_NaN() : float(i);
  const Window w = percentile_window(v, 0.0, 100.0);
  EXPECT_NEAR(w.lo, 0.0, 1e-9);
  EXPECT_NEAR(w.hi, 998.0, 998.0 / 65535.0 + 1e-9);  // one bin of 65536 over [0, 998]
  EXPECT_THROW(percentile_window(v, 50.0, 10.0), Error);
}

TEST(TransferFunction, OpacityRampShape) {
  TransferFunction tf;
  tf.opacity_start = 0.2;
  tf.opacity_gamma = 2.0;
  tf.opacity_max = 0.4;
  EXPECT_DOUBLE_EQ(tf.opacity_at(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(tf.opacity_at(0.2), 0.0);
  EXPECT_NEAR(tf.opacity_at(0.6), 0.4 * 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(tf.opacity_at(1.0), 0.4);
  EXPECT_DOUBLE_EQ(tf.opacity_at(3.0), 0.4);
}

TEST(TransferFunction, PresetsByName) {
  for (const std::string& name : preset_names()) {
    const Preset p = parse_preset(name);
    EXPECT_EQ(name, to_string(p));
    const auto colors = preset_colors(p);
    ASSERT_GE(colors.size(), 2u) << name;
    EXPECT_DOUBLE_EQ(colors.front().t, 0.0) << name;
    EXPECT_DOUBLE_EQ(colors.back().t, 1.0) << name;
    // Dark at the bottom of the window, bright at the top.
    EXPECT_LT(colors.front().r + colors.front().g + colors.front().b,
              colors.back().r + colors.back().g + colors.back().b)
        << name;
  }
  EXPECT_EQ(parse_preset("gray"), Preset::Grey);
  EXPECT_EQ(parse_preset("hot"), Preset::Fire);
  EXPECT_THROW(parse_preset("rainbow"), Error);
}

}  // namespace
}  // namespace lfc::scene
