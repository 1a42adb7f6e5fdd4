// Depth layers of a light field (README "Depth-aware sampling", issue 14): for each camera
// a low-resolution image of the depth at which its texels' rays accumulate their colour,
// always resident beside the fallback light field (like it, complete and small: 16 bits per
// depth texel at `factor` full-resolution texels per axis). Ray sampling reads a
// candidate's depth where the pixel's ray meets that camera's image and samples the colour
// where the ray meets the camera's depth surface instead of the focal plane; page testing
// bounds where that can be with the camera's depth range (LFCamera::depth_near/far).
//
// Depth is the camera's own depth dot(x - u_k, n_k) (LFCamera::depth), quantized linearly
// over [z0, z0 + 65535 zscale]. Texels whose rays meet nothing hold a depth filled in from
// their neighbours (or the volume centre's), so a lookup never needs a "no depth" case.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/lf_camera.h"

namespace lfc {

struct DepthImageInfo {
  std::uint64_t offset = 0;  ///< index of texel (0, 0) in DepthView::texels
  std::uint32_t width = 0;   ///< ceil(W_k / factor), 0: camera k has no depth image
  std::uint32_t height = 0;  ///< ceil(H_k / factor)
  float z0 = 0.f;            ///< depth of code 0
  float zscale = 0.f;        ///< depth per code step
};

/// Read-only view for per-pixel code; texels == nullptr: no depth (focal-plane sampling).
struct DepthView {
  const std::uint16_t* texels = nullptr;
  const DepthImageInfo* images = nullptr;
  std::uint32_t factor = 1;  ///< full-resolution texels per depth texel, per axis
  float inv_factor = 1.f;
  /// Planes per image (DepthField::planes): 1, or 3 with the quartile planes.
  std::uint32_t planes = 1;

  LFC_HOST_DEVICE bool available(std::uint32_t k) const {
    return texels != nullptr && images[k].width != 0u;
  }

  /// Camera k's depth (of plane `plane`) at continuous full-resolution image coordinates
  /// (ix, iy): bilinear over the depth texels, whose centres sit at (i + 0.5) factor;
  /// clamped at the edges.
  LFC_HOST_DEVICE float depth(std::uint32_t k, float ix, float iy, std::uint32_t plane = 0) const {
    const DepthImageInfo& im = images[k];
    const float gx = ix * inv_factor - 0.5f, gy = iy * inv_factor - 0.5f;
    const float flx = floorf(gx), fly = floorf(gy);
    const float fx = gx - flx, fy = gy - fly;
    const int wm = int(im.width) - 1, hm = int(im.height) - 1;
    // Clamped before the conversion (far-off coordinates must not overflow int; NaN
    // goes to the edge, -1).
    const float cx = flx >= -1.f ? (flx <= float(wm) ? flx : float(wm)) : -1.f;
    const float cy = fly >= -1.f ? (fly <= float(hm) ? fly : float(hm)) : -1.f;
    const int x = int(cx), y = int(cy);
    const int x0 = x < 0 ? 0 : x, x1 = x + 1 > wm ? wm : x + 1;
    const int y0 = y < 0 ? 0 : y, y1 = y + 1 > hm ? hm : y + 1;
    const std::uint16_t* t =
        texels + im.offset + std::uint64_t(plane) * (std::uint64_t(im.width) * im.height);
    const float a = float(t[std::uint32_t(y0) * im.width + std::uint32_t(x0)]);
    const float b = float(t[std::uint32_t(y0) * im.width + std::uint32_t(x1)]);
    const float c = float(t[std::uint32_t(y1) * im.width + std::uint32_t(x0)]);
    const float d = float(t[std::uint32_t(y1) * im.width + std::uint32_t(x1)]);
    const float top = a + fx * (b - a), bottom = c + fx * (d - c);
    return im.z0 + im.zscale * (top + fy * (bottom - top));
  }
};

/// How a texel's depth is estimated from the samples along its ray.
enum class DepthEstimate : std::uint8_t {
  MeanDepth,     ///< opacity-weighted mean depth (the sample weights of compositing)
  HalfOpacity,   ///< where the accumulated weight passes half of the ray's total
};
/// "half-opacity", "mean".
const char* to_string(DepthEstimate e);
/// Inverse of to_string; throws lfc::Error naming the accepted values.
DepthEstimate parse_depth_estimate(const std::string& name);

class LightField;

/// Host owner of the depth images of a light field's cameras, allocated once for the
/// light field (image k: ceil(W_k / factor) x ceil(H_k / factor)) and filled per camera.
class DepthField {
 public:
  DepthField() = default;
  /// planes: 1 (the estimate), or kPlanesWithQuartiles: plane 0 the estimate, planes 1 and
  /// 2 the depths where a quarter and three quarters of the ray's opacity have accumulated
  /// (ray sampling's spread with one sample per pixel: how much a sample depends on where in
  /// a translucent extent it lands). Throws lfc::Error for factor 0 or other plane counts.
  DepthField(const LightField& lf, std::uint32_t factor, std::uint32_t planes = 1);
  static constexpr std::uint32_t kPlanesWithQuartiles = 3;

  std::uint32_t camera_count() const { return std::uint32_t(images_.size()); }
  std::uint32_t factor() const { return factor_; }
  std::uint32_t planes() const { return planes_; }
  bool empty() const { return images_.empty(); }
  std::uint32_t width(std::uint32_t k) const { return sizes_[2 * k]; }
  std::uint32_t height(std::uint32_t k) const { return sizes_[2 * k + 1]; }
  /// Bytes of the depth images and their records (what a device copy holds).
  std::uint64_t bytes() const {
    return texels_.size() * 2u + images_.size() * sizeof(DepthImageInfo);
  }

  /// Stores camera k's depth image (planes() planes of width(k) x height(k) floats,
  /// row-major, finite), quantized over its own range. Replaces an earlier image of k.
  void set_image(std::uint32_t k, const float* depth);
  bool has_image(std::uint32_t k) const { return images_[k].width != 0u; }
  bool complete() const { return filled_ == images_.size(); }
  const DepthImageInfo& image(std::uint32_t k) const { return images_[k]; }
  /// Codes of camera k's image (all its planes).
  std::size_t image_codes(std::uint32_t k) const {
    return std::size_t(planes_) * width(k) * height(k);
  }
  /// Smallest and largest depth camera k's image can return (its quantized extremes).
  void range(std::uint32_t k, float& near, float& far) const {
    near = near_[k];
    far = far_[k];
  }
  const std::vector<std::uint16_t>& texels() const { return texels_; }
  /// Stores camera k's image as quantized codes (planes() x width(k) x height(k)) with their
  /// dequantization, as image(k) and texels() give them (a store read back).
  void set_codes(std::uint32_t k, float z0, float zscale, const std::uint16_t* codes);

  DepthView view() const;

 private:
  void update_range(std::uint32_t k);
  std::uint32_t factor_ = 1;
  std::uint32_t planes_ = 1;
  std::vector<DepthImageInfo> images_;
  std::vector<std::uint32_t> sizes_;
  std::vector<std::uint16_t> texels_;
  std::vector<float> near_, far_;
  std::size_t filled_ = 0;
};

}  // namespace lfc
