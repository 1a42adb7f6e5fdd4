#include "vtklfc/core/cache/page_cache.h"

#include <algorithm>
#include <limits>
#include <string>

#include "vtklfc/core/error.h"

namespace lfc {

const char* to_string(CacheState state) {
  switch (state) {
    case CacheState::NotResident:
      return "NOT_RESIDENT";
    case CacheState::Queued:
      return "QUEUED";
    case CacheState::Loading:
      return "LOADING";
    case CacheState::Resident:
      return "RESIDENT";
    case CacheState::Empty:
      return "EMPTY";
  }
  return "?";
}

namespace {
constexpr std::uint8_t u8(CacheState s) {
  return std::uint8_t(s);
}
}  // namespace

PageCache::PageCache(PageIndex page_count, std::uint32_t page_size, std::uint64_t capacity_bytes)
    : page_size_(page_size) {
  if (page_size == 0) throw Error("page cache: page size must be positive");
  if (page_count == 0 || page_count == kNoPage)
    throw Error("page cache: invalid page count " + std::to_string(page_count));
  const std::uint64_t slots = capacity_bytes / page_bytes();
  if (slots == 0)
    throw Error("page cache: capacity of " + std::to_string(capacity_bytes) +
                " bytes holds no page of " + std::to_string(page_bytes()) + " bytes");
  // Slot indices are int32 in the index table; more slots than pages are never used.
  const std::uint64_t max_slots =
      std::min<std::uint64_t>(page_count, std::numeric_limits<std::int32_t>::max());
  const std::int32_t n = std::int32_t(std::min(slots, max_slots));
  state_.assign(page_count, u8(CacheState::NotResident));
  table_.assign(page_count, kNotResident);
  assigned_.assign(page_count, -1);
  queue_pos_.assign(page_count, 0);
  slot_page_.assign(std::size_t(n), kNoPage);
  slot_last_use_.assign(std::size_t(n), 0);
  slot_priority_.assign(std::size_t(n), 0.f);
  slot_committed_.assign(std::size_t(n), 0);
  free_slots_.resize(std::size_t(n));
  // Stack with slot 0 on top, so slots fill in index order (deterministic and readable).
  for (std::int32_t i = 0; i < n; ++i) free_slots_[std::size_t(i)] = n - 1 - i;
}

void PageCache::begin_frame(std::uint64_t frame) {
  LFC_CHECK_MSG(frame >= frame_, "frame " << frame << " after frame " << frame_);
  frame_ = frame;
  cancel_queued();
  transfers_.clear();
}

void PageCache::mark_empty(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  LFC_CHECK_MSG(state(page) == CacheState::NotResident,
                "mark_empty: page " << page << " is " << to_string(state(page)));
  state_[page] = u8(CacheState::Empty);
  table_[page] = kEmptyPage;
}

bool PageCache::enqueue(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  if (state(page) != CacheState::NotResident) return false;
  state_[page] = u8(CacheState::Queued);
  queue_pos_[page] = std::uint32_t(queue_.size());
  queue_.push_back(page);
  ++queued_count_;
  return true;
}

void PageCache::dequeue(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  LFC_CHECK_MSG(state(page) == CacheState::Queued,
                "dequeue: page " << page << " is " << to_string(state(page)));
  state_[page] = u8(CacheState::NotResident);
  --queued_count_;
}

PageIndex PageCache::pop_queued() {
  while (queue_head_ < queue_.size()) {
    const std::size_t pos = queue_head_++;
    const PageIndex p = queue_[pos];
    if (state(p) == CacheState::Queued && queue_pos_[p] == pos) {
      // Still QUEUED, but no longer in the queue: a second pop will not return it again.
      queue_pos_[p] = std::numeric_limits<std::uint32_t>::max();
      return p;
    }
  }
  return kNoPage;
}

void PageCache::cancel_queued() {
  for (const PageIndex p : queue_)
    if (state(p) == CacheState::Queued) state_[p] = u8(CacheState::NotResident);
  // Popped pages that were neither loaded nor dequeued are QUEUED outside the queue.
  queue_.clear();
  queue_head_ = 0;
  queued_count_ = 0;
}

std::int32_t PageCache::start_load(PageIndex page, float priority) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  const CacheState s = state(page);
  LFC_CHECK_MSG(s == CacheState::Queued || s == CacheState::NotResident,
                "start_load: page " << page << " is " << to_string(s));
  if (free_slots_.empty()) return -1;
  const std::int32_t slot = free_slots_.back();
  free_slots_.pop_back();
  if (s == CacheState::Queued) --queued_count_;
  state_[page] = u8(CacheState::Loading);
  assigned_[page] = slot;
  slot_page_[std::size_t(slot)] = page;
  slot_last_use_[std::size_t(slot)] = frame_;
  slot_priority_[std::size_t(slot)] = priority;
  transfers_.uploads.push_back({page, slot});
  return slot;
}

