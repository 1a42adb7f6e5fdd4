#include "vtklfc/core/metrics/ssim.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim_math.h"

namespace lfc {

namespace {

ImageF random_image(int w, int h, unsigned seed, float lo = 0.f, float hi = 255.f) {
  ImageF img(w, h);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  for (float& v : img.pixels) v = u(rng);
  return img;
}

// Smooth random texture (sums of a few sinusoids), so that SSIM is far from 0 and 1.
ImageF texture(int w, int h, unsigned seed) {
  ImageF img(w, h);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double fx[4], fy[4], ph[4];
  for (int k = 0; k < 4; ++k) {
    fx[k] = 0.05 + 0.3 * u(rng);
    fy[k] = 0.05 + 0.3 * u(rng);
    ph[k] = 6.28 * u(rng);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double v = 0.0;
      for (int k = 0; k < 4; ++k) v += std::sin(fx[k] * x + fy[k] * y + ph[k]);
      img.at(x, y)[0] = float(128.0 + 28.0 * v + 20.0 * (u(rng) - 0.5));
    }
  return img;
}

// Direct (non-separable) SSIM map in double: the 11 x 11 window with reflected indices.
// An independent check of the separable, shifted, ring-free implementation.
ImageF direct_ssim_map(const ImageF& a, const ImageF& b, double data_range) {
  double taps[kSsimWindow];
  ssim_gaussian_taps(kSsimSigma, kSsimRadius, taps);
  const SsimConstants c = ssim_constants(data_range);
  ImageF out(a.width, a.height);
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      double mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
      for (int j = 0; j < kSsimWindow; ++j)
        for (int i = 0; i < kSsimWindow; ++i) {
          const int sx = ssim_reflect(x + i - kSsimRadius, a.width);
          const int sy = ssim_reflect(y + j - kSsimRadius, a.height);
          const double w = taps[i] * taps[j];
          const double va = a.at(sx, sy)[0], vb = b.at(sx, sy)[0];
          mx += w * va;
          my += w * vb;
          mxx += w * va * va;
          myy += w * vb * vb;
          mxy += w * va * vb;
        }
      // The textbook formula, not ssim_from_moments, so the two are checked together.
      const double vx = mxx - mx * mx, vy = myy - my * my, vxy = mxy - mx * my;
      out.at(x, y)[0] = float((2 * mx * my + c.c1) * (2 * vxy + c.c2) /
                              ((mx * mx + my * my + c.c1) * (vx + vy + c.c2)));
    }
  return out;
}

double interior_mean(const ImageF& map) {
  double s = 0.0;
  for (int y = kSsimRadius; y < map.height - kSsimRadius; ++y)
    for (int x = kSsimRadius; x < map.width - kSsimRadius; ++x) s += map.at(x, y)[0];
  return s / (double(map.width - 2 * kSsimRadius) * double(map.height - 2 * kSsimRadius));
}

SsimOptions with_map(bool single_precision = false) {
  SsimOptions o;
  o.full_map = true;
  o.single_precision = single_precision;
  return o;
}

// Documented accuracy of the two accumulation precisions (ssim.h) on 8-bit-range data.
double tolerance(bool single_precision) {
  return single_precision ? 1e-4 : 1e-9;
}

}  // namespace

TEST(Ssim, GaussianTapsMatchTheWindowDefinition) {
  double taps[kSsimWindow];
  ssim_gaussian_taps(kSsimSigma, kSsimRadius, taps);
  double sum = 0.0;
  for (double t : taps) sum += t;
  EXPECT_NEAR(sum, 1.0, 1e-15);
  for (int i = 0; i < kSsimWindow; ++i) {
    EXPECT_DOUBLE_EQ(taps[i], taps[kSsimWindow - 1 - i]);
    const double x = i - kSsimRadius;
    EXPECT_NEAR(taps[i] / taps[kSsimRadius], std::exp(-x * x / (2 * 1.5 * 1.5)), 1e-15);
  }
  // scipy's truncate = 3.5 at sigma 1.5 gives radius int(3.5 * 1.5 + 0.5) = 5.
  EXPECT_EQ(kSsimRadius, int(3.5 * kSsimSigma + 0.5));
}

