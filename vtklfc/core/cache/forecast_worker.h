// Planning ahead for the probability strategy (issue 11: prediction off the critical
// path). After frame i-1 a worker thread dead-reckons the parameter sets of frames
// i+1..i+n and the parameter neighbourhood of the predicted frame i, page-tests them and
// sums their weights per page (sec. 3.2.2, as the synchronous strategy does); frame i then
// only merges this forecast with its own pages. Neighbouring views share most pages, so
// every set is snapped to a cell one neighbourhood step wide per parameter (the neighbours
// of a snapped centre are cells too) and the page tests of the last few hundred cells are
// kept: along a smooth motion many sets of a frame were tested for an earlier one.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include "vtklfc/core/cache/dead_reckoning.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/cache/view_page_query.h"

namespace lfc {

/// Prefetch weights for one frame, before the frame's own pages are added.
struct Forecast {
  std::uint64_t frame = 0;       ///< the frame it is for
  std::vector<PageIndex> pages;  ///< pages with weight, no repeats, no order
  std::vector<float> weights;    ///< summed set weights, same length (not normalized)
  double ms = 0.0;               ///< worker time it took
  std::uint32_t page_tests = 0;  ///< sets page-tested (cells not cached)
  std::uint32_t cell_hits = 0;   ///< sets answered from the cell cache
};

/// Page tests per parameter cell, least recently used dropped beyond `capacity`.
class CellPageCache {
 public:
  explicit CellPageCache(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}
  struct Key {
    std::int64_t c[ViewParams::kCount];
    bool operator==(const Key& o) const;
  };
  /// The cell of `view` for cell sizes `cell` (0: that parameter is not snapped) and the
  /// view at the cell's centre (the one page-tested).
  static Key key_of(const ViewParams& view, const double cell[ViewParams::kCount],
                    ViewParams& centre);
  /// Cached pages of the cell, or null (marks it recently used).
  const std::vector<PageIndex>* find(const Key& key);
  void insert(const Key& key, std::vector<PageIndex> pages);
  std::size_t size() const { return map_.size(); }

 private:
  struct Hash {
    std::size_t operator()(const Key& k) const;
  };
  struct Entry {
    std::vector<PageIndex> pages;
    std::list<Key>::iterator age;
  };
  std::size_t capacity_;
  std::list<Key> order_;  // most recently used first
  std::unordered_map<Key, Entry, Hash> map_;
};

/// Computes forecasts on its own thread (one core, nice 5 on Linux: the frame comes first),
/// one request at a time; a new request replaces
/// one not yet started (only the next frame's forecast is ever worth making).
class ForecastWorker {
 public:
  explicit ForecastWorker(const ProbabilitySettings& settings);
  ~ForecastWorker();
  ForecastWorker(const ForecastWorker&) = delete;
  ForecastWorker& operator=(const ForecastWorker&) = delete;

  /// Starts the forecast of `frame`, the frame after the newest of `history`. `query`
  /// must stay valid until the forecast is taken or the worker is destroyed and be safe
  /// to call from another thread (ViewPageQuery implementations in lfcvr are).
  void request(std::uint64_t frame, const ViewHistory& history, const ViewPageQuery& query,
               double frame_rate);
  /// Moves the finished forecast of `frame` into `out`; false when it is not finished.
  bool take(std::uint64_t frame, Forecast& out);
  /// Waits until the forecast of `frame` is finished or `until` passes.
  void wait(std::uint64_t frame, std::chrono::steady_clock::time_point until);

  /// The forecast itself, on the calling thread (the worker runs this; tests call it).
  void compute(const ViewHistory& history, const ViewPageQuery& query, double frame_rate,
               Forecast& out);

 private:
  struct Request {
    std::uint64_t frame = 0;
    ViewHistory history;
    const ViewPageQuery* query = nullptr;
    double frame_rate = 25.0;
  };
  void loop();

  ProbabilitySettings settings_;
  double cell_[ViewParams::kCount];
  CellPageCache cells_;
  // Worker-only scratch.
  std::vector<float> weight_;  // per page
  std::vector<ViewParams> views_;
  std::vector<CellPageCache::Key> keys_;
  std::vector<float> set_weight_;
  std::vector<ViewParams> untested_;
  std::vector<std::vector<PageIndex>> tested_;

  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  bool pending_ = false;
  bool busy_ = false;
  Request next_;
  Forecast done_;
  bool has_done_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace lfc
