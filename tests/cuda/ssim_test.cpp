// The fused CUDA SSIM kernel against the CPU reference (core/metrics/ssim.cpp, which agrees
// with scikit-image): same mean and map on random structured frames of several sizes
// (tile-aligned and not, the 11 x 11 minimum), RGBA8 and luminance inputs, and the
// symmetry and identity properties.
#include "cuda/metrics/ssim.cuh"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/cuda/gpu_test_support.h"

namespace lfc {
namespace {

struct Size {
  int w, h;
};

// The CPU reference accumulates in double; the kernel in float of tile-mean-shifted values.
// Per pixel that loses at most ~(255^2 * 2^-24 * a few) / C2 ~ 1e-4; the mean averages it.
constexpr double kMapTol = 1e-3;
constexpr double kMeanTol = 2e-5;

TEST(CudaSsim, MatchesCpuReferenceOnRandomFrames) {
  LFC_REQUIRE_GPU();
  const Size sizes[] = {{1280, 720}, {97, 61}, {11, 11}, {64, 32}, {33, 200}};
  const glm::vec3 backgrounds[] = {{0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}, {0.2f, 0.3f, 0.4f}};
  unsigned seed = 11;
  for (const Size& s : sizes)
    for (const glm::vec3& bg : backgrounds) {
      const ImageRGBA8 a = test::structured_rgba(s.w, s.h, ++seed);
      const ImageRGBA8 b = test::perturbed(a, ++seed);
      SsimOptions opt;
      opt.full_map = true;
      const SsimResult ref = ssim(a, b, bg, opt);
      const SsimResult gpu = cuda::ssim(a, b, bg, opt);
      EXPECT_NEAR(gpu.mean, ref.mean, kMeanTol) << s.w << "x" << s.h;
      ASSERT_EQ(gpu.map.pixels.size(), ref.map.pixels.size());
      double worst = 0.0;
      for (std::size_t i = 0; i < ref.map.pixels.size(); ++i) {
        ASSERT_TRUE(std::isfinite(gpu.map.pixels[i])) << "pixel " << i << " unwritten or NaN";
        worst = std::max(worst, double(std::fabs(gpu.map.pixels[i] - ref.map.pixels[i])));
      }
      EXPECT_LT(worst, kMapTol) << s.w << "x" << s.h;
      RecordProperty("max_map_error_" + std::to_string(s.w) + "x" + std::to_string(s.h),
                     std::to_string(worst));
    }
}

TEST(CudaSsim, LuminanceInputMatchesCpu) {
  LFC_REQUIRE_GPU();
  const ImageRGBA8 a = test::structured_rgba(301, 157, 5), b = test::perturbed(a, 6);
  const glm::vec3 bg(0.5f, 0.5f, 0.5f);
  const ImageF la = luminance(a, bg), lb = luminance(b, bg);
  SsimOptions opt;
  opt.data_range = 255.0;
  const double ref = ssim(la, lb, opt).mean;
  EXPECT_NEAR(cuda::ssim(la, lb, opt).mean, ref, kMeanTol);
  opt.data_range = 100.0;  // other constants
  EXPECT_NEAR(cuda::ssim(la, lb, opt).mean, ssim(la, lb, opt).mean, kMeanTol);
}

TEST(CudaSsim, IdenticalFramesGiveOneAndOrderDoesNotMatter) {
  LFC_REQUIRE_GPU();
  const ImageRGBA8 a = test::structured_rgba(200, 120, 7), b = test::perturbed(a, 8);
  const glm::vec3 bg(0.f);
  SsimOptions opt;
  opt.full_map = true;
  const SsimResult same = cuda::ssim(a, a, bg, opt);
  EXPECT_EQ(same.mean, 1.0);
  for (float v : same.map.pixels) ASSERT_EQ(v, 1.f);
  EXPECT_EQ(cuda::ssim(a, b, bg).mean, cuda::ssim(b, a, bg).mean);
  // Deterministic: the same inputs give the same bits.
  EXPECT_EQ(cuda::ssim(a, b, bg).mean, cuda::ssim(a, b, bg).mean);
}

TEST(CudaSsim, RejectsBadInput) {
  LFC_REQUIRE_GPU();
  const ImageRGBA8 a = test::structured_rgba(20, 20, 1), small = test::structured_rgba(10, 20, 2);
  EXPECT_THROW(cuda::ssim(a, small, glm::vec3(0.f)), Error);
  EXPECT_THROW(cuda::ssim(small, small, glm::vec3(0.f)), Error);
  SsimOptions bad;
  bad.data_range = 0.0;
  EXPECT_THROW(cuda::ssim(a, a, glm::vec3(0.f), bad), Error);
}

}  // namespace
}  // namespace lfc
