#include "vtklfc/core/cache/forecast_worker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <utility>

#include "vtklfc/core/error.h"

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace lfc {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

bool CellPageCache::Key::operator==(const Key& o) const {
  return std::memcmp(c, o.c, sizeof c) == 0;
}

std::size_t CellPageCache::Hash::operator()(const Key& k) const {
  std::uint64_t h = 1469598103934665603ull;
  for (const std::int64_t v : k.c) h = (h ^ std::uint64_t(v)) * 1099511628211ull;
  return std::size_t(h ^ (h >> 29));
}

CellPageCache::Key CellPageCache::key_of(const ViewParams& view,
                                         const double cell[ViewParams::kCount],
                                         ViewParams& centre) {
  Key k{};
  centre = view;
  for (int i = 0; i < ViewParams::kCount; ++i) {
    if (!(cell[i] > 0.0)) {
      std::int64_t bits;
      const double v = view.get(i);
      std::memcpy(&bits, &v, sizeof bits);  // not snapped: the exact value is the cell
      k.c[i] = bits;
      continue;
    }
    const double q = std::round(view.get(i) / cell[i]);
    k.c[i] = std::int64_t(std::clamp(q, -1e15, 1e15));
    centre.set(i, double(k.c[i]) * cell[i]);
  }
  clamp_view(centre);
  return k;
}

const std::vector<PageIndex>* CellPageCache::find(const Key& key) {
  const auto it = map_.find(key);
  if (it == map_.end()) return nullptr;
  order_.splice(order_.begin(), order_, it->second.age);
  return &it->second.pages;
}

void CellPageCache::insert(const Key& key, std::vector<PageIndex> pages) {
  if (map_.count(key)) return;
  while (map_.size() >= capacity_) {
    map_.erase(order_.back());
    order_.pop_back();
  }
  order_.push_front(key);
  map_.emplace(key, Entry{std::move(pages), order_.begin()});
}

ForecastWorker::ForecastWorker(const ProbabilitySettings& settings)
    : settings_(settings), cells_(std::size_t(std::max(1, settings.forecast_cells))) {
  for (int i = 0; i < ViewParams::kCount; ++i) cell_[i] = settings_.step[i];
  thread_ = std::thread([this] { loop(); });
}

ForecastWorker::~ForecastWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void ForecastWorker::request(std::uint64_t frame, const ViewHistory& history,
                             const ViewPageQuery& query, double frame_rate) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    next_.frame = frame;
    next_.history = history;
    next_.query = &query;
    next_.frame_rate = frame_rate;
    pending_ = true;
  }
  cv_.notify_all();
}

bool ForecastWorker::take(std::uint64_t frame, Forecast& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  if (!has_done_ || done_.frame != frame) return false;
  std::swap(out, done_);
  has_done_ = false;
  return true;
}

void ForecastWorker::wait(std::uint64_t frame, std::chrono::steady_clock::time_point until) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_until(lock, until, [&] {
    return error_ || (has_done_ && done_.frame == frame) ||
           (!busy_ && !(pending_ && next_.frame == frame));  // nothing coming for it
  });
}

void ForecastWorker::loop() {
#ifdef __linux__
  // Background work: below the frame's threads when the cores are busy (Linux nice values
  // are per thread; failure only means equal priority).
  (void)setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 5);
#endif
  Forecast work;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || pending_; });
    if (stop_) return;
    Request r = std::move(next_);
    pending_ = false;
    busy_ = true;
    lock.unlock();
    std::exception_ptr failed;
    try {
      compute(r.history, *r.query, r.frame_rate, work);
      work.frame = r.frame;
    } catch (...) {
      failed = std::current_exception();
    }
    lock.lock();
    busy_ = false;
    if (failed) {
      error_ = failed;
    } else {
      std::swap(done_, work);
      has_done_ = true;
    }
    cv_.notify_all();
  }
}