TEST(Ssim, ReflectIsHalfSampleSymmetric) {
  // scipy.ndimage mode 'reflect' on [a b c]: ... c b a | a b c | c b a | a b c ...
  const int expected[] = {0, 1, 2, 2, 1, 0, 0, 1, 2};  // i = -6 .. 2 and 3 .. 8 folded
  for (int i = -6; i <= 2; ++i) EXPECT_EQ(ssim_reflect(i, 3), expected[i + 6]) << i;
  EXPECT_EQ(ssim_reflect(3, 3), 2);
  EXPECT_EQ(ssim_reflect(4, 3), 1);
  EXPECT_EQ(ssim_reflect(5, 3), 0);
  EXPECT_EQ(ssim_reflect(6, 3), 0);
  EXPECT_EQ(ssim_reflect(-1, 1), 0);
  EXPECT_EQ(ssim_reflect(7, 1), 0);
}

TEST(Ssim, IdenticalImagesGiveExactlyOne) {
  for (bool single : {false, true}) {
    const ImageF a = random_image(37, 23, 7);
    const SsimResult r = ssim(a, a, with_map(single));
    EXPECT_EQ(r.mean, 1.0) << "single_precision " << single;
    for (float v : r.map.pixels) ASSERT_EQ(v, 1.0f);
    const ImageF t = texture(64, 48, 3);
    EXPECT_EQ(ssim(t, t, with_map(single)).mean, 1.0);
  }
}

TEST(Ssim, ConstantImagesGiveTheLuminanceTerm) {
  // Zero variances: SSIM = (2 a b + C1) / (a^2 + b^2 + C1) at every pixel.
  const double c1 = (0.01 * 255) * (0.01 * 255);
  for (auto [va, vb] : {std::pair{100.f, 120.f}, {0.f, 255.f}, {30.f, 30.f}, {250.f, 5.f}}) {
    const ImageF a(20, 15, va), b(20, 15, vb);
    const double expected = (2.0 * va * vb + c1) / (double(va) * va + double(vb) * vb + c1);
    for (bool single : {false, true}) {
      const SsimResult r = ssim(a, b, with_map(single));
      EXPECT_NEAR(r.mean, expected, tolerance(single)) << va << " vs " << vb;
      for (float v : r.map.pixels) ASSERT_NEAR(v, expected, std::max(tolerance(single), 1e-7));
    }
  }
}

TEST(Ssim, ConstantOffsetOfARampHasClosedForm) {
  // a = linear ramp, b = a + d. Inside the interior the window never reaches an edge, so
  // the local mean of a is a itself, the (co)variances of a and b are equal, the
  // contrast-structure term is exactly 1 and SSIM = (2 m (m + d) + C1) / (m^2 + (m+d)^2 + C1).
  const int w = 61, h = 40;
  const double d = 17.0, c1 = (0.01 * 255) * (0.01 * 255);
  ImageF a(w, h), b(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      a.at(x, y)[0] = float(20.0 + 2.5 * x + 1.5 * y);
      b.at(x, y)[0] = float(a.at(x, y)[0] + d);
    }
  for (bool single : {false, true}) {
    const SsimResult r = ssim(a, b, with_map(single));
    double sum = 0.0;
    for (int y = kSsimRadius; y < h - kSsimRadius; ++y)
      for (int x = kSsimRadius; x < w - kSsimRadius; ++x) {
        const double m = a.at(x, y)[0];
        const double s = (2 * m * (m + d) + c1) / (m * m + (m + d) * (m + d) + c1);
        // The map is stored as float: 1e-7 on top of the accumulation error.
        ASSERT_NEAR(r.map.at(x, y)[0], s, tolerance(single) + 1e-7) << x << "," << y;
        sum += s;
      }
    EXPECT_NEAR(r.mean, sum / ((w - 2 * kSsimRadius) * (h - 2 * kSsimRadius)),
                tolerance(single) + 1e-7);
    EXPECT_LT(r.mean, 1.0);
  }
}

TEST(Ssim, IsSymmetric) {
  const ImageF a = texture(50, 30, 1), b = texture(50, 30, 2);
  for (bool single : {false, true}) {
    const SsimResult ab = ssim(a, b, with_map(single)), ba = ssim(b, a, with_map(single));
    EXPECT_EQ(ab.mean, ba.mean);
    EXPECT_EQ(ab.map.pixels, ba.map.pixels);
  }
}

