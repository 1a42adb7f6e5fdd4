#include "vtklfc/core/metrics/ssim.h"

#include "vtklfc/core/cpu_dispatch.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <vector>

#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim_math.h"

namespace lfc {

namespace {

constexpr int R = kSsimRadius;
constexpr int kChannels = 5;  // E[x], E[y], E[x^2], E[y^2], E[xy] of the shifted images

// The kernel is compiled for the baseline ISA and for x86-64-v3 and picked at load time
// (LFC_CPU_CLONES; about 2x faster on AVX2 machines); it is always inlined into both
// clones. LFC_IVDEP tells GCC that the row pointers of a loop do not alias, which it
// cannot prove.
#if defined(__GNUC__) && !defined(__clang__)
#define LFC_IVDEP _Pragma("GCC ivdep")
#else
#define LFC_IVDEP
#endif
#if defined(__GNUC__)
#define LFC_SSIM_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define LFC_SSIM_ALWAYS_INLINE inline
#endif

// Vertical pass first: output row y reads the 11 source rows of its window (reflected at
// the top and bottom) of both images and accumulates the five weighted moments of the
// shifted values in one sweep, so every source value is loaded once per output row and
// the squares and products are formed on the fly. The five vertically filtered rows (in
// padded buffers, reflected at the left and right) are then filtered horizontally and
// turned into the SSIM row. The working set is 11 rows of each image plus a few row
// buffers, which stays in cache for 1280-wide frames; nothing is allocated per pixel.
// Returns the sums of SSIM over the interior and over its pixels marked in footprint (w * h
// bytes; null: every pixel); fills map (w * h floats) when not null.
struct InteriorSums {
  double all = 0.0;
  double object = 0.0;
  std::int64_t object_pixels = 0;
};

template <typename T>
LFC_SSIM_ALWAYS_INLINE InteriorSums ssim_kernel(const float* a, const float* b, int w, int h,
                                                T shift, T c1, T c2, const std::uint8_t* footprint,
                                                float* map) {
  T taps[kSsimWindow];
  ssim_gaussian_taps(kSsimSigma, R, taps);
  const T t0 = taps[0], t1 = taps[1], t2 = taps[2], t3 = taps[3], t4 = taps[4], t5 = taps[5];
  const std::size_t padded = std::size_t(w) + 2 * R;
  // Five vertically filtered moment rows, each padded by R on both sides, then the five
  // horizontally filtered moments and the SSIM of the current row.
  std::vector<T> buffer(kChannels * padded + kChannels * std::size_t(w) + std::size_t(w), T(0));
  T* vert[kChannels];
  T* mom[kChannels];
  for (int c = 0; c < kChannels; ++c) {
    vert[c] = buffer.data() + c * padded;
    mom[c] = buffer.data() + kChannels * padded + c * std::size_t(w);
  }
  T* row_ssim = buffer.data() + kChannels * padded + kChannels * std::size_t(w);

  InteriorSums sums;
  for (int y = 0; y < h; ++y) {
    // Vertical window sums of x, y, x^2, y^2, xy of the shifted values.
    const float* ra[kSsimWindow];
    const float* rb[kSsimWindow];
    for (int j = 0; j < kSsimWindow; ++j) {
      const std::size_t row = std::size_t(ssim_reflect(y + j - R, h)) * std::size_t(w);
      ra[j] = a + row;
      rb[j] = b + row;
    }
    {
      T* __restrict sx = vert[0] + R;
      T* __restrict sy = vert[1] + R;
      T* __restrict sxx = vert[2] + R;
      T* __restrict syy = vert[3] + R;
      T* __restrict sxy = vert[4] + R;
      LFC_IVDEP
      for (int i = 0; i < w; ++i) {
        T ax = 0, ay = 0, axx = 0, ayy = 0, axy = 0;
        for (int j = 0; j < kSsimWindow; ++j) {
          const T t = taps[j];
          const T x = T(ra[j][i]) - shift;
          const T v = T(rb[j][i]) - shift;
          ax += t * x;
          ay += t * v;
          axx += t * (x * x);
          ayy += t * (v * v);
          axy += t * (x * v);  // x * v, not (t * x) * v: keeps ssim(a, b) == ssim(b, a)
        }
        sx[i] = ax;
        sy[i] = ay;
        sxx[i] = axx;
        syy[i] = ayy;
        sxy[i] = axy;
      }
    }
    // Reflect R values at both ends (index p of a padded row is column p - R), then the
    // horizontal window sums, using the symmetry of the taps.
    for (int c = 0; c < kChannels; ++c) {
      T* v = vert[c];
      for (int p = 0; p < R; ++p) {
        v[p] = v[R + ssim_reflect(p - R, w)];
        v[w + R + p] = v[R + ssim_reflect(w + p, w)];
      }
      const T* __restrict in = v;
      T* __restrict out = mom[c];
      for (int i = 0; i < w; ++i) {
        const T* q = in + i;
        out[i] = t5 * q[5] + t4 * (q[4] + q[6]) + t3 * (q[3] + q[7]) + t2 * (q[2] + q[8]) +
                 t1 * (q[1] + q[9]) + t0 * (q[0] + q[10]);
      }
    }
    {
      const T* __restrict mx = mom[0];
      const T* __restrict my = mom[1];
      const T* __restrict mxx = mom[2];
      const T* __restrict myy = mom[3];
      const T* __restrict mxy = mom[4];
      T* __restrict out = row_ssim;
      for (int i = 0; i < w; ++i)
        out[i] = ssim_from_moments(mx[i], my[i], mxx[i], myy[i], mxy[i], c1, c2, shift);
    }
    if (map) {
      float* out = map + std::size_t(y) * w;
      for (int i = 0; i < w; ++i) out[i] = float(row_ssim[i]);
    }
    if (y >= R && y < h - R) {
      // Interior columns, in double with four independent partial sums.
      double s4[4] = {0.0, 0.0, 0.0, 0.0};
      int i = R;
      for (; i + 4 <= w - R; i += 4)
        for (int k = 0; k < 4; ++k) s4[k] += double(row_ssim[i + k]);
      for (; i < w - R; ++i) s4[0] += double(row_ssim[i]);
      sums.all += (s4[0] + s4[1]) + (s4[2] + s4[3]);
      if (footprint) {
        // The same partial sums with the unmarked pixels as exact zeros, so that a full
        // footprint gives exactly the frame sum.
        const std::uint8_t* fp = footprint + std::size_t(y) * w;
        double o4[4] = {0.0, 0.0, 0.0, 0.0};
        std::int64_t count = 0;
        i = R;
        for (; i + 4 <= w - R; i += 4)
          for (int k = 0; k < 4; ++k) {
            const bool in = fp[i + k] != 0;
            o4[k] += in ? double(row_ssim[i + k]) : 0.0;
            count += in;
          }
        for (; i < w - R; ++i) {
          const bool in = fp[i] != 0;
          o4[0] += in ? double(row_ssim[i]) : 0.0;
          count += in;
        }
        sums.object += (o4[0] + o4[1]) + (o4[2] + o4[3]);
        sums.object_pixels += count;
      }
    }
  }
  if (!footprint) {
    sums.object = sums.all;
    sums.object_pixels = std::int64_t(w - 2 * R) * std::int64_t(h - 2 * R);
  }
  return sums;
}

LFC_CPU_CLONES InteriorSums ssim_kernel_double(const float* a, const float* b, int w, int h,
                                               double shift, double c1, double c2,
                                               const std::uint8_t* footprint, float* map) {
  return ssim_kernel<double>(a, b, w, h, shift, c1, c2, footprint, map);
}

LFC_CPU_CLONES InteriorSums ssim_kernel_float(const float* a, const float* b, int w, int h,
                                              float shift, float c1, float c2,
                                              const std::uint8_t* footprint, float* map) {
  return ssim_kernel<float>(a, b, w, h, shift, c1, c2, footprint, map);
}

// One dimension of the square dilation: out[i] = 1 when in[j] != 0 for some j with
// |i - j| <= R (clipped to [0, n)), for n values `stride` apart. A running count of the
// marked values in the window, so the cost does not depend on R.
void dilate_line(const std::uint8_t* in, std::uint8_t* out, int n, std::size_t stride) {
  int count = 0;
  for (int j = 0; j < std::min(R, n); ++j) count += in[j * stride] != 0;
  for (int i = 0; i < n; ++i) {
    if (i + R < n) count += in[(i + R) * stride] != 0;
    if (i - R - 1 >= 0) count -= in[(i - R - 1) * stride] != 0;
    out[i * stride] = count > 0 ? 1 : 0;
  }
}

// Sum in double with eight independent partial sums (one chain would be latency-bound).
double sum_pixels(const ImageF& img) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const float* p = img.pixels.data();
  const std::size_t n = img.pixels.size();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) s[k] += double(p[i + k]);
  for (; i < n; ++i) s[0] += double(p[i]);
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

}  // namespace

