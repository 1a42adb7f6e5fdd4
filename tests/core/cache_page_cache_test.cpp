// The cache state machine against a brute-force model on random operation sequences, and
// the CPU backend: committed slots hold the page's texels, uncommitted slots are invisible.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <map>
#include <random>
#include <set>

#include "tests/core/cache_test_support.h"
#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/error.h"

namespace lfc {
namespace {

/// Obviously-correct model: a state per page, the set of pages that own a slot, and the
/// queue as a list in enqueue order.
struct Model {
  std::map<PageIndex, CacheState> state;
  std::map<PageIndex, std::int32_t> slot;  // LOADING and RESIDENT pages
  std::deque<PageIndex> queue;             // may hold stale entries (skipped on pop)
  std::set<PageIndex> popped;              // QUEUED pages already popped
  std::int32_t capacity = 0;

  CacheState get(PageIndex p) const {
    auto it = state.find(p);
    return it == state.end() ? CacheState::NotResident : it->second;
  }
  std::int32_t used() const { return std::int32_t(slot.size()); }
};

void expect_same(const PageCache& c, const Model& m, PageIndex pages) {
  c.check_invariants();
  ASSERT_LE(c.used_slot_count(), c.slot_count());
  ASSERT_EQ(c.used_slot_count(), m.used());
  for (PageIndex p = 0; p < pages; ++p) {
    const CacheState s = m.get(p);
    ASSERT_EQ(c.state(p), s) << "page " << p;
    switch (s) {
      case CacheState::Resident:
        ASSERT_EQ(c.table_entry(p), m.slot.at(p));
        break;
      case CacheState::Empty:
        ASSERT_EQ(c.table_entry(p), kEmptyPage);
        break;
      default:
        ASSERT_EQ(c.table_entry(p), kNotResident);
    }
    if (s == CacheState::Loading || s == CacheState::Resident)
      ASSERT_EQ(c.assigned_slot(p), m.slot.at(p));
    else
      ASSERT_EQ(c.assigned_slot(p), -1);
  }
}

TEST(CachePageCache, CapacityInBytesBecomesSlots) {
  PageCache c(100, 8, 10 * 8 * 8 * 4 + 17);
  EXPECT_EQ(c.page_bytes(), 256u);
  EXPECT_EQ(c.slot_count(), 10);
  EXPECT_EQ(c.free_slot_count(), 10);
  EXPECT_THROW(PageCache(100, 8, 255), Error);
  EXPECT_THROW(PageCache(0, 8, 1 << 20), Error);
  // Never more slots than pages.
  EXPECT_EQ(PageCache(5, 8, 1 << 20).slot_count(), 5);
}

TEST(CachePageCache, LoadCycleAndTransferLog) {
  PageCache c(20, 4, 3 * 64);
  c.begin_frame(1);
  c.mark_empty(7);
  EXPECT_FALSE(c.enqueue(7));  // EMPTY never queues, never takes a slot
  EXPECT_TRUE(c.enqueue(3));
  EXPECT_FALSE(c.enqueue(3));
  EXPECT_EQ(c.pop_queued(), 3u);
  const std::int32_t s = c.start_load(3, 0.5f);
  ASSERT_GE(s, 0);
  EXPECT_EQ(c.state(3), CacheState::Loading);
  EXPECT_EQ(c.table_entry(3), kNotResident);  // not committed: the renderer cannot see it
  c.commit_load(3);
  EXPECT_EQ(c.table_entry(3), s);
  EXPECT_FLOAT_EQ(c.slot(s).priority, 0.5f);
  c.evict(3);
  EXPECT_EQ(c.table_entry(3), kNotResident);
  ASSERT_EQ(c.transfers().uploads.size(), 1u);
  ASSERT_EQ(c.transfers().evictions.size(), 1u);
  EXPECT_EQ(c.transfers().uploads[0], (SlotAssignment{3, s}));
  EXPECT_EQ(c.transfers().evictions[0], (SlotAssignment{3, s}));
  c.begin_frame(2);
  EXPECT_TRUE(c.transfers().uploads.empty());
  c.check_invariants();
}

TEST(CachePageCache, IllegalTransitionsThrowAndChangeNothing) {
  PageCache c(10, 4, 2 * 64);
  c.begin_frame(1);
  EXPECT_THROW(c.commit_load(1), Error);
  EXPECT_THROW(c.evict(1), Error);
  EXPECT_THROW(c.abort_load(1), Error);
  EXPECT_THROW(c.dequeue(1), Error);
  EXPECT_THROW(c.touch(1), Error);
  ASSERT_GE(c.start_load(1), 0);
  EXPECT_THROW(c.mark_empty(1), Error);
  EXPECT_THROW(c.evict(1), Error);  // LOADING is not evictable; abort it instead
  EXPECT_THROW(c.start_load(1), Error);
  c.commit_load(1);
  EXPECT_THROW(c.mark_empty(1), Error);
  EXPECT_THROW(c.begin_frame(0), Error);  // frames are monotonic
  EXPECT_THROW(c.enqueue(99), Error);     // out of range
  c.check_invariants();
  EXPECT_EQ(c.state(1), CacheState::Resident);
}

TEST(CachePageCache, FullCacheRefusesLoadsUntilEviction) {
  PageCache c(10, 4, 2 * 64);
  c.begin_frame(1);
  ASSERT_GE(c.start_load(0), 0);
  ASSERT_GE(c.start_load(1), 0);
  EXPECT_EQ(c.start_load(2), -1);
  EXPECT_EQ(c.state(2), CacheState::NotResident);
  c.commit_load(0);
  c.evict(0);
  EXPECT_GE(c.start_load(2), 0);
  c.abort_load(1, /*page_is_empty=*/true);  // the copy found only alpha 0
  EXPECT_EQ(c.state(1), CacheState::Empty);
  EXPECT_EQ(c.free_slot_count(), 1);
  c.check_invariants();
}

TEST(CachePageCache, RandomOperationsMatchModel) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    const PageIndex pages = 40;
    const std::int32_t slots = 1 + std::int32_t(seed % 9);
    PageCache c(pages, 2, std::uint64_t(slots) * 16);
    Model m;
    m.capacity = slots;
    std::uint64_t frame = 1;
    c.begin_frame(frame);
    auto page = [&] { return PageIndex(rng() % pages); };
    for (int step = 0; step < 3000; ++step) {
      const PageIndex p = page();
      const CacheState s = m.get(p);
      switch (rng() % 12) {
        case 0:  // mark_empty
          if (s == CacheState::NotResident) {
            c.mark_empty(p);
            m.state[p] = CacheState::Empty;
          } else {
            EXPECT_THROW(c.mark_empty(p), Error);
          }
          break;
        case 1:
        case 2: {  // enqueue
          const bool ok = c.enqueue(p);
          ASSERT_EQ(ok, s == CacheState::NotResident);
          if (ok) {
            m.state[p] = CacheState::Queued;
            m.queue.push_back(p);
            m.popped.erase(p);
          }
          break;
        }
        case 3:  // dequeue
          if (s == CacheState::Queued) {
            c.dequeue(p);
            m.state[p] = CacheState::NotResident;
          } else {
            EXPECT_THROW(c.dequeue(p), Error);
          }
          break;
        case 4: {  // pop_queued: first live entry in enqueue order
          PageIndex expect = kNoPage;
          while (!m.queue.empty()) {
            const PageIndex q = m.queue.front();
            m.queue.pop_front();
            // Live: QUEUED, not popped, and this is its latest entry.
            const bool later = std::find(m.queue.begin(), m.queue.end(), q) != m.queue.end();
            if (m.get(q) == CacheState::Queued && !m.popped.count(q) && !later) {
              expect = q;
              m.popped.insert(q);
              break;
            }
          }
          ASSERT_EQ(c.pop_queued(), expect);
          break;
        }
        case 5:
        case 6: {  // start_load
          if (s == CacheState::Queued || s == CacheState::NotResident) {
            const std::int32_t slot = c.start_load(p);
            if (m.used() == m.capacity) {
              ASSERT_EQ(slot, -1);
            } else {
              ASSERT_GE(slot, 0);
              ASSERT_LT(slot, slots);
              for (const auto& kv : m.slot) ASSERT_NE(kv.second, slot) << "slot given twice";
              m.slot[p] = slot;
              m.state[p] = CacheState::Loading;
              m.popped.erase(p);
            }
          } else {
            EXPECT_THROW(c.start_load(p), Error);
          }
          break;
        }
        case 7:
        case 8:  // commit_load
          if (s == CacheState::Loading) {
            c.commit_load(p);
            m.state[p] = CacheState::Resident;
          } else {
            EXPECT_THROW(c.commit_load(p), Error);
          }
          break;
        case 9:  // abort_load
          if (s == CacheState::Loading) {
            const bool empty = rng() % 2;
            c.abort_load(p, empty);
            m.slot.erase(p);
            m.state[p] = empty ? CacheState::Empty : CacheState::NotResident;
          } else {
            EXPECT_THROW(c.abort_load(p), Error);
          }
          break;
        case 10:  // evict / touch
          if (s == CacheState::Resident) {
            if (rng() % 3) {
              c.evict(p);
              m.slot.erase(p);
              m.state[p] = CacheState::NotResident;
            } else {
              c.touch(p);
              ASSERT_EQ(c.slot_last_use(m.slot.at(p)), frame);
            }
          } else {
            EXPECT_THROW(c.evict(p), Error);
          }
          break;
        case 11:  // new frame (drops the queue) or evict_all
          if (rng() % 4 == 0) {
            c.evict_all();
            for (auto it = m.slot.begin(); it != m.slot.end();) {
              if (m.get(it->first) == CacheState::Resident) {
                m.state[it->first] = CacheState::NotResident;
                it = m.slot.erase(it);
              } else {
                ++it;
              }
            }
          } else {
            c.begin_frame(++frame);
            for (auto& kv : m.state)
              if (kv.second == CacheState::Queued) kv.second = CacheState::NotResident;
            m.queue.clear();
            m.popped.clear();
            ASSERT_TRUE(c.transfers().uploads.empty() && c.transfers().evictions.empty());
          }
          break;
      }
      expect_same(c, m, pages);
      if (HasFatalFailure()) {
        ADD_FAILURE() << "seed " << seed << " step " << step;
        return;
      }
    }
  }
}