void PageCache::commit_load(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  LFC_CHECK_MSG(state(page) == CacheState::Loading,
                "commit_load: page " << page << " is " << to_string(state(page)));
  state_[page] = u8(CacheState::Resident);
  table_[page] = assigned_[page];
  slot_committed_[std::size_t(assigned_[page])] = 1;
}

void PageCache::abort_load(PageIndex page, bool page_is_empty) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  LFC_CHECK_MSG(state(page) == CacheState::Loading,
                "abort_load: page " << page << " is " << to_string(state(page)));
  release_slot(assigned_[page]);
  assigned_[page] = -1;
  if (page_is_empty) {
    state_[page] = u8(CacheState::Empty);
    table_[page] = kEmptyPage;
  } else {
    state_[page] = u8(CacheState::NotResident);
  }
}

void PageCache::evict(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  LFC_CHECK_MSG(state(page) == CacheState::Resident,
                "evict: page " << page << " is " << to_string(state(page)));
  const std::int32_t slot = assigned_[page];
  table_[page] = kNotResident;  // the renderer stops reading the slot before it is reused
  state_[page] = u8(CacheState::NotResident);
  assigned_[page] = -1;
  release_slot(slot);
  transfers_.evictions.push_back({page, slot});
}

void PageCache::evict_all() {
  for (std::int32_t s = 0; s < slot_count(); ++s)
    if (slot_resident(s)) evict(slot_page_[std::size_t(s)]);
}

void PageCache::touch(PageIndex page) {
  LFC_CHECK_MSG(page < page_count(), "page " << page);
  const std::int32_t slot = table_[page];
  LFC_CHECK_MSG(slot >= 0, "touch: page " << page << " is " << to_string(state(page)));
  slot_last_use_[std::size_t(slot)] = frame_;
}

void PageCache::release_slot(std::int32_t slot) {
  slot_page_[std::size_t(slot)] = kNoPage;
  slot_priority_[std::size_t(slot)] = 0.f;
  slot_committed_[std::size_t(slot)] = 0;
  free_slots_.push_back(slot);
}

void PageCache::check_invariants() const {
  const std::int32_t n = slot_count();
  std::vector<std::uint8_t> is_free(std::size_t(n), 0);
  for (const std::int32_t s : free_slots_) {
    LFC_CHECK_MSG(s >= 0 && s < n, "free list holds slot " << s);
    LFC_CHECK_MSG(!is_free[std::size_t(s)], "slot " << s << " twice in the free list");
    is_free[std::size_t(s)] = 1;
    LFC_CHECK_MSG(slot_page_[std::size_t(s)] == kNoPage, "free slot " << s << " holds a page");
  }
  std::size_t held = 0, queued = 0;
  for (std::int32_t s = 0; s < n; ++s) {
    const PageIndex p = slot_page_[std::size_t(s)];
    if (p == kNoPage) {
      LFC_CHECK_MSG(is_free[std::size_t(s)], "slot " << s << " leaked (no page, not free)");
      LFC_CHECK_MSG(!slot_committed_[std::size_t(s)], "free slot " << s << " marked committed");
      continue;
    }
    LFC_CHECK_MSG(p < page_count(), "slot " << s << " holds page " << p);
    LFC_CHECK_MSG(assigned_[p] == s,
                  "slot " << s << " holds page " << p << " assigned to " << assigned_[p]);
    LFC_CHECK_MSG(bool(slot_committed_[std::size_t(s)]) == (table_[p] == s),
                  "slot " << s << " committed flag disagrees with the table");
    ++held;
  }
  for (PageIndex p = 0; p < page_count(); ++p) {
    const CacheState s = state(p);
    const std::int32_t t = table_[p], a = assigned_[p];
    switch (s) {
      case CacheState::NotResident:
      case CacheState::Queued:
        LFC_CHECK_MSG(t == kNotResident && a == -1,
                      "page " << p << " " << to_string(s) << " table " << t << " slot " << a);
        if (s == CacheState::Queued) ++queued;
        break;
      case CacheState::Loading:
        // The renderer must not see a slot whose texels are not committed.
        LFC_CHECK_MSG(t == kNotResident && a >= 0 && a < n && slot_page_[std::size_t(a)] == p,
                      "page " << p << " LOADING table " << t << " slot " << a);
        break;
      case CacheState::Resident:
        LFC_CHECK_MSG(t == a && a >= 0 && a < n && slot_page_[std::size_t(a)] == p,
                      "page " << p << " RESIDENT table " << t << " slot " << a);
        break;
      case CacheState::Empty:
        LFC_CHECK_MSG(t == kEmptyPage && a == -1,
                      "page " << p << " EMPTY table " << t << " slot " << a);
        break;
      default:
        LFC_CHECK_MSG(false, "page " << p << " has state " << int(state_[p]));
    }
  }
  LFC_CHECK_MSG(held + free_slots_.size() == std::size_t(n),
                held << " held + " << free_slots_.size() << " free != " << n << " slots");
  LFC_CHECK_MSG(queued == queued_count_, queued << " QUEUED pages, count says " << queued_count_);
}

}  // namespace lfc
