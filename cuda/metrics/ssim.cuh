// Fused SSIM kernel (mirrors core/metrics/ssim.h): the DESIGN.md variant (11 x 11 Gaussian,
// sigma 1.5, K1 0.01, K2 0.03, population covariance, reflected edges, mean over the
// interior 5 px from every border), with the per-pixel pieces of core/metrics/ssim_math.h.
// One pass per 32 x 32 tile: both images' luminance (optionally composited from
// premultiplied RGBA8 over a background, in the kernel) and a 5-pixel halo are loaded into
// shared memory once, the horizontal Gaussian of the five moments E[x], E[y], E[x^2],
// E[y^2], E[xy] is formed in shared memory, the vertical one in registers, and each block
// writes its interior sum; a second one-block kernel adds the block sums in a fixed order,
// so the result does not depend on scheduling. Moments are accumulated in float of the
// values shifted by the tile's mean (the variances are shift-invariant, and the small
// magnitudes keep E[x^2] - E[x]^2 accurate). Beside the frame mean each block sums the
// SSIM over the object's footprint (core's ssim_object_footprint: alpha > 0 in either
// image, dilated over the 11 x 11 window, which the RGBA8 kernel forms from the tile's
// alpha in shared memory) and counts its pixels.
#pragma once

#include <cstdint>

#include <glm/vec3.hpp>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/image.h"
#include "vtklfc/core/metrics/ssim.h"

namespace lfc::cuda {

/// Reusable SSIM launcher: holds the per-block sums and the pinned result, so that
/// repeated frames allocate nothing. One instance per stream.
class SsimKernel {
 public:
  SsimKernel() = default;

  /// Enqueues SSIM of two device luminance images (w x h floats) on `stream`; d_map (w * h
  /// floats, may be null) receives the per-pixel SSIM; d_footprint (w * h bytes, may be
  /// null: every pixel is object) marks the object's footprint, already dilated. Throws
  /// lfc::Error on bad sizes or options. The result is read with result() or scores().
  void run_luma(const float* d_a, const float* d_b, int w, int h, const SsimOptions& options,
                cudaStream_t stream, float* d_map = nullptr,
                const std::uint8_t* d_footprint = nullptr);
  /// As run_luma for premultiplied RGBA8 device images composited over `background` (RGB
  /// in 0..1), exactly as lfc::luminance does on the host; the object footprint is
  /// lfc::ssim_object_footprint of the two images.
  void run_rgba8(const std::uint8_t* d_a, const std::uint8_t* d_b, int w, int h,
                 const glm::vec3& background, const SsimOptions& options, cudaStream_t stream,
                 float* d_map = nullptr);
  /// Waits for the last run and returns its mean SSIM over the interior.
  double result();
  /// Waits for the last run and returns the frame and object means and pixel counts (no
  /// map: that is in the caller's d_map).
  SsimResult scores();

  /// Blocks of the last launch (for benchmarks: bytes and work per block).
  int last_block_count() const { return blocks_; }

 private:
  /// Interior sum, object sum, object pixel count.
  static constexpr int kTotals = 3;

  void prepare(int w, int h, const SsimOptions& options);
  /// Enqueues the totals of the block sums and their copy to the host.
  void finish(cudaStream_t stream);

  DeviceBuffer<double> d_block_sums_;  ///< kTotals rows of one value per block
  DeviceBuffer<double> d_totals_;
  PinnedBuffer<double> h_totals_;
  Event done_;
  int blocks_ = 0;
  int width_ = 0, height_ = 0;
  bool pending_ = false;
};

/// Host convenience: uploads two premultiplied RGBA8 frames and returns their SSIM
/// (fills result.map when options.full_map). Synchronous; for tests and reports.
SsimResult ssim(const ImageRGBA8& a, const ImageRGBA8& b, const glm::vec3& background,
                const SsimOptions& options = {});
/// Host convenience for luminance images (every pixel is object).
SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options = {});
/// Host convenience for luminance images with an object footprint (as lfc::ssim).
SsimResult ssim(const ImageF& a, const ImageF& b, const ImageGray8& footprint,
                const SsimOptions& options = {});

}  // namespace lfc::cuda
