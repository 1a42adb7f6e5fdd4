// LRU through the frame driver against a brute-force LRU model on random page sequences.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/strategies.h"

namespace lfc {
namespace {

/// Page test that returns a scripted set per frame; the frame index rides in view.focus.
class ScriptedQuery : public ViewPageQuery {
 public:
  ScriptedQuery(PageIndex pages, std::vector<std::vector<PageIndex>> sets)
      : layout_({pages}, {1}, 1), sets_(std::move(sets)) {}
  const PageLayout& layout() const override { return layout_; }
  void pages_for_view(const ViewParams& v, std::vector<PageIndex>& out) const override {
    out = sets_.at(std::size_t(v.focus));
  }

 private:
  PageLayout layout_;
  std::vector<std::vector<PageIndex>> sets_;
};

/// Textbook LRU with a per-frame load budget: load the missing required pages in page
/// order; when full, evict the resident page used longest ago that this frame does not
/// read (ties: lower page); what does not fit is missing.
struct LruModel {
  std::size_t capacity, budget;
  std::map<PageIndex, std::uint64_t> last_use;  // resident pages
  std::set<PageIndex> empty;

  std::size_t step(std::uint64_t frame, const std::vector<PageIndex>& req) {
    const std::set<PageIndex> reqset(req.begin(), req.end());
    std::size_t loaded = 0;
    for (const PageIndex p : req) {
      if (empty.count(p) || last_use.count(p)) continue;
      if (loaded == budget) break;
      if (last_use.size() == capacity) {
        auto victim = last_use.end();
        for (auto it = last_use.begin(); it != last_use.end(); ++it)
          if (!reqset.count(it->first) && (victim == last_use.end() || it->second < victim->second))
            victim = it;
        if (victim == last_use.end()) break;
        last_use.erase(victim);
      }
      last_use[p] = frame;
      ++loaded;
    }
    for (const PageIndex p : req)
      if (last_use.count(p)) last_use[p] = frame;
    return loaded;
  }
};

TEST(CacheLru, MatchesBruteForceModelOnRandomSequences) {
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const PageIndex pages = 60 + seed * 3;
    const std::size_t capacity = 4 + seed % 17, budget = 1 + seed % 11;
    // Sets with locality (a drifting window) and occasional jumps, so there is reuse.
    std::vector<std::vector<PageIndex>> sets;
    PageIndex centre = 0;
    for (int f = 0; f < 200; ++f) {
      if (rng() % 10 == 0) centre = PageIndex(rng() % pages);
      centre = PageIndex((centre + rng() % 3) % pages);
      const PageIndex width = PageIndex(1 + rng() % (capacity + 4));
      std::set<PageIndex> s;
      for (PageIndex i = 0; i < width; ++i) s.insert((centre + i) % pages);
      sets.emplace_back(s.begin(), s.end());
    }
    ScriptedQuery q(pages, sets);
    PageCache cache(pages, 1, capacity * 4);
    LruModel model{capacity, budget, {}, {}};
    for (PageIndex p = 0; p < pages; p += 13) {
      cache.mark_empty(p);
      model.empty.insert(p);
    }
    LruStrategy lru;
    CacheFrameDriver driver(cache, q, lru, Budget::pages(double(budget)), 25.0);
    for (std::size_t f = 0; f < sets.size(); ++f) {
      ViewParams v;
      v.focus = double(f);
      const FrameReport& r = driver.step(double(f) / 25.0, v);
      const std::size_t loaded = model.step(r.frame, sets[f]);
      ASSERT_EQ(r.loaded, loaded) << "seed " << seed << " frame " << f;
      ASSERT_LE(r.loaded, budget);
      cache.check_invariants();
      for (PageIndex p = 0; p < pages; ++p) {
        const bool resident = model.last_use.count(p) > 0;
        ASSERT_EQ(cache.is_resident(p), resident)
            << "seed " << seed << " frame " << f << " page " << p;
        if (resident) {
          ASSERT_EQ(cache.slot_last_use(cache.table_entry(p)), model.last_use[p]);
        }
        if (model.empty.count(p)) {
          ASSERT_EQ(cache.table_entry(p), kEmptyPage);
        }
      }
      // Evictions are exactly the pages that left the cache.
      for (const SlotAssignment& e : driver.last_transfers().evictions)
        ASSERT_FALSE(cache.is_resident(e.page));
    }
  }
}

TEST(CacheLru, NeverEvictsWhatTheFrameReads) {
  // Two frames that each need the whole cache: the second cannot evict its own pages.
  ScriptedQuery q(10, {{0, 1, 2, 3}, {2, 3, 4, 5, 6}});
  PageCache cache(10, 1, 4 * 4);
  LruStrategy lru;
  CacheFrameDriver driver(cache, q, lru, Budget::pages(100), 25.0);
  ViewParams v;
  EXPECT_EQ(driver.step(0.0, v).missing, 0u);
  v.focus = 1;
  const FrameReport& r = driver.step(0.04, v);
  EXPECT_EQ(r.hits, 2u);
  EXPECT_EQ(r.loaded, 2u);
  EXPECT_EQ(r.missing, 1u);  // page 6: no room left that the frame does not read
  for (PageIndex p : {2u, 3u, 4u, 5u}) EXPECT_TRUE(cache.is_resident(p));
}

/// ScriptedQuery whose pages carry fixed ray weights (page p: weight[p]).
class WeightedQuery : public ScriptedQuery {
 public:
  WeightedQuery(PageIndex pages, std::vector<std::vector<PageIndex>> sets, std::vector<float> w)
      : ScriptedQuery(pages, std::move(sets)), weight_(std::move(w)) {}
  void page_ray_weights(const ViewParams&, const std::vector<PageIndex>& pages,
                        std::vector<float>& out) const override {
    out.clear();
    for (const PageIndex p : pages) out.push_back(weight_.at(p));
  }

