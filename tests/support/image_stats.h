// Measurements on rendered images for the rendering tests: coverage, alpha centroid,
// silhouette extents and simple full-reference comparisons (RMSE, correlation) on the
// luminance of premultiplied RGBA. Header-only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <glm/vec2.hpp>

#include "vtklfc/core/image.h"

namespace lfc::testing {

inline double luminance(const std::uint8_t* p) {
  return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

/// Number of pixels with alpha > threshold.
inline int count_alpha_above(const ImageRGBA8& img, int threshold) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += img.at(x, y)[3] > threshold;
  return n;
}

inline int max_alpha(const ImageRGBA8& img) {
  int m = 0;
  for (std::size_t i = 3; i < img.pixels.size(); i += 4) m = std::max<int>(m, img.pixels[i]);
  return m;
}

/// Alpha-weighted centroid of pixel centres (x + 0.5, y + 0.5); (-1, -1) if all clear.
inline glm::dvec2 alpha_centroid(const ImageRGBA8& img) {
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const double a = img.at(x, y)[3];
      sw += a;
      sx += a * (x + 0.5);
      sy += a * (y + 0.5);
    }
  if (sw <= 0) return {-1, -1};
  return {sx / sw, sy / sw};
}

/// Extent of the silhouette (pixels with alpha >= threshold): columns and rows spanned.
struct Extent {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  ///< inclusive
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};
inline Extent silhouette(const ImageRGBA8& img, int threshold) {
  Extent e{img.width, img.height, -1, -1};
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, y)[3] >= threshold) {
        e.x0 = std::min(e.x0, x);
        e.x1 = std::max(e.x1, x);
        e.y0 = std::min(e.y0, y);
        e.y1 = std::max(e.y1, y);
      }
  return e;
}

/// RMSE over all four channels, in 8-bit levels.
inline double rmse(const ImageRGBA8& a, const ImageRGBA8& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const double d = double(a.pixels[i]) - double(b.pixels[i]);
    s += d * d;
  }
  return std::sqrt(s / double(a.pixels.size()));
}

/// Pearson correlation of the luminances (1 for identical structure).
inline double luminance_correlation(const ImageRGBA8& a, const ImageRGBA8& b) {
  const std::size_t n = std::size_t(a.width) * a.height;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += luminance(&a.pixels[4 * i]);
    mb += luminance(&b.pixels[4 * i]);
  }
  ma /= double(n);
  mb /= double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double da = luminance(&a.pixels[4 * i]) - ma, db = luminance(&b.pixels[4 * i]) - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  return (saa > 0 && sbb > 0) ? sab / std::sqrt(saa * sbb) : 0.0;
}

/// Largest per-channel excess of colour over alpha (0 for valid premultiplied RGBA).
inline int premultiplied_violation(const ImageRGBA8& img) {
  int worst = 0;
  for (std::size_t i = 0; i < img.pixels.size(); i += 4)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, int(img.pixels[i + c]) - int(img.pixels[i + 3]));
  return worst;
}

}  // namespace lfc::testing
