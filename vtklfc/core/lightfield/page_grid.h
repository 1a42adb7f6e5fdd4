// Page identity and layout. A light field is a set of camera images; each image is cut
// into P x P pages (the last row and column of pages may be partly outside the image).
// Every page of the full-resolution light field has one global PageIndex, camera by
// camera, row-major inside a camera, so that the index table is one flat array.
#pragma once

#include <cstdint>

#include "vtklfc/core/host_device.h"

namespace lfc {

using PageIndex = std::uint32_t;
constexpr PageIndex kNoPage = 0xffffffffu;

/// (camera k, tile x, tile y) of DESIGN.md.
struct PageId {
  std::uint32_t camera = 0;
  std::uint32_t tile_x = 0;
  std::uint32_t tile_y = 0;
};

/// Page grid of one camera image: width x height texels, page_size x page_size pages.
struct CameraPages {
  std::uint32_t width = 0;       ///< texels
  std::uint32_t height = 0;      ///< texels
  std::uint32_t tiles_x = 0;     ///< ceil(width / page_size)
  std::uint32_t tiles_y = 0;     ///< ceil(height / page_size)
  PageIndex first_page = 0;      ///< global index of tile (0, 0)

  LFC_HOST_DEVICE std::uint32_t page_count() const { return tiles_x * tiles_y; }
};

/// Flat view of the page layout, usable from host and device code (no STL). The arrays
/// are owned elsewhere (PageLayout on the host, device buffers in lfc::cuda).
struct PageGridView {
  const CameraPages* cameras = nullptr;
  std::uint32_t camera_count = 0;
  std::uint32_t page_size = 0;  ///< P
  PageIndex page_count = 0;     ///< all pages of all cameras

  LFC_HOST_DEVICE PageIndex index(std::uint32_t camera, std::uint32_t tx, std::uint32_t ty) const {
    const CameraPages& c = cameras[camera];
    return c.first_page + ty * c.tiles_x + tx;
  }
  /// Page holding texel (x, y) of `camera`; the texel must be inside the image.
  LFC_HOST_DEVICE PageIndex page_of_texel(std::uint32_t camera, std::uint32_t x,
                                          std::uint32_t y) const {
    return index(camera, x / page_size, y / page_size);
  }
};

}  // namespace lfc
