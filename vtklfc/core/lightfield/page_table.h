// The index table and slot pool as per-pixel code sees them: page -> slot, NOT_RESIDENT or
// EMPTY, and the slots' texels. The cache (core/cache) owns and changes the table; ray
// sampling (CPU and CUDA) only reads it through this view.
#pragma once

#include <cstdint>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/page_grid.h"

namespace lfc {

/// Index-table entries that are not slots.
constexpr std::int32_t kNotResident = -1;  ///< page not in the cache (read the fallback)
constexpr std::int32_t kEmptyPage = -2;    ///< page known to be all alpha 0: no slot needed

/// Read-only view of the full-resolution cache. Slot s holds one page: P*P RGBA8 texels,
/// row-major, at slot_texels + s * P * P * 4.
struct PageTableView {
  const std::int32_t* slot_of_page = nullptr;  ///< PageIndex -> slot, kNotResident, kEmptyPage
  const std::uint8_t* slot_texels = nullptr;
  std::uint32_t page_size = 0;  ///< P

  LFC_HOST_DEVICE std::int32_t entry(PageIndex page) const { return slot_of_page[page]; }
  /// Premultiplied RGBA8 texel (tx, ty) inside the page held in `slot`.
  LFC_HOST_DEVICE const std::uint8_t* texel(std::int32_t slot, std::uint32_t tx,
                                            std::uint32_t ty) const {
    const std::uint64_t page_bytes = std::uint64_t(page_size) * page_size * 4u;
    return slot_texels + std::uint64_t(slot) * page_bytes + (std::uint64_t(ty) * page_size + tx) * 4u;
  }
};

}  // namespace lfc