TEST(Ssim, MatchesDirectWindowSumIncludingReflectedBorders) {
  const ImageF a = texture(23, 17, 11), b = random_image(23, 17, 12, 40.f, 220.f);
  const ImageF ref = direct_ssim_map(a, b, 255.0);
  for (bool single : {false, true}) {
    const SsimResult r = ssim(a, b, with_map(single));
    ASSERT_EQ(r.map.width, 23);
    ASSERT_EQ(r.map.height, 17);
    double worst = 0.0;
    for (std::size_t i = 0; i < ref.pixels.size(); ++i)
      worst = std::max(worst, double(std::abs(r.map.pixels[i] - ref.pixels[i])));
    EXPECT_LT(worst, tolerance(single) + 1e-7) << "single_precision " << single;
    EXPECT_NEAR(r.mean, interior_mean(ref), tolerance(single) + 1e-7);
  }
}

TEST(Ssim, MeanIsTheInteriorMeanOfTheMap) {
  const ImageF a = texture(40, 31, 5), b = texture(40, 31, 6);
  const SsimResult r = ssim(a, b, with_map());
  EXPECT_NEAR(r.mean, interior_mean(r.map), 1e-7);
  EXPECT_TRUE(ssim(a, b).map.empty());  // no map unless asked for
  EXPECT_NEAR(ssim(a, b).mean, r.mean, 0.0);
}

TEST(Ssim, InvertedImageIsAnticorrelated) {
  ImageF a = texture(48, 48, 9), inv(48, 48);
  for (std::size_t i = 0; i < a.pixels.size(); ++i) inv.pixels[i] = 255.f - a.pixels[i];
  const SsimResult r = ssim(a, inv, with_map());
  EXPECT_LT(r.mean, 0.0);
  for (float v : r.map.pixels) {
    ASSERT_GE(v, -1.f);
    ASSERT_LE(v, 1.f);
  }
}

TEST(Ssim, ScalingImagesAndDataRangeTogetherChangesNothing) {
  const ImageF a = texture(32, 32, 21), b = texture(32, 32, 22);
  ImageF a2 = a, b2 = b;
  for (float& v : a2.pixels) v /= 255.f;
  for (float& v : b2.pixels) v /= 255.f;
  SsimOptions unit;
  unit.data_range = 1.0;
  EXPECT_NEAR(ssim(a2, b2, unit).mean, ssim(a, b).mean, 1e-6);
  // A smaller data range means smaller constants, hence more weight on the differences.
  SsimOptions small;
  small.data_range = 50.0;
  EXPECT_LT(ssim(a, b, small).mean, ssim(a, b).mean);
}

TEST(Ssim, SinglePrecisionStaysWithinItsStatedErrorOnABrightObjectOverBlack) {
  // Flat regions far from the common mean with tiny variances: the worst case for float
  // window sums (ssim.h states up to ~1e-4).
  ImageF a(200, 160), b(200, 160);
  std::mt19937 rng(32);
  std::normal_distribution<float> n(0.f, 0.7f);
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const float v = (x > 30 && x < 150 && y > 20 && y < 140) ? 255.f : 0.f;
      a.at(x, y)[0] = v;
      b.at(x, y)[0] = std::clamp(v + n(rng), 0.f, 255.f);
    }
  SsimOptions single;
  single.single_precision = true;
  single.full_map = true;
  SsimOptions dbl = single;
  dbl.single_precision = false;
  const SsimResult f = ssim(a, b, single), d = ssim(a, b, dbl);
  EXPECT_NEAR(f.mean, d.mean, 1e-4);
  double worst = 0.0;
  for (std::size_t i = 0; i < f.map.pixels.size(); ++i)
    worst = std::max(worst, double(std::abs(f.map.pixels[i] - d.map.pixels[i])));
  std::printf("single vs double precision on a bright object: mean %.2e, worst pixel %.2e\n",
              std::abs(f.mean - d.mean), worst);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(d.mean, 1.0);
}

TEST(Ssim, RejectsBadInput) {
  const ImageF a = random_image(20, 20, 1);
  try {
    ssim(a, random_image(21, 20, 2));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("20x20"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("21x20"), std::string::npos) << e.what();
  }
  try {
    ssim(random_image(10, 40, 1), random_image(10, 40, 2));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("11x11"), std::string::npos) << e.what();
  }
  ImageF nan = a;
  nan.pixels[17] = std::nanf("");
  EXPECT_THROW(ssim(a, nan), Error);
  ImageF inf = a;
  inf.pixels[3] = INFINITY;
  EXPECT_THROW(ssim(inf, a), Error);
  for (double range : {0.0, -1.0, double(NAN), double(INFINITY)}) {
    SsimOptions o;
    o.data_range = range;
    EXPECT_THROW(ssim(a, a, o), Error) << range;
  }
  EXPECT_THROW(ssim(ImageF(), ImageF()), Error);
}

