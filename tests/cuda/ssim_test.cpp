// The fused CUDA SSIM kernel against the CPU reference (core/metrics/ssim.cpp, which agrees
// with scikit-image): same mean and map on random structured frames of several sizes
// (tile-aligned and not, the 11 x 11 minimum), RGBA8 and luminance inputs, the object
// SSIM (footprint formed in the kernel from alpha, exact pixel counts), and the symmetry and
// identity properties.
#include "cuda/metrics/ssim.cuh"

#include <cmath>
#include <random>
#include <vector>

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
      EXPECT_EQ(gpu.object_pixels, ref.object_pixels) << s.w << "x" << s.h;
      EXPECT_EQ(gpu.interior_pixels, ref.interior_pixels) << s.w << "x" << s.h;
      EXPECT_NEAR(gpu.object_mean, ref.object_mean, kMeanTol) << s.w << "x" << s.h;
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

// A transparent frame with a few small objects, some across the 32-pixel tile borders and
// near the image edges, so the footprint's dilation crosses tiles.
ImageRGBA8 sparse_objects(int w, int h, unsigned seed) {
  ImageRGBA8 img = test::structured_rgba(w, h, seed);
  std::mt19937 rng(seed);
  struct Disc {
    int x, y, r;
  };
  std::vector<Disc> discs = {{31, 32, 3}, {64, 5, 2}, {w - 2, h / 2, 4}, {w / 2, h - 1, 1}};
  for (int k = 0; k < 4; ++k)
    discs.push_back({int(rng() % unsigned(w)), int(rng() % unsigned(h)), int(1 + rng() % 6u)});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool inside = false;
      for (const Disc& d : discs)
        inside = inside || (x - d.x) * (x - d.x) + (y - d.y) * (y - d.y) <= d.r * d.r;
      if (!inside)
        for (int c = 0; c < 4; ++c) img.at(x, y)[c] = 0;
    }
  return img;
}

TEST(CudaSsim, ObjectSsimOfSmallObjectsMatchesCpu) {
  LFC_REQUIRE_GPU();
  const Size sizes[] = {{1280, 720}, {97, 61}, {11, 11}, {200, 64}};
  unsigned seed = 40;
  for (const Size& s : sizes) {
    const ImageRGBA8 a = sparse_objects(s.w, s.h, ++seed);
    const unsigned b_seed = ++seed;
    const ImageRGBA8 b = test::perturbed(sparse_objects(s.w, s.h, b_seed), ++seed);
    const glm::vec3 bg(0.1f, 0.2f, 0.3f);
    const SsimResult ref = ssim(a, b, bg), gpu = cuda::ssim(a, b, bg);
    ASSERT_GT(ref.object_pixels, 0) << s.w << "x" << s.h;
    EXPECT_EQ(gpu.object_pixels, ref.object_pixels) << s.w << "x" << s.h;
    EXPECT_NEAR(gpu.object_mean, ref.object_mean, kMeanTol) << s.w << "x" << s.h;
    EXPECT_NEAR(gpu.mean, ref.mean, kMeanTol) << s.w << "x" << s.h;
    // Luminance with the footprint made on the host gives the same as the RGBA kernel.
    const ImageF la = luminance(a, bg), lb = luminance(b, bg);
    const SsimResult luma = cuda::ssim(la, lb, ssim_object_footprint(a, b));
    EXPECT_EQ(luma.object_pixels, gpu.object_pixels);
    EXPECT_NEAR(luma.object_mean, gpu.object_mean, kMeanTol);
  }
  // Nothing in either frame: no object pixels, the object mean falls back to the frame's.
  const ImageRGBA8 empty(64, 48);
  const SsimResult none = cuda::ssim(empty, empty, glm::vec3(0.f));
  EXPECT_EQ(none.object_pixels, 0);
  EXPECT_EQ(none.object_mean, none.mean);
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
  const SsimResult all = cuda::ssim(la, lb, opt);  // no alpha: every pixel is object
  EXPECT_EQ(all.object_mean, all.mean);
  EXPECT_EQ(all.object_pixels, all.interior_pixels);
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
  EXPECT_EQ(same.object_mean, 1.0);
  for (float v : same.map.pixels) ASSERT_EQ(v, 1.f);
  EXPECT_EQ(cuda::ssim(a, b, bg).mean, cuda::ssim(b, a, bg).mean);
  EXPECT_EQ(cuda::ssim(a, b, bg).object_mean, cuda::ssim(b, a, bg).object_mean);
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
  const ImageF l(20, 20, 1.f);
  EXPECT_THROW(cuda::ssim(l, l, ImageGray8(20, 19, 1)), Error);
}

}  // namespace
}  // namespace lfc
