// Bookkeeping of the full-resolution page cache: a fixed pool of page slots, the index
// table (page -> slot, kNotResident, kEmptyPage) that ray sampling reads, and the per-page
// state machine NOT_RESIDENT -> QUEUED -> LOADING(slot) -> RESIDENT(slot) (README.md in
// this folder). It holds no texels: a backend (CPU slot pool here, CUDA device cache later)
// copies texels for the (page, slot) uploads this class logs, and the index table shows a
// slot only after the backend has committed that copy.
#pragma once

#include <cstdint>
#include <vector>

#include "vtklfc/core/lightfield/page_grid.h"
#include "vtklfc/core/lightfield/page_table.h"

namespace lfc {

/// Per-page state; see README.md for the transitions.
enum class CacheState : std::uint8_t {
  NotResident = 0,  ///< not in the cache; the renderer reads the fallback
  Queued,           ///< requested this frame, no slot yet
  Loading,          ///< owns a slot whose texels are being copied; table still says kNotResident
  Resident,         ///< committed: the table shows its slot
  Empty,            ///< all alpha 0: never takes a slot; the table says kEmptyPage
};
const char* to_string(CacheState state);

/// One entry of the explicit transfer list: `page` gets (upload) or leaves (eviction) `slot`.
struct SlotAssignment {
  PageIndex page = kNoPage;
  std::int32_t slot = -1;
  bool operator==(const SlotAssignment& o) const { return page == o.page && slot == o.slot; }
};

/// What changed in one frame, in the order a mirror must apply it: evictions first
/// (table entry -> kNotResident, slot free), then texel copies into the upload slots, then
/// the upload entries (table entry -> slot). A slot may appear in both lists of one frame
/// (evicted, then reused).
struct FrameTransfers {
  std::vector<SlotAssignment> evictions;
  std::vector<SlotAssignment> uploads;  ///< in start order; committed or aborted later
  void clear() {
    evictions.clear();
    uploads.clear();
  }
};

/// Metadata of one slot (structure of arrays inside PageCache; this is a copy).
struct SlotInfo {
  PageIndex page = kNoPage;    ///< kNoPage: free
  std::uint64_t last_use = 0;  ///< frame that last read it (LRU stamp)
  float priority = 0.f;        ///< priority it was loaded with (strategy-defined)
};

class PageCache {
 public:
  /// A cache for `page_count` pages of page_size^2 RGBA8 texels holding
  /// floor(capacity_bytes / page_bytes) slots. Throws lfc::Error when not even one slot fits.
  PageCache(PageIndex page_count, std::uint32_t page_size, std::uint64_t capacity_bytes);

  PageIndex page_count() const { return PageIndex(state_.size()); }
  std::uint32_t page_size() const { return page_size_; }
  std::uint64_t page_bytes() const { return std::uint64_t(page_size_) * page_size_ * 4u; }
  std::int32_t slot_count() const { return std::int32_t(slot_page_.size()); }
  std::int32_t free_slot_count() const { return std::int32_t(free_slots_.size()); }
  std::int32_t used_slot_count() const { return slot_count() - free_slot_count(); }
  std::uint64_t frame() const { return frame_; }

  CacheState state(PageIndex page) const { return CacheState(state_[page]); }
  /// Committed index-table entry: slot >= 0 only for RESIDENT pages.
  std::int32_t table_entry(PageIndex page) const { return table_[page]; }
  /// The whole committed index table (what a device mirror copies).
  const std::vector<std::int32_t>& index_table() const { return table_; }
  /// Slot owned by a LOADING or RESIDENT page, else -1.
  std::int32_t assigned_slot(PageIndex page) const { return assigned_[page]; }
  bool is_resident(PageIndex page) const { return table_[page] >= 0; }
  /// Resident or EMPTY: the renderer reads it at full resolution.
  bool is_available(PageIndex page) const { return table_[page] != kNotResident; }

  SlotInfo slot(std::int32_t s) const {
    return {slot_page_[s], slot_last_use_[s], slot_priority_[s]};
  }
  /// Page held by slot s (LOADING or RESIDENT), kNoPage when free.
  PageIndex slot_page(std::int32_t s) const { return slot_page_[s]; }
  std::uint64_t slot_last_use(std::int32_t s) const { return slot_last_use_[s]; }
  /// True when slot s holds a RESIDENT page (not free, not loading).
  bool slot_resident(std::int32_t s) const { return slot_committed_[std::size_t(s)] != 0; }

  /// Starts frame `frame` (monotonic): clears the transfer log and drops what is still QUEUED.
  void begin_frame(std::uint64_t frame);

  // -- transitions (README.md); each checks its precondition and throws lfc::Error if violated.
  /// NOT_RESIDENT -> EMPTY. Pages known to hold only alpha 0 (from the page store).
  void mark_empty(PageIndex page);
  /// NOT_RESIDENT -> QUEUED, appended to this frame's queue. False (no change) in any other state.
  bool enqueue(PageIndex page);
  /// QUEUED -> NOT_RESIDENT.
  void dequeue(PageIndex page);
  /// Next page of the queue still QUEUED (queue order), removed from the queue; kNoPage if none.
  PageIndex pop_queued();
  std::size_t queued_count() const { return queued_count_; }
  /// Every QUEUED page -> NOT_RESIDENT; the queue is emptied.
  void cancel_queued();
  /// QUEUED or NOT_RESIDENT -> LOADING(slot) with a free slot; logs the upload. Returns the
  /// slot, or -1 (no change) when no slot is free.
  std::int32_t start_load(PageIndex page, float priority = 0.f);
  /// LOADING(slot) -> RESIDENT(slot): the backend has copied the texels; the table shows the slot.
  void commit_load(PageIndex page);
  /// LOADING(slot) -> NOT_RESIDENT (copy failed or cancelled) or EMPTY (the copy found only
  /// alpha 0); the slot returns to the free list.
  void abort_load(PageIndex page, bool page_is_empty = false);
  /// RESIDENT(slot) -> NOT_RESIDENT: the table entry is cleared first, then the slot is
  /// freed; logs the eviction.
  void evict(PageIndex page);
  /// Evicts every RESIDENT page (on-demand loading keeps nothing between frames).
  void evict_all();
  /// Records that the renderer read RESIDENT `page` in the current frame (LRU stamp).
  void touch(PageIndex page);

  /// Transfers logged since begin_frame().
  const FrameTransfers& transfers() const { return transfers_; }

  /// Full consistency check (slots vs table vs states vs free list); throws lfc::Error
  /// naming the first violation. O(pages + slots): for tests and debug runs.
  void check_invariants() const;

 private:
  void release_slot(std::int32_t slot);

  std::uint32_t page_size_ = 0;
  std::uint64_t frame_ = 0;
  std::vector<std::uint8_t> state_;     // CacheState per page
  std::vector<std::int32_t> table_;     // committed index table
  std::vector<std::int32_t> assigned_;  // slot of LOADING/RESIDENT pages, else -1
  std::vector<PageIndex> slot_page_;
  std::vector<std::uint64_t> slot_last_use_;
  std::vector<float> slot_priority_;
  std::vector<std::uint8_t> slot_committed_;  // 1: holds a RESIDENT page (sequential scans)
  std::vector<std::int32_t> free_slots_;      // stack; top is reused first
  std::vector<PageIndex> queue_;              // entries go stale when their page leaves QUEUED
  std::vector<std::uint32_t> queue_pos_;      // live queue_ index of a QUEUED page
  std::size_t queue_head_ = 0;
  std::size_t queued_count_ = 0;
  FrameTransfers transfers_;
};

}  // namespace lfc