/// An uploader that checks, at copy time, that the renderer cannot see the slot yet, and
/// then copies through the CPU slot pool.
class CheckingUploader : public SlotUploader {
 public:
  CheckingUploader(const PageCache& c, CpuSlotPool& pool) : cache_(c), pool_(pool) {}
  void upload(const SlotAssignment* u, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(cache_.table_entry(u[i].page), kNotResident);
      for (PageIndex p = 0; p < cache_.page_count(); ++p)
        EXPECT_NE(cache_.table_entry(p), u[i].slot)
            << "slot " << u[i].slot << " visible while copied";
    }
    calls += n;
    pool_.upload(u, n);
  }
  std::size_t calls = 0;

 private:
  const PageCache& cache_;
  CpuSlotPool& pool_;
};

TEST(CacheCpuSlotPool, CommittedSlotsHoldTheirPagesTexels) {
  test::RingLightField lf(12, 3, 4, /*with_empty_pages=*/true);
  PageCache c(lf.layout().page_count(), 4, 20 * 64);
  CpuSlotPool pool(c, lf);
  CheckingUploader up(c, pool);
  for (PageIndex p = 0; p < c.page_count(); ++p)
    EXPECT_EQ(c.state(p) == CacheState::Empty, lf.page_is_empty(p));
  std::mt19937 rng(5);
  std::vector<std::uint8_t> expect(c.page_bytes());
  for (std::uint64_t frame = 1; frame <= 60; ++frame) {
    c.begin_frame(frame);
    for (int i = 0; i < 8; ++i) {
      const PageIndex p = PageIndex(rng() % c.page_count());
      if (c.state(p) == CacheState::Resident && rng() % 2)
        c.evict(p);
      else if (c.state(p) == CacheState::NotResident)
        c.enqueue(p);
    }
    std::vector<SlotAssignment> batch;
    for (PageIndex p = c.pop_queued(); p != kNoPage; p = c.pop_queued()) {
      const std::int32_t s = c.start_load(p);
      if (s >= 0) batch.push_back({p, s});
    }
    up.upload(batch.data(), batch.size());
    for (const auto& a : batch) c.commit_load(a.page);
    EXPECT_EQ(c.transfers().uploads, batch);
    c.check_invariants();
    const PageTableView view = pool.view();
    for (PageIndex p = 0; p < c.page_count(); ++p) {
      const std::int32_t e = view.entry(p);
      if (e < 0) continue;
      lf.read_page(p, expect.data());
      ASSERT_EQ(0, std::memcmp(view.texel(e, 0, 0), expect.data(), expect.size())) << "page " << p;
    }
  }
  EXPECT_GT(up.calls, 20u);
}

TEST(CacheCpuSlotPool, RejectsMismatchedSource) {
  test::RingLightField lf(4, 2, 4);
  PageCache wrong(lf.layout().page_count() + 1, 4, 1024);
  EXPECT_THROW(CpuSlotPool(wrong, lf), Error);
}

}  // namespace
}  // namespace lfc
