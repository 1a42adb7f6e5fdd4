// The fallback light field as per-pixel code sees it: one dense low-resolution image per
// camera (same cameras, texel * factor), always complete and resident. Ray sampling reads
// it wherever a full-resolution page is not resident. Beside it lie the cameras' depth
// layers (depth_field.h), as complete and resident.
#pragma once

#include <cstdint>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/depth_field.h"

namespace lfc {

struct FallbackImageInfo {
  std::uint64_t offset = 0;  ///< byte offset of texel (0, 0) in FallbackView::texels
  std::uint32_t width = 0;   ///< ceil(W_k / factor)
  std::uint32_t height = 0;  ///< ceil(H_k / factor)
};

/// Read-only view; texels == nullptr means "no fallback light field" (missing samples
/// then contribute zero colour and the pixel's level of detail is none).
struct FallbackView {
  const std::uint8_t* texels = nullptr;  ///< premultiplied RGBA8, row-major per image
  const FallbackImageInfo* images = nullptr;
  std::uint32_t factor = 1;  ///< full-resolution texels per fallback texel, per axis
  /// The cameras' depth layers, resident beside the fallback (none: every sample on the
  /// focal plane); independent of `texels`.
  DepthView depth;

  LFC_HOST_DEVICE bool available() const { return texels != nullptr; }
  LFC_HOST_DEVICE const std::uint8_t* texel(std::uint32_t camera, std::uint32_t x,
                                            std::uint32_t y) const {
    const FallbackImageInfo& im = images[camera];
    return texels + im.offset + (std::uint64_t(y) * im.width + x) * 4u;
  }
};

}  // namespace lfc
