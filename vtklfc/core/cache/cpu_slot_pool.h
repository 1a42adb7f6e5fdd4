// CPU backend of the page cache: holds the slots' texels in host memory and copies page
// texels from a PageSource into the slots that PageCache assigns, so the CPU renderer reads
// full-resolution pages through a PageTableView. The CUDA device cache is its mirror: the
// same PageCache bookkeeping, with device buffers instead of this array.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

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
  /// Allocates cache.slot_count() slots of page texels, not initialized (a slot is read
  /// only once a load has written it and committed; zeroing a 512 MB pool cost 0.6 s at
  /// every engine made, the viewer's transfer-function changes included), and marks the
  /// source's EMPTY pages in `cache`. The source's layout must match the cache (page count, page size).
  CpuSlotPool(PageCache& cache, const PageSource& source);

  void upload(const SlotAssignment* uploads, std::size_t count) override;

  /// Read-only view for ray sampling: the committed index table and the slot texels.
  PageTableView view() const;
  const std::uint8_t* slot_texels(std::int32_t slot) const {
    return texels_.get() + std::size_t(slot) * page_bytes_;
  }
  std::uint64_t bytes() const { return bytes_; }

 private:
  PageCache& cache_;
  const PageSource& source_;
  std::size_t page_bytes_ = 0;
  std::size_t bytes_ = 0;
  std::unique_ptr<std::uint8_t[]> texels_;
};

}  // namespace lfc
