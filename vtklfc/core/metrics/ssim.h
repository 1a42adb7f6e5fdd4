// Structural similarity (Wang et al. 2004) of two luminance images, the variant of
// DESIGN.md §3: 11 x 11 Gaussian window (sigma 1.5), K1 = 0.01, K2 = 0.03, population
// covariance, edges by half-sample reflection, mean over the interior that lies at least
// 5 pixels from every border. It agrees with scikit-image's
// structural_similarity(gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
// data_range=...) to better than 1e-4 (tests/io/ssim_skimage_test.cpp). Luminance is
// Rec. 601 luma of the premultiplied RGBA composited over the viewer's background.
// Beside the frame mean, the mean over the object's footprint (DESIGN.md §3): a small
// object on a transparent background compresses the frame mean towards 1 (golgi fills
// 2.4 % of a default frame), so reports give both. The per-pixel maths lives in
// ssim_math.h for the CUDA kernels.
#pragma once

#include <cstdint>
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
  /// Mean SSIM over the object's footprint: the interior pixels marked in the footprint
  /// (ssim_object_footprint: the 11 x 11 window holds a pixel with alpha > 0 in either
  /// image). Equals `mean` when every interior pixel is marked, and also when none is
  /// (object_pixels == 0: no object in either image, nothing else to score).
  double object_mean = 0.0;
  /// Interior pixels in the footprint (the object mean's denominator).
  std::int64_t object_pixels = 0;
  /// Interior pixels of the frame (the frame mean's denominator).
  std::int64_t interior_pixels = 0;
  ImageF map;  ///< per-pixel SSIM when SsimOptions::full_map, else empty
};

/// The checks every SSIM implementation (this one, cuda::SsimKernel) makes before it
/// reads a pixel: both images w x h alike, at least 11 x 11 pixels, a positive finite data
/// range and constants. Throws lfc::Error naming `who` and the problem.
void check_ssim_inputs(const char* who, int wa, int ha, int wb, int hb, const SsimOptions& options);

/// SSIM of two luminance images of the same size, at least 11 x 11 pixels. Luminance has
/// no alpha, so every pixel is object: object_mean == mean. Throws lfc::Error on a size
/// mismatch, too small images, non-finite pixels or a data range that is not positive.
SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options = {});
/// As above, with the object mean over the pixels where `footprint` (same size) is
/// non-zero; throws lfc::Error when its size differs.
SsimResult ssim(const ImageF& a, const ImageF& b, const ImageGray8& footprint,
                const SsimOptions& options = {});

/// The object's footprint of two premultiplied RGBA8 frames of the same size: 1 where the
/// pixel's 11 x 11 SSIM window (clipped to the image) holds a pixel with alpha > 0 in
/// either frame, i.e. the object dilated by the window radius, else 0. Every pixel whose
/// SSIM sees the object is in it, and no pixel whose window is pure background.
ImageGray8 ssim_object_footprint(const ImageRGBA8& a, const ImageRGBA8& b);
/// The same dilation of a given object mask (non-zero = object).
ImageGray8 ssim_object_footprint(const ImageGray8& object);
/// For frames already composited over `background` (RGB in 0..1; opaque PNGs such as
/// lfcvr writes): the object is where either frame's RGB differs from the background by
/// more than one 8-bit step in some channel (a transparent pixel stays background however
/// the compositing rounded it), dilated as above. It misses object pixels within one step
/// of the background colour (faint ones over black).
ImageGray8 ssim_object_footprint_over(const ImageRGBA8& a, const ImageRGBA8& b,
                                      const glm::vec3& background);

/// Rec. 601 luma (0..255) of a premultiplied RGBA8 image composited over `background`
/// (RGB in 0..1, as VTK's renderer background).
ImageF luminance(const ImageRGBA8& premultiplied, const glm::vec3& background);
/// As above for premultiplied float RGBA in 0..1; the luma is scaled to 0..255 so that
/// the default data range applies to both.
ImageF luminance(const ImageRGBAF& premultiplied, const glm::vec3& background);

/// SSIM of two premultiplied RGBA8 frames, each composited over `background`; the object
/// mean is over ssim_object_footprint(a, b).
SsimResult ssim(const ImageRGBA8& a, const ImageRGBA8& b, const glm::vec3& background,
                const SsimOptions& options = {});

/// One line naming the variant, for reports: window, sigma, constants, covariance,
/// luminance, background, data range and the object footprint.
std::string ssim_variant(const SsimOptions& options, const glm::vec3& background);

/// An SSIM map (values in [-1, 1]) as an 8-bit grey image: 0 for SSIM <= 0, 255 for 1.
ImageGray8 ssim_map_to_gray(const ImageF& map);

}  // namespace lfc