 private:
  std::vector<float> weight_;
};

TEST(CacheLru, LoadsTheHeaviestMissesFirstAndLruIndexInPageOrder) {
  const WeightedQuery q(8, {{1, 2, 3, 4, 6}}, {0.f, 0.1f, 0.9f, 0.5f, 0.7f, 0.f, 0.7f, 0.f});
  for (const bool by_weight : {true, false}) {
    PageCache cache(8, 1, 64);
    auto s = make_strategy(by_weight ? "lru" : "lru-index");
    auto p = make_strategy("probability");  // starved: its current tier by ray weight too
    PageCache pcache(8, 1, 64);
    CacheFrameDriver pd(pcache, q, *p, Budget::pages(3), 25.0);
    pd.step(0.0, ViewParams{});
    for (const PageIndex page : {2u, 4u, 6u}) EXPECT_EQ(pcache.state(page), CacheState::Resident);
    CacheFrameDriver d(cache, q, *s, Budget::pages(3), 25.0);
    ViewParams v;
    v.focus = 0;
    d.step(0.0, v);
    std::vector<PageIndex> resident;
    for (PageIndex page = 0; page < 8; ++page)
      if (cache.state(page) == CacheState::Resident) resident.push_back(page);
    // Weights 0.9 (page 2), then 0.7 twice (pages 4 and 6, page order between equals).
    EXPECT_EQ(resident,
              by_weight ? std::vector<PageIndex>({2, 4, 6}) : std::vector<PageIndex>({1, 2, 3}));
  }
  // on-demand too, and its page-order variant.
  for (const bool by_weight : {true, false}) {
    PageCache cache(8, 1, 64);
    auto s = make_strategy(by_weight ? "on-demand" : "on-demand-index");
    CacheFrameDriver d(cache, q, *s, Budget::pages(2), 25.0);
    d.step(0.0, ViewParams{});
    EXPECT_EQ(cache.state(2), CacheState::Resident);
    EXPECT_EQ(cache.state(by_weight ? 4 : 1), CacheState::Resident);
  }
}

}  // namespace
}  // namespace lfc
