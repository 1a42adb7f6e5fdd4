#include "vtklfc/core/cache/cpu_slot_pool.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <string>

#include "vtklfc/core/error.h"

namespace lfc {

CpuSlotPool::CpuSlotPool(PageCache& cache, const PageSource& source)
    : cache_(cache), source_(source), page_bytes_(std::size_t(cache.page_bytes())) {
  const PageLayout& layout = source.layout();
  if (layout.page_count() != cache.page_count() || layout.page_size() != cache.page_size())
    throw Error("CPU slot pool: page source has " + std::to_string(layout.page_count()) +
                " pages of " + std::to_string(layout.page_size()) + " texels, cache " +
                std::to_string(cache.page_count()) + " of " + std::to_string(cache.page_size()));
  try {
    bytes_ = std::size_t(cache.slot_count()) * page_bytes_;
    texels_.reset(new std::uint8_t[bytes_]);  // default-initialized: no pass over the pool
  } catch (const std::bad_alloc&) {
    throw Error("CPU slot pool: cannot allocate " + std::to_string(cache.slot_count()) +
                " slots of " + std::to_string(page_bytes_) + " bytes");
  }
  for (PageIndex p = 0; p < cache.page_count(); ++p)
    if (source.page_is_empty(p) && cache.state(p) == CacheState::NotResident) cache.mark_empty(p);
  prefault_ = std::thread([this] {
#ifdef MADV_POPULATE_WRITE
    const std::uintptr_t page = std::uintptr_t(sysconf(_SC_PAGESIZE));
    const std::uintptr_t begin = (std::uintptr_t(texels_.get()) + page - 1) / page * page;
    const std::uintptr_t end = (std::uintptr_t(texels_.get()) + bytes_) / page * page;
    constexpr std::uintptr_t kChunk = 16u << 20;  // a stop request waits for one chunk at most
    for (std::uintptr_t at = begin; at < end && !stop_; at += kChunk)
      if (madvise(reinterpret_cast<void*>(at), std::min(kChunk, end - at), MADV_POPULATE_WRITE) != 0)
        break;  // an older kernel: slots fault in at their first load, as before
#endif
    prefaulted_ = true;
  });
}

CpuSlotPool::~CpuSlotPool() {
  stop_ = true;
  if (prefault_.joinable()) prefault_.join();
}

void CpuSlotPool::upload(const SlotAssignment* uploads, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    const SlotAssignment& u = uploads[i];
    LFC_CHECK_MSG(
        cache_.state(u.page) == CacheState::Loading && cache_.assigned_slot(u.page) == u.slot,
        "upload of page " << u.page << " into slot " << u.slot << " that it does not own");
    source_.read_page(u.page, texels_.get() + std::size_t(u.slot) * page_bytes_);
  }
}

PageTableView CpuSlotPool::view() const {
  PageTableView v;
  v.slot_of_page = cache_.index_table().data();
  v.slot_texels = texels_.get();
  v.page_size = cache_.page_size();
  return v;
}

}  // namespace lfc
