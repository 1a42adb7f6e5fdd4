// Shared helpers of the GPU tests: skip cleanly without a usable device, and seeded random
// images with structure (so SSIM sees edges, flat regions and noise).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include "cuda/device.cuh"
#include "vtklfc/core/image.h"

#define LFC_REQUIRE_GPU()                                                   \
  do {                                                                      \
    if (::lfc::cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device"; \
  } while (0)

namespace lfc::test {

/// Premultiplied RGBA8: smooth gradients, a few hard-edged discs, noise of amplitude
/// `noise`, transparent border regions; colour <= alpha everywhere.
inline ImageRGBA8 structured_rgba(int w, int h, unsigned seed, int noise = 24) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  ImageRGBA8 img(w, h);
  const float cx = U(rng) * w, cy = U(rng) * h, rad = (0.1f + 0.3f * U(rng)) * float(h);
  const float fx = 0.02f + 0.1f * U(rng), fy = 0.02f + 0.1f * U(rng);
  std::uniform_int_distribution<int> N(-noise, noise);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      const float dx = float(x) - cx, dy = float(y) - cy;
      const bool disc = dx * dx + dy * dy < rad * rad;
      int a = disc ? 255 : int(127.5f + 127.5f * std::sin(fx * x) * std::cos(fy * y));
      if (x < w / 10) a = 0;  // a transparent strip
      a = std::min(255, std::max(0, a + (a > 0 ? N(rng) : 0)));
      for (int c = 0; c < 3; ++c) {
        int v = int(float(a) * (0.5f + 0.5f * std::sin(0.05f * float(x + 37 * c) + 0.03f * y)));
        v += N(rng);
        p[c] = std::uint8_t(std::min(a, std::max(0, v)));
      }
      p[3] = std::uint8_t(a);
    }
  return img;
}

/// A slightly changed copy of `a` (blur of one channel, extra noise, a shifted disc).
inline ImageRGBA8 perturbed(const ImageRGBA8& a, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> N(-12, 12);
  ImageRGBA8 b = a;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      std::uint8_t* p = b.at(x, y);
      const int al = p[3];
      for (int c = 0; c < 3; ++c)
        p[c] = std::uint8_t(std::min(al, std::max(0, int(p[c]) + N(rng))));
    }
  return b;
}

}  // namespace lfc::test
