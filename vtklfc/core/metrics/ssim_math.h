// Per-pixel pieces of SSIM (Wang et al. 2004) shared by the CPU reference (ssim.cpp) and
// the CUDA kernels: the Gaussian window taps, the reflecting edge rule, the SSIM formula
// for one pixel from its five windowed moments, and the luma of a premultiplied RGBA8
// pixel composited over a background. Header-only, no STL, no exceptions; depends only on
// host_device.h and <cmath>/<cstdint>.
#pragma once

#include <cmath>
#include <cstdint>

#include "vtklfc/core/host_device.h"

namespace lfc {

/// The SSIM variant of DESIGN.md: 11 x 11 Gaussian window of sigma 1.5 (scipy's
/// truncate = 3.5 gives radius int(3.5 * 1.5 + 0.5) = 5), K1 = 0.01, K2 = 0.03.
constexpr int kSsimRadius = 5;
constexpr int kSsimWindow = 2 * kSsimRadius + 1;
constexpr double kSsimSigma = 1.5;
constexpr double kSsimK1 = 0.01;
constexpr double kSsimK2 = 0.03;

/// Rec. 601 luma weights, applied to the 8-bit (gamma-encoded) composited RGB values, as
/// MATLAB's rgb2gray and Wang's reference code do.
constexpr float kLumaR = 0.299f;
constexpr float kLumaG = 0.587f;
constexpr float kLumaB = 0.114f;

/// Fills taps[0 .. 2 * radius] with the normalized Gaussian exp(-x^2 / (2 sigma^2)),
/// x = -radius .. radius, as scipy.ndimage's gaussian_filter1d builds it (computed in
/// double, then rounded once to T).
template <typename T>
LFC_HOST_DEVICE inline void ssim_gaussian_taps(double sigma, int radius, T* taps) {
  double sum = 0.0;
  for (int i = -radius; i <= radius; ++i)
    sum += exp(-0.5 * double(i) * double(i) / (sigma * sigma));
  for (int i = -radius; i <= radius; ++i)
    taps[i + radius] = T(exp(-0.5 * double(i) * double(i) / (sigma * sigma)) / sum);
}

/// Index i mapped into [0, n) by half-sample symmetric reflection (scipy mode 'reflect':
/// ... c b a | a b c ... | x y z | z y x ...). Any i and any n >= 1.
LFC_HOST_DEVICE inline int ssim_reflect(int i, int n) {
  const int period = 2 * n;
  int m = i % period;
  if (m < 0) m += period;
  return m < n ? m : period - 1 - m;
}

/// The stabilising constants C1 = (K1 L)^2 and C2 = (K2 L)^2 for data range L.
struct SsimConstants {
  double c1 = 0.0;
  double c2 = 0.0;
};
LFC_HOST_DEVICE inline SsimConstants ssim_constants(double data_range, double k1 = kSsimK1,
                                                    double k2 = kSsimK2) {
  SsimConstants c;
  c.c1 = (k1 * data_range) * (k1 * data_range);
  c.c2 = (k2 * data_range) * (k2 * data_range);
  return c;
}

/// SSIM of one pixel from its windowed moments: means mx, my, raw second moments mxx,
/// myy (E[x^2], E[y^2]) and mxy (E[xy]); population (co)variances. The moments may be of
/// images shifted by a common constant `shift` (mx, my are then E[x] - shift, ...): the
/// (co)variances do not change and the means get the shift added back, which keeps
/// E[x^2] - E[x]^2 accurate in float.
/// The denominators are written as numerator + a square that is exactly zero for equal
/// inputs (ux^2 + uy^2 = 2 ux uy + (ux - uy)^2, vx + vy = 2 vxy + (vx + vy - 2 vxy)), so
/// identical images give exactly 1 whether or not the compiler contracts into FMAs.
template <typename T>
LFC_HOST_DEVICE inline T ssim_from_moments(T mx, T my, T mxx, T myy, T mxy, T c1, T c2,
                                           T shift = T(0)) {
  const T vx = mxx - mx * mx;
  const T vy = myy - my * my;
  const T vxy = mxy - mx * my;
  const T ux = mx + shift;
  const T uy = my + shift;
  const T du = ux - uy;
  const T num_l = T(2) * ux * uy + c1;
  const T num_c = T(2) * vxy + c2;
  const T den_l = num_l + du * du;
  const T den_c = num_c + ((vx + vy) - T(2) * vxy);
  return (num_l * num_c) / (den_l * den_c);
}

/// Rec. 601 luma of a premultiplied RGBA8 pixel composited over background (bg_r, bg_g,
/// bg_b) given in 0..255: colour = premultiplied + (1 - alpha) * background. The result is
/// in 0..255 for valid premultiplied input (colour <= alpha) and is not rounded.
LFC_HOST_DEVICE inline float composite_luma(const std::uint8_t* rgba, float bg_r, float bg_g,
                                            float bg_b) {
  const float t = float(255 - int(rgba[3])) * (1.0f / 255.0f);
  const float r = float(rgba[0]) + t * bg_r;
  const float g = float(rgba[1]) + t * bg_g;
  const float b = float(rgba[2]) + t * bg_b;
  return kLumaR * r + kLumaG * g + kLumaB * b;
}

}  // namespace lfc