TEST(Ssim, LuminanceCompositesPremultipliedColourOverTheBackground) {
  ImageRGBA8 img(3, 1);
  const std::uint8_t px[12] = {0, 0, 0, 0, 10, 200, 30, 255, 50, 60, 70, 128};
  std::copy(px, px + 12, img.pixels.begin());
  const glm::vec3 bg(1.0f, 0.5f, 0.0f);
  const ImageF l = luminance(img, bg);
  EXPECT_NEAR(l.pixels[0], 0.299 * 255 + 0.587 * 127.5, 1e-3);            // transparent: background
  EXPECT_NEAR(l.pixels[1], 0.299 * 10 + 0.587 * 200 + 0.114 * 30, 1e-3);  // opaque
  const double t = (255.0 - 128.0) / 255.0;
  EXPECT_NEAR(l.pixels[2], 0.299 * (50 + t * 255) + 0.587 * (60 + t * 127.5) + 0.114 * 70, 1e-3);
  // Grey pixels have their own value as luma.
  ImageRGBA8 grey(1, 1);
  grey.pixels = {77, 77, 77, 255};
  EXPECT_NEAR(luminance(grey, glm::vec3(0.f)).pixels[0], 77.0, 1e-4);
  // Float RGBA in 0..1 gives the same 0..255 luma.
  ImageRGBAF f(3, 1);
  for (int i = 0; i < 12; ++i) f.pixels[i] = px[i] / 255.f;
  const ImageF lf = luminance(f, bg);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(lf.pixels[i], l.pixels[i], 1e-3);
}

TEST(Ssim, RgbaFramesOverBackground) {
  ImageRGBA8 a(16, 16), b(16, 16);
  for (std::size_t i = 0; i < a.pixels.size(); i += 4) {
    a.pixels[i] = std::uint8_t(i % 200);
    a.pixels[i + 3] = 200;
  }
  b = a;
  EXPECT_EQ(ssim(a, b, glm::vec3(0.2f)).mean, 1.0);
  b.pixels[4 * 40 + 1] = 150;
  EXPECT_LT(ssim(a, b, glm::vec3(0.2f)).mean, 1.0);
  EXPECT_THROW(ssim(a, ImageRGBA8(16, 17), glm::vec3(0.f)), Error);
}

namespace {

// A small premultiplied object (a textured disc) on a transparent background, as a volume
// rendering of a small specimen gives; `shift` moves the disc, `seed` changes its texture.
ImageRGBA8 small_object(int w, int h, int cx, int cy, int radius, unsigned seed) {
  ImageRGBA8 img(w, h);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(60, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
      std::uint8_t* p = img.at(x, y);
      const int alpha = u(rng);
      p[0] = std::uint8_t(alpha * 3 / 4);
      p[1] = std::uint8_t(alpha / 2);
      p[2] = std::uint8_t(alpha / 4);
      p[3] = std::uint8_t(alpha);
    }
  return img;
}

// The footprint by its definition: some pixel of the clipped 11 x 11 window has alpha > 0.
bool window_sees_object(const ImageRGBA8& a, const ImageRGBA8& b, int x, int y) {
  for (int j = std::max(0, y - kSsimRadius); j <= std::min(a.height - 1, y + kSsimRadius); ++j)
    for (int i = std::max(0, x - kSsimRadius); i <= std::min(a.width - 1, x + kSsimRadius); ++i)
      if (a.at(i, j)[3] > 0 || b.at(i, j)[3] > 0) return true;
  return false;
}

}  // namespace

TEST(Ssim, FootprintIsTheObjectDilatedByTheWindowRadius) {
  const int w = 60, h = 45;
  ImageRGBA8 a(w, h), b(w, h);
  a.at(20, 15)[3] = 1;   // alpha alone counts, whatever the colour
  b.at(2, 40)[3] = 255;  // near a corner: the window is clipped
  b.at(2, 40)[0] = 255;
  const ImageGray8 fp = ssim_object_footprint(a, b);
  ASSERT_EQ(fp.width, w);
  ASSERT_EQ(fp.height, h);
  int marked = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      ASSERT_EQ(fp.at(x, y)[0] != 0, window_sees_object(a, b, x, y)) << x << "," << y;
      marked += fp.at(x, y)[0] != 0;
    }
  EXPECT_EQ(marked, 11 * 11 + 8 * 10);  // a full square and one clipped at x < 0, y >= 45
  EXPECT_EQ(ssim_object_footprint(b, a).pixels, fp.pixels);
  // A random object: the dilation against the definition everywhere.
  const ImageRGBA8 c = small_object(37, 29, 10, 20, 4, 3), d = small_object(37, 29, 30, 5, 2, 4);
  const ImageGray8 fcd = ssim_object_footprint(c, d);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      ASSERT_EQ(fcd.at(x, y)[0] != 0, window_sees_object(c, d, x, y)) << x << "," << y;
  EXPECT_THROW(ssim_object_footprint(a, ImageRGBA8(w, h + 1)), Error);
}

