// `lfcvr ssim` as a user runs it, on the scikit-image fixture pairs (tests/io/fixtures/ssim):
// the frame SSIM on the first line, the object SSIM (alpha > 0 in either image, dilated by
// the window radius) with its pixel count on the second, both as skimage's full map gives
// them; a clear error for images of different sizes.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/app/run_child.h"

namespace {

const std::string kFixtures = std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/ssim/";

std::string line_with(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return line;
  return "";
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

TEST(CliSsim, PrintsFrameAndObjectSsimAsScikitImage) {
  std::ifstream in(kFixtures + "ssim_skimage.json");
  ASSERT_TRUE(in) << kFixtures;
  const nlohmann::json doc = nlohmann::json::parse(in);
  int small_objects = 0;
  for (const auto& c : doc["cases"]) {
    const std::string name = c["name"];
    const auto& bg = c["background"];
    const std::string background = number(255.0 * bg[0].get<double>()) + "," +
                                   number(255.0 * bg[1].get<double>()) + "," +
                                   number(255.0 * bg[2].get<double>());
    const auto r =
        lfc::test::run_child({LFCVR_EXE, "ssim", kFixtures + c["a"].get<std::string>(),
                              kFixtures + c["b"].get<std::string>(), "--background", background,
                              "--data-range", number(c["data_range"].get<double>()), "--object",
                              c["object_footprint"].get<std::string>()},
                             30.0);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const std::string frame = line_with(r.out, "ssim ");
    const std::string object = line_with(r.out, "object_ssim ");
    ASSERT_FALSE(frame.empty()) << r.out;
    ASSERT_FALSE(object.empty()) << r.out;
    double mean = 0, object_mean = 0;
    long long pixels = -1, interior = -1;
    ASSERT_EQ(std::sscanf(frame.c_str(), "ssim %lf", &mean), 1) << frame;
    ASSERT_EQ(std::sscanf(object.c_str(), "object_ssim %lf over %lld of %lld", &object_mean,
                          &pixels, &interior),
              3)
        << object;
    EXPECT_NEAR(mean, c["mean"].get<double>(), 1e-4) << name;
    EXPECT_NEAR(object_mean, c["object_mean"].get<double>(), 1e-4) << name;
    EXPECT_EQ(pixels, c["object_pixels"].get<std::int64_t>()) << name;
    const long long w = c["width"], h = c["height"];
    EXPECT_EQ(interior, (w - 10) * (h - 10)) << name;
    if (mean - object_mean > 0.05) ++small_objects;
  }
  EXPECT_GE(small_objects, 2) << "no fixture pairs where the object SSIM differs from the frame's";
}

TEST(CliSsim, OpaqueImagesTakeTheObjectFromTheColourByDefault) {
  // The same small object as premultiplied RGBA and as opaque PNGs over grey-blue: --object
  // auto finds the same footprint in both.
  const auto run = [](const char* a, const char* b) {
    return lfc::test::run_child(
        {LFCVR_EXE, "ssim", kFixtures + a, kFixtures + b, "--background", "25.5,51,76.5"}, 30.0);
  };
  const auto rgba = run("golgi_sparse_z12.png", "golgi_sparse_z13.png");
  const auto opaque = run("golgi_opaque_z12.png", "golgi_opaque_z13.png");
  ASSERT_EQ(rgba.exit_code, 0) << rgba.err;
  ASSERT_EQ(opaque.exit_code, 0) << opaque.err;
  long long n_rgba = -1, n_opaque = -2;
  double s_rgba = 0, s_opaque = 0;
  ASSERT_EQ(std::sscanf(line_with(rgba.out, "object_ssim ").c_str(), "object_ssim %lf over %lld",
                        &s_rgba, &n_rgba),
            2);
  ASSERT_EQ(std::sscanf(line_with(opaque.out, "object_ssim ").c_str(), "object_ssim %lf over %lld",
                        &s_opaque, &n_opaque),
            2);
  EXPECT_EQ(n_opaque, n_rgba);
  EXPECT_NEAR(s_opaque, s_rgba, 2e-3);  // the same images up to the compositing's rounding
  EXPECT_FALSE(line_with(opaque.out, "object: pixels whose colour differs").empty()) << opaque.out;
  EXPECT_FALSE(line_with(rgba.out, "object: pixels with alpha").empty()) << rgba.out;
}

TEST(CliSsim, ImagesOfDifferentSizesGetOneLine) {
  const auto r = lfc::test::run_child(
      {LFCVR_EXE, "ssim", kFixtures + "em.png", kFixtures + "golgi_z12.png"}, 30.0);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("differ in size"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("em.png"), std::string::npos) << r.err;
}