void check_ssim_inputs(const char* who, int wa, int ha, int wb, int hb,
                       const SsimOptions& options) {
  const std::string name(who);
  if (wa != wb || ha != hb)
    throw Error(name + " of images of different sizes: " + size_text(wa, ha) + " and " +
                size_text(wb, hb));
  if (wa < kSsimWindow || ha < kSsimWindow)
    throw Error(name + " needs images of at least " + size_text(kSsimWindow, kSsimWindow) +
                " pixels, got " + size_text(wa, ha));
  if (!(options.data_range > 0.0) || !std::isfinite(options.data_range))
    throw Error(name + ": the data range must be positive and finite, got " +
                std::to_string(options.data_range));
  if (!(options.k1 > 0.0) || !(options.k2 > 0.0) || !std::isfinite(options.k1) ||
      !std::isfinite(options.k2))
    throw Error(name + ": the constants K1, K2 must be positive and finite");
}

namespace {

SsimResult ssim_impl(const ImageF& a, const ImageF& b, const std::uint8_t* footprint,
                     const SsimOptions& options) {
  check_ssim_inputs("SSIM", a.width, a.height, b.width, b.height, options);
  LFC_CHECK(a.pixels.size() == std::size_t(a.width) * a.height &&
            b.pixels.size() == a.pixels.size());

  // The common mean of both images: subtracting it keeps the squares small, so that the
  // float window sums lose little to E[x^2] - E[x]^2. The sum also detects NaN and inf.
  // Summed separately so that ssim(a, b) and ssim(b, a) use the same shift exactly.
  const double sum_a = sum_pixels(a), sum_b = sum_pixels(b);
  if (!std::isfinite(sum_a) || !std::isfinite(sum_b))
    throw Error("SSIM of images with non-finite pixel values");
  const double shift = (sum_a + sum_b) / (2.0 * double(a.pixels.size()));

  const SsimConstants c = ssim_constants(options.data_range, options.k1, options.k2);
  SsimResult result;
  float* map = nullptr;
  if (options.full_map) {
    result.map = ImageF(a.width, a.height);
    map = result.map.pixels.data();
  }
  const InteriorSums sums =
      options.single_precision
          ? ssim_kernel_float(a.pixels.data(), b.pixels.data(), a.width, a.height, float(shift),
                              float(c.c1), float(c.c2), footprint, map)
          : ssim_kernel_double(a.pixels.data(), b.pixels.data(), a.width, a.height, shift, c.c1,
                               c.c2, footprint, map);
  result.interior_pixels = std::int64_t(a.width - 2 * R) * std::int64_t(a.height - 2 * R);
  result.mean = sums.all / double(result.interior_pixels);
  result.object_pixels = sums.object_pixels;
  result.object_mean =
      sums.object_pixels > 0 ? sums.object / double(sums.object_pixels) : result.mean;
  if (!std::isfinite(result.mean) || !std::isfinite(result.object_mean))
    throw Error("SSIM is not finite (pixel values too large for the data range?)");
  return result;
}

}  // namespace

SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options) {
  return ssim_impl(a, b, nullptr, options);
}

SsimResult ssim(const ImageF& a, const ImageF& b, const ImageGray8& footprint,
                const SsimOptions& options) {
  if (footprint.width != a.width || footprint.height != a.height)
    throw Error("SSIM footprint is " + std::to_string(footprint.width) + "x" +
                std::to_string(footprint.height) + ", the images " + size_text(a.width, a.height));
  LFC_CHECK(footprint.pixels.size() == std::size_t(a.width) * a.height);
  return ssim_impl(a, b, footprint.pixels.data(), options);
}

ImageGray8 ssim_object_footprint(const ImageGray8& object) {
  LFC_CHECK(object.pixels.size() == std::size_t(object.width) * object.height);
  ImageGray8 rows(object.width, object.height), out(object.width, object.height);
  for (int y = 0; y < object.height; ++y)
    dilate_line(object.pixels.data() + std::size_t(y) * object.width,
                rows.pixels.data() + std::size_t(y) * object.width, object.width, 1);
  for (int x = 0; x < object.width; ++x)
    dilate_line(rows.pixels.data() + x, out.pixels.data() + x, object.height,
                std::size_t(object.width));
  return out;
}

ImageGray8 ssim_object_footprint(const ImageRGBA8& a, const ImageRGBA8& b) {
  if (a.width != b.width || a.height != b.height)
    throw Error("SSIM footprint of images of different sizes: " + std::to_string(a.width) + "x" +
                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                std::to_string(b.height));
  ImageGray8 object(a.width, a.height);
  for (std::size_t i = 0; i < object.pixels.size(); ++i)
    object.pixels[i] = (a.pixels[4 * i + 3] | b.pixels[4 * i + 3]) != 0;
  return ssim_object_footprint(object);
}