TEST(Ssim, ObjectMeanIsTheMaskedMeanOfTheMap) {
  // The second frame's disc is shifted and retextured: the object differs, the background
  // is identical (SSIM 1 there), so the frame mean flatters and the object mean does not.
  const int w = 160, h = 120;
  const ImageRGBA8 a = small_object(w, h, 70, 60, 12, 1), b = small_object(w, h, 72, 59, 12, 2);
  for (bool single : {false, true}) {
    const SsimResult r = ssim(a, b, glm::vec3(0.f), with_map(single));
    const ImageGray8 fp = ssim_object_footprint(a, b);
    double sum = 0.0;
    std::int64_t n = 0;
    for (int y = kSsimRadius; y < h - kSsimRadius; ++y)
      for (int x = kSsimRadius; x < w - kSsimRadius; ++x)
        if (fp.at(x, y)[0]) {
          sum += r.map.at(x, y)[0];
          ++n;
        }
    ASSERT_GT(n, 0);
    EXPECT_EQ(r.object_pixels, n);
    EXPECT_EQ(r.interior_pixels, std::int64_t(w - 2 * kSsimRadius) * (h - 2 * kSsimRadius));
    // The map is stored in float; the sums are not.
    EXPECT_NEAR(r.object_mean, sum / double(n), 1e-6);
    EXPECT_LT(r.object_mean, r.mean - 0.1) << "the background flatters the frame mean";
    // Outside the footprint both frames are the same background: SSIM exactly 1 there.
    for (int y = kSsimRadius; y < h - kSsimRadius; ++y)
      for (int x = kSsimRadius; x < w - kSsimRadius; ++x)
        if (!fp.at(x, y)[0]) {
          ASSERT_EQ(r.map.at(x, y)[0], 1.f) << x << "," << y;
        }
    // The frame mean is the object's pixels and the perfect rest, weighted by their share.
    const double rest = double(r.interior_pixels - n);
    EXPECT_NEAR(r.mean, (r.object_mean * double(n) + rest) / double(r.interior_pixels), 1e-9);
  }
}

TEST(Ssim, OpaqueFramesAndLuminanceHaveTheFrameMeanAsObjectMean) {
  ImageRGBA8 a = small_object(50, 40, 25, 20, 30, 5), b = small_object(50, 40, 25, 20, 30, 6);
  for (std::size_t i = 3; i < a.pixels.size(); i += 4) a.pixels[i] = 255;  // all object
  const SsimResult r = ssim(a, b, glm::vec3(0.3f));
  EXPECT_EQ(r.object_pixels, r.interior_pixels);
  EXPECT_EQ(r.object_mean, r.mean);  // the same sums, bit for bit
  EXPECT_LT(r.mean, 1.0);
  const ImageF la = texture(40, 31, 5), lb = texture(40, 31, 6);
  for (bool single : {false, true}) {
    SsimOptions o;
    o.single_precision = single;
    const SsimResult l = ssim(la, lb, o);
    EXPECT_EQ(l.object_mean, l.mean);
    EXPECT_EQ(l.object_pixels, std::int64_t(30 * 21));
    EXPECT_EQ(l.object_pixels, l.interior_pixels);
    // An all-ones footprint is the same as none.
    const SsimResult f = ssim(la, lb, ImageGray8(40, 31, 1), o);
    EXPECT_EQ(f.object_mean, l.mean);
    EXPECT_EQ(f.mean, l.mean);
  }
}

