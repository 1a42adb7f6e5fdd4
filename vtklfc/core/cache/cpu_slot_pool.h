// CPU backend of the page cache: holds the slots' texels in host memory and copies page
// texels from a PageSource into the slots that PageCache assigns, so the CPU renderer reads
// full-resolution pages through a PageTableView. The CUDA device cache is its mirror: the
// same PageCache bookkeeping, with device buffers instead of this array.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <thread>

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
  /// A background thread then faults the pool's memory in (madvise MADV_POPULATE_WRITE,
  /// which writes nothing: uploads may run meanwhile), so that a load's first use of a
  /// slot does not pay the page faults (16 KB: 18 us instead of 1.5 us a page here).
  CpuSlotPool(PageCache& cache, const PageSource& source);
  ~CpuSlotPool() override;
  CpuSlotPool(const CpuSlotPool&) = delete;
  CpuSlotPool& operator=(const CpuSlotPool&) = delete;
  /// The background prefault has finished (or was not possible here).
  bool prefaulted() const { return prefaulted_; }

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
  std::atomic<bool> stop_{false}, prefaulted_{false};
  std::thread prefault_;
};

}  // namespace lfc