ImageGray8 ssim_object_footprint_over(const ImageRGBA8& a, const ImageRGBA8& b,
                                      const glm::vec3& background) {
  if (a.width != b.width || a.height != b.height)
    throw Error("SSIM footprint of images of different sizes: " + std::to_string(a.width) + "x" +
                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                std::to_string(b.height));
  // More than one 8-bit step from the background: a transparent pixel composited and
  // rounded either way (76.5 -> 76 or 77) stays background.
  double bg[3];
  for (int c = 0; c < 3; ++c) bg[c] = 255.0 * std::clamp(double(background[c]), 0.0, 1.0);
  ImageGray8 object(a.width, a.height);
  for (std::size_t i = 0; i < object.pixels.size(); ++i) {
    const std::uint8_t* pa = &a.pixels[4 * i];
    const std::uint8_t* pb = &b.pixels[4 * i];
    bool differs = false;
    for (int c = 0; c < 3; ++c)
      differs = differs || std::abs(pa[c] - bg[c]) > 1.0 || std::abs(pb[c] - bg[c]) > 1.0;
    object.pixels[i] = differs;
  }
  return ssim_object_footprint(object);
}

ImageF luminance(const ImageRGBA8& premultiplied, const glm::vec3& background) {
  ImageF out(premultiplied.width, premultiplied.height);
  const float br = background.r * 255.f, bg = background.g * 255.f, bb = background.b * 255.f;
  const std::uint8_t* in = premultiplied.pixels.data();
  const std::size_t n = out.pixels.size();
  for (std::size_t i = 0; i < n; ++i) out.pixels[i] = composite_luma(in + 4 * i, br, bg, bb);
  return out;
}

ImageF luminance(const ImageRGBAF& premultiplied, const glm::vec3& background) {
  ImageF out(premultiplied.width, premultiplied.height);
  const float* in = premultiplied.pixels.data();
  const std::size_t n = out.pixels.size();
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = in + 4 * i;
    const float t = 1.f - p[3];
    out.pixels[i] =
        255.f * (kLumaR * (p[0] + t * background.r) + kLumaG * (p[1] + t * background.g) +
                 kLumaB * (p[2] + t * background.b));
  }
  return out;
}

SsimResult ssim(const ImageRGBA8& a, const ImageRGBA8& b, const glm::vec3& background,
                const SsimOptions& options) {
  if (a.width != b.width || a.height != b.height)
    throw Error("SSIM of images of different sizes: " + std::to_string(a.width) + "x" +
                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                std::to_string(b.height));
  return ssim(luminance(a, background), luminance(b, background), ssim_object_footprint(a, b),
              options);
}

std::string ssim_variant(const SsimOptions& options, const glm::vec3& background) {
  std::ostringstream out;
  out << "SSIM (Wang et al. 2004): " << kSsimWindow << "x" << kSsimWindow
      << " Gaussian window, sigma " << kSsimSigma << ", K1 " << options.k1 << ", K2 " << options.k2
      << ", population covariance, reflected edges, mean over the interior (" << R
      << " px border excluded); Rec. 601 luma of RGB composited over background (" << background.r
      << ", " << background.g << ", " << background.b << "); data range " << options.data_range
      << "; as skimage structural_similarity(gaussian_weights=True, sigma=1.5, "
         "use_sample_covariance=False); object SSIM: the mean over the interior pixels whose "
      << kSsimWindow << "x" << kSsimWindow
      << " window holds a pixel with alpha > 0 in either image";
  return out.str();
}

ImageGray8 ssim_map_to_gray(const ImageF& map) {
  ImageGray8 out(map.width, map.height);
  for (std::size_t i = 0; i < map.pixels.size(); ++i) {
    const float v = map.pixels[i];
    const float c = std::isfinite(v) ? (v < 0.f ? 0.f : (v > 1.f ? 1.f : v)) : 0.f;
    out.pixels[i] = std::uint8_t(std::lround(c * 255.f));
  }
  return out;
}

}  // namespace lfc
