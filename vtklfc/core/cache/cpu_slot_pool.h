// CPU backend of the page cache: holds the slots' texels in host memory and copies page
// texels from a PageSource into the slots that PageCache assigns, so the CPU renderer reads
// full-resolution pages through a PageTableView. The CUDA device cache is its mirror: the
// same PageCache bookkeeping, with device buffers instead of this vector.
#pragma once

#include <cstdint>
#include <vector>

#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/lightfield/page_table.h"

namespace lfc {

/// Copies the texels of started loads (PageCache::transfers().uploads) into slots.
class SlotUploader {
 public:
  virtual ~SlotUploader() = default;
  /// Makes the texels of each (page, slot) present in its slot. The caller commits the
  /// loads afterwards; until then the index table does not show these slots.
  virtual void upload(const SlotAssignment* uploads, std::size_t count) = 0;
};

class CpuSlotPool : public SlotUploader {
 public:
  /// Allocates cache.slot_count() slots of page texels (zero) and marks the source's EMPTY
  /// pages in `cache`. The source's layout must match the cache (page count, page size).
  CpuSlotPool(PageCache& cache, const PageSource& source);

  void upload(const SlotAssignment* uploads, std::size_t count) override;

  /// Read-only view for ray sampling: the committed index table and the slot texels.
  PageTableView view() const;
  const std::uint8_t* slot_texels(std::int32_t slot) const {
    return texels_.data() + std::size_t(slot) * page_bytes_;
  }
  std::uint64_t bytes() const { return texels_.size(); }

 private:
  PageCache& cache_;
  const PageSource& source_;
  std::size_t page_bytes_ = 0;
  std::vector<std::uint8_t> texels_;
};

}  // namespace lfc
