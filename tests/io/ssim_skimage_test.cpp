// SSIM against scikit-image on real image pairs: the PNG pairs and skimage's results in
// tests/io/fixtures/ssim (made by datasets-scripts/make_ssim_fixtures.py from the shared
// test stacks). The means, object means (the masked mean of skimage's full map over the
// object's footprint) and sampled map values must agree within 1e-4 (DESIGN.md §3); the
// footprint's pixel count exactly.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/io/image_io.h"

namespace lfc {

namespace {

const std::string kFixtures = std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/ssim/";

nlohmann::json load_fixture() {
  std::ifstream in(kFixtures + "ssim_skimage.json");
  if (!in) throw std::runtime_error("missing " + kFixtures + "ssim_skimage.json");
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(SsimSkimage, AgreesWithScikitImageOnRealImagePairs) {
  const nlohmann::json doc = load_fixture();
  ASSERT_GE(doc["cases"].size(), 10u);
  for (bool single : {false, true}) {
    double worst_mean = 0.0, worst_map = 0.0, worst_object = 0.0;
    for (const auto& c : doc["cases"]) {
      const std::string name = c["name"];
      const ImageRGBA8 a = io::read_png(kFixtures + c["a"].get<std::string>());
      const ImageRGBA8 b = io::read_png(kFixtures + c["b"].get<std::string>());
      ASSERT_EQ(a.width, c["width"].get<int>()) << name;
      ASSERT_EQ(a.height, c["height"].get<int>()) << name;
      const auto& bg = c["background"];
      SsimOptions options;
      options.data_range = c["data_range"];
      options.full_map = true;
      options.single_precision = single;
      const glm::vec3 background(bg[0].get<float>(), bg[1].get<float>(), bg[2].get<float>());
      // The footprint from alpha (the RGBA overload), or for opaque images from the colour.
      const bool by_colour = c["object_footprint"] == "background";
      const SsimResult r = by_colour ? ssim(luminance(a, background), luminance(b, background),
                                            ssim_object_footprint_over(a, b, background), options)
                                     : ssim(a, b, background, options);
      const double expected = c["mean"];
      EXPECT_NEAR(r.mean, expected, 1e-4) << name;
      worst_mean = std::max(worst_mean, std::abs(r.mean - expected));
      const double expected_object = c["object_mean"];
      EXPECT_NEAR(r.object_mean, expected_object, 1e-4) << name;
      EXPECT_EQ(r.object_pixels, c["object_pixels"].get<std::int64_t>()) << name;
      worst_object = std::max(worst_object, std::abs(r.object_mean - expected_object));
      for (const auto& s : c["map_samples"]) {
        const int x = s[0], y = s[1];
        const double v = s[2];
        EXPECT_NEAR(r.map.at(x, y)[0], v, 1e-4) << name << " at " << x << "," << y;
        worst_map = std::max(worst_map, std::abs(double(r.map.at(x, y)[0]) - v));
      }
    }
    std::printf(
        "SSIM vs skimage %s (%zu pairs): worst |mean diff| %.3g, |object mean diff| %.3g, "
        "|map diff| %.3g\n",
        single ? "single precision" : "double precision", doc["cases"].size(), worst_mean,
        worst_object, worst_map);
    RecordProperty(single ? "worst_mean_diff_single" : "worst_mean_diff_double",
                   std::to_string(worst_mean));
  }
}

TEST(SsimSkimage, FixturePairsAreDistinctAndNonTrivial) {
  // Guards the fixture itself: every case compares different images, away from 0 and 1.
  const nlohmann::json doc = load_fixture();
  for (const auto& c : doc["cases"]) {
    EXPECT_NE(c["a"], c["b"]);
    EXPECT_GT(c["mean"].get<double>(), 0.05) << c["name"];
    EXPECT_LT(c["mean"].get<double>(), 0.999) << c["name"];
  }
  // At least one pair is a small object on a transparent background, where the object
  // SSIM and the frame SSIM differ clearly.
  int small_objects = 0;
  for (const auto& c : doc["cases"]) {
    const double gap = c["mean"].get<double>() - c["object_mean"].get<double>();
    if (gap > 0.05) {
      ++small_objects;
      EXPECT_LT(c["object_pixels"].get<double>(),
                0.5 * c["width"].get<double>() * c["height"].get<double>());
    }
  }
  EXPECT_GE(small_objects, 2);  // alpha and opaque
}

}  // namespace lfc