void ForecastWorker::compute(const ViewHistory& history, const ViewPageQuery& query,
                             double frame_rate, Forecast& out) {
  const auto t0 = std::chrono::steady_clock::now();
  out.pages.clear();
  out.weights.clear();
  out.page_tests = out.cell_hits = 0;
  views_.clear();
  set_weight_.clear();
  if (history.empty()) {
    out.ms = ms_since(t0);
    return;
  }
  ParamMotion motion[ViewParams::kCount];
  estimate_motion(history, motion);
  const double dt = 1.0 / frame_rate;
  const float wdr = float(settings_.dead_reckoning_weight);
  // The coming frame (f = 1 from the newest history frame) stands where the synchronous
  // strategy has its current view: its neighbourhood, then f = 2..n+1 with the weights the
  // synchronous strategy gives f = 1..n. The frame's real pages are added when it starts.
  const ViewParams centre = extrapolate(motion, dt);
  ViewParams snapped;
  (void)CellPageCache::key_of(centre, cell_, snapped);
  for (int f = 2; f <= settings_.future_frames + 1; ++f) {
    views_.push_back(extrapolate(motion, f * dt));
    set_weight_.push_back(wdr * std::ldexp(1.f, -(f - 1)));
  }
  for (int i = 0; i < ViewParams::kCount; ++i) {
    const double w = settings_.neighbour_weight[i], step = settings_.step[i];
    if (w <= 0.0 || step <= 0.0) continue;
    for (int k = 1; k <= settings_.neighbour_steps; ++k) {
      for (const int sign : {-1, 1}) {
        const ViewParams v = offset_param(snapped, i, sign * k * step);
        if (v.get(i) == snapped.get(i)) continue;  // clamped onto the centre
        views_.push_back(v);
        set_weight_.push_back(float(w) * std::ldexp(1.f, -k));
      }
    }
  }
  // Cells: cached answers, the rest page-tested in one batch.
  keys_.resize(views_.size());
  untested_.clear();
  std::vector<int> slot(views_.size(), -1);  // index into tested_ for the untested
  for (std::size_t s = 0; s < views_.size(); ++s) {
    ViewParams c;
    keys_[s] = CellPageCache::key_of(views_[s], cell_, c);
    if (cells_.find(keys_[s])) {
      ++out.cell_hits;
      continue;
    }
    bool repeat = false;  // the same cell twice in this frame: test it once
    for (std::size_t e = 0; e < s && !repeat; ++e)
      if (slot[e] >= 0 && keys_[e] == keys_[s]) slot[s] = slot[e], repeat = true;
    if (repeat) continue;
    slot[s] = int(untested_.size());
    untested_.push_back(c);
  }
  if (!untested_.empty()) {
    if (tested_.size() < untested_.size()) tested_.resize(untested_.size());
    // One at a time on this thread, not the query's pool: the worker takes one core and
    // leaves the others to the frame's critical path.
    for (std::size_t u = 0; u < untested_.size(); ++u)
      query.pages_for_view(untested_[u], tested_[u]);
    out.page_tests = std::uint32_t(untested_.size());
  }
  weight_.resize(query.layout().page_count(), 0.f);
  for (std::size_t s = 0; s < views_.size(); ++s) {
    const std::vector<PageIndex>& pages =
        slot[s] >= 0 ? tested_[std::size_t(slot[s])] : *cells_.find(keys_[s]);
    for (const PageIndex p : pages) {
      if (weight_[p] == 0.f) out.pages.push_back(p);
      weight_[p] += set_weight_[s];
    }
  }
  out.weights.reserve(out.pages.size());
  for (const PageIndex p : out.pages) {
    out.weights.push_back(weight_[p]);
    weight_[p] = 0.f;
  }
  for (std::size_t s = 0; s < views_.size(); ++s)
    if (slot[s] >= 0) cells_.insert(keys_[s], tested_[std::size_t(slot[s])]);
  out.ms = ms_since(t0);
}

}  // namespace lfc