TEST(Ssim, NoObjectInEitherFrameGivesTheFrameMeanOverNoPixels) {
  const ImageRGBA8 empty(30, 20);
  const SsimResult r = ssim(empty, empty, glm::vec3(0.5f));
  EXPECT_EQ(r.object_pixels, 0);
  EXPECT_EQ(r.mean, 1.0);
  EXPECT_EQ(r.object_mean, r.mean);
  // A black frame against the object scores the object alone, not the empty background.
  const ImageRGBA8 obj = small_object(30, 20, 15, 10, 3, 9);
  const SsimResult black = ssim(empty, obj, glm::vec3(0.f));
  EXPECT_GT(black.object_pixels, 0);
  EXPECT_LT(black.object_mean, black.mean);
}

TEST(Ssim, FootprintOfOpaqueFramesIsWhereTheyDifferFromTheBackground) {
  // The frames composited over a background as a PNG writer does: the footprint of the
  // colour that differs from the background equals the alpha footprint of the originals.
  const ImageRGBA8 a = small_object(70, 50, 30, 25, 6, 11), b = small_object(70, 50, 36, 22, 5, 12);
  for (const glm::vec3 bg : {glm::vec3(0.f), glm::vec3(0.1f, 0.2f, 0.3f)}) {
    auto over = [&](const ImageRGBA8& img) {
      ImageRGBA8 out = img;
      for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
        const double t = 1.0 - img.pixels[i + 3] / 255.0;
        for (int c = 0; c < 3; ++c)
          out.pixels[i + c] = std::uint8_t(std::lround(img.pixels[i + c] + t * 255.0 * bg[c]));
        out.pixels[i + 3] = 255;
      }
      return out;
    };
    EXPECT_EQ(ssim_object_footprint_over(over(a), over(b), bg).pixels,
              ssim_object_footprint(a, b).pixels);
  }
  // Opaque everywhere, so the alpha footprint is the whole frame.
  const ImageRGBA8 grey(20, 20, 255);
  EXPECT_EQ(ssim_object_footprint_over(grey, grey, glm::vec3(1.f)).pixels,
            std::vector<std::uint8_t>(400, 0));
  EXPECT_THROW(ssim_object_footprint_over(grey, ImageRGBA8(20, 21), glm::vec3(0.f)), Error);
}

TEST(Ssim, FootprintOfTheWrongSizeIsRefused) {
  const ImageF a = texture(20, 20, 1), b = texture(20, 20, 2);
  try {
    ssim(a, b, ImageGray8(20, 21, 1));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("20x21"), std::string::npos) << e.what();
  }
}

TEST(Ssim, VariantNamesTheParameters) {
  const std::string v = ssim_variant(SsimOptions{}, glm::vec3(0.f, 0.f, 0.f));
  for (const char* part : {"11x11", "sigma 1.5", "K1 0.01", "K2 0.03", "population", "Rec. 601",
                           "data range 255", "object SSIM", "alpha > 0"})
    EXPECT_NE(v.find(part), std::string::npos) << part << " in " << v;
}

TEST(Ssim, MapToGrey) {
  ImageF m(4, 1);
  m.pixels = {-0.5f, 0.f, 0.5f, 1.f};
  const ImageGray8 g = ssim_map_to_gray(m);
  EXPECT_EQ(g.pixels, (std::vector<std::uint8_t>{0, 0, 128, 255}));
}

TEST(Ssim, SpeedAt1280x720IsLogged) {
  // Timing is logged, not asserted; the check is that float and double agree at this size.
  const ImageF a = texture(1280, 720, 41), b = texture(1280, 720, 41 + 1);
  SsimOptions single;
  single.single_precision = true;
  double best_float = 1e9, best_double = 1e9, mean_float = 0.0, mean_double = 0.0;
  for (int rep = 0; rep < 3; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    mean_float = ssim(a, b, single).mean;
    auto t1 = std::chrono::steady_clock::now();
    mean_double = ssim(a, b).mean;
    auto t2 = std::chrono::steady_clock::now();
    best_float = std::min(best_float, std::chrono::duration<double>(t1 - t0).count());
    best_double = std::min(best_double, std::chrono::duration<double>(t2 - t1).count());
  }
  EXPECT_NEAR(mean_float, mean_double, 1e-5);
  std::printf(
      "SSIM 1280x720 on one core: float %.2f ms (%.0f frames/s), double %.2f ms "
      "(%.0f frames/s)\n",
      1e3 * best_float, 1.0 / best_float, 1e3 * best_double, 1.0 / best_double);
  RecordProperty("float_frames_per_s", std::to_string(1.0 / best_float));
  RecordProperty("double_frames_per_s", std::to_string(1.0 / best_double));
}

}  // namespace lfc
