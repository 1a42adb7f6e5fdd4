// Structural similarity (Wang et al. 2004) of two luminance images, the variant of
// DESIGN.md §3: 11 x 11 Gaussian window (sigma 1.5), K1 = 0.01, K2 = 0.03, population
// covariance, edges by half-sample reflection, mean over the interior that lies at least
// 5 pixels from every border. It agrees with scikit-image's
// structural_similarity(gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
// data_range=...) to better than 1e-4 (tests/io/ssim_skimage_test.cpp). Luminance is
// Rec. 601 luma of the premultiplied RGBA composited over the viewer's background.
// The per-pixel maths lives in ssim_math.h for the CUDA kernels.
#pragma once

#include <string>

#include <glm/vec3.hpp>

#include "vtklfc/core/image.h"

namespace lfc {

struct SsimOptions {
  /// Distance between the smallest and largest possible value (255 for 8-bit luminance).
  double data_range = 255.0;
  double k1 = 0.01;
  double k2 = 0.03;
  /// Also return the SSIM map of every pixel (borders included, as skimage's full=True).
  bool full_map = false;
  /// Accumulate the window sums in float instead of double: about twice as fast. The
  /// images are shifted by their common mean first, but E[x^2] - E[x]^2 still loses
  /// ~1e-7 of (local mean - shift)^2: up to a few 1e-4 of SSIM per pixel in flat regions
  /// far from the mean (a bright object on black), ~1e-5 on the mean; typically ~1e-6.
  /// Double (the default) agrees with skimage to ~1e-7.
  bool single_precision = false;
};

struct SsimResult {
  double mean = 0.0;  ///< mean SSIM over the interior (1 for identical images)
  ImageF map;         ///< per-pixel SSIM when SsimOptions::full_map, else empty
};

/// The checks every SSIM implementation (this one, cuda::SsimKernel) makes before it
/// reads a pixel: both images w x h alike, at least 11 x 11 pixels, a positive finite data
/// range and constants. Throws lfc::Error naming `who` and the problem.
void check_ssim_inputs(const char* who, int wa, int ha, int wb, int hb, const SsimOptions& options);

/// SSIM of two luminance images of the same size, at least 11 x 11 pixels. Throws
/// lfc::Error on a size mismatch, too small images, non-finite pixels or a data range
/// that is not positive.
SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options = {});

/// Rec. 601 luma (0..255) of a premultiplied RGBA8 image composited over `background`
/// (RGB in 0..1, as VTK's renderer background).
ImageF luminance(const ImageRGBA8& premultiplied, const glm::vec3& background);
/// As above for premultiplied float RGBA in 0..1; the luma is scaled to 0..255 so that
/// the default data range applies to both.
ImageF luminance(const ImageRGBAF& premultiplied, const glm::vec3& background);

/// SSIM of two premultiplied RGBA8 frames, each composited over `background`.
SsimResult ssim(const ImageRGBA8& a, const ImageRGBA8& b, const glm::vec3& background,
                const SsimOptions& options = {});

/// One line naming the variant, for reports: window, sigma, constants, covariance,
/// luminance, background and data range.
std::string ssim_variant(const SsimOptions& options, const glm::vec3& background);

/// An SSIM map (values in [-1, 1]) as an 8-bit grey image: 0 for SSIM <= 0, 255 for 1.
ImageGray8 ssim_map_to_gray(const ImageF& map);

}  // namespace lfc
