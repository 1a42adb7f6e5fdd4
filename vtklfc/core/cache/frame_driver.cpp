#include "vtklfc/core/cache/frame_driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {
using Clock = std::chrono::steady_clock;
double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
// Pages copied between two clock checks under a wall-clock budget: small enough to stop
// close to the deadline, large enough that reading the clock costs nothing.
constexpr std::size_t kClockBatch = 8;
}  // namespace

CacheFrameDriver::CacheFrameDriver(PageCache& cache, const ViewPageQuery& query,
                                   CacheStrategy& strategy, const Budget& budget, double frame_rate,
                                   SlotUploader* uploader)
    : cache_(cache),
      query_(query),
      strategy_(strategy),
      budget_(budget),
      frame_rate_(frame_rate),
      uploader_(uploader),
      history_(4) {
  if (query.layout().page_count() != cache.page_count() ||
      query.layout().page_size() != cache.page_size())
    throw Error("cache frame driver: the page query's layout does not match the cache");
  if (!(frame_rate > 0.0) || !std::isfinite(frame_rate))
    throw Error("cache frame driver: frame rate must be positive");
  if (!(budget.amount >= 0.0) || !std::isfinite(budget.amount))
    throw Error("cache frame driver: budget must be a non-negative number");
}

std::size_t CacheFrameDriver::max_loads_hint() const {
  const std::size_t slots = std::size_t(cache_.slot_count());
  std::size_t loads = slots;
  if (budget_.deterministic()) {
    loads = std::min(budget_.page_limit(cache_.page_bytes()), slots);
  } else if (ms_per_page_ > 0.0) {
    // Wall clock: plan a margin beyond what the measured copy rate lets the frame upload.
    const double est = budget_.amount / ms_per_page_ * 1.5 + 64.0;
    loads = est >= double(slots) ? slots : std::size_t(est);
  }
  // The idle-time renderer's queue comes from the same ranking, past this frame's loads.
  return loads + extra_plan_;
}

void CacheFrameDriver::set_render_source(const PageSource* source, std::size_t extra_plan) {
  render_source_ = source;
  extra_plan_ = source ? extra_plan : 0;
}

void CacheFrameDriver::page_rendered_empty(PageIndex page) {
  if (cache_.state(page) == CacheState::NotResident) cache_.mark_empty(page);
}

std::size_t CacheFrameDriver::load_outside_frame(const PageIndex* pages, std::size_t count) {
  std::size_t loaded = 0;
  batch_.clear();
  for (std::size_t i = 0; i < count; ++i) {
    const PageIndex p = pages[i];
    if (cache_.state(p) != CacheState::NotResident) continue;
    if (render_source_ && !render_source_->page_rendered(p)) continue;
    std::int32_t slot = cache_.start_load(p, 0.f);
    while (slot < 0 && idle_victim_ < plan_.evictions.size()) {
      const PageIndex v = plan_.evictions[idle_victim_++];
      if (cache_.state(v) != CacheState::Resident) continue;
      if (std::binary_search(current_.begin(), current_.end(), v)) continue;
      cache_.evict(v);
      slot = cache_.start_load(p, 0.f);
    }
    if (slot < 0) break;
    batch_.push_back({p, slot});
  }
  if (uploader_ && !batch_.empty()) {
    try {
      uploader_->upload(batch_.data(), batch_.size());
    } catch (...) {
      for (const SlotAssignment& a : batch_) cache_.abort_load(a.page);
      throw;
    }
  }
  for (const SlotAssignment& a : batch_) {
    cache_.commit_load(a.page);
    ++loaded;
  }
  return loaded;
}

const FrameReport& CacheFrameDriver::step(double time_s, const ViewParams& view) {
  if (!history_.empty() && !(time_s > history_.back().time_s))
    throw Error("cache frame driver: frame times must increase");
  // Idle time before the frame (paced replay): a strategy planning ahead may finish its
  // forecast. Not the frame's time: its clock starts after.
  double waited_ms = 0.0;
  if (pacing_ && !history_.empty()) {
    const double interval_ms = std::min((time_s - last_time_s_) * 1e3, 1e3);  // a pause: 1 s
    const Clock::time_point due =
        last_start_ + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double, std::milli>(interval_ms));
    const Clock::time_point before = Clock::now();
    if (due > before) {
      strategy_.await_forecast(due);
      waited_ms = ms_between(before, Clock::now());
    }
  }
  const Clock::time_point start = Clock::now();
  last_start_ = start;
  last_time_s_ = time_s;
  ++frame_;
  report_ = FrameReport{};
  report_.frame = frame_;
  report_.forecast_wait_ms = waited_ms;
  cache_.begin_frame(frame_);
  history_.push(time_s, view);

  // 1. Which pages the current view reads (shared with the renderer).
  query_.pages_for_view(view, current_);
  const Clock::time_point tested = Clock::now();
  report_.page_test_ms = ms_between(start, tested);
  report_.page_tests = 1;
  report_.required = std::uint32_t(current_.size());

  // 2. The strategy's plan (pure: reads the cache, changes nothing).
  StrategyInput in;
  in.history = &history_;
  in.query = &query_;
  in.cache = &cache_;
  in.current_pages = &current_;
  in.max_loads = max_loads_hint();
  in.frame_rate = frame_rate_;
  strategy_.plan(in, plan_);
  const Clock::time_point planned = Clock::now();
  report_.page_tests += plan_.page_tests;
  report_.page_test_ms += plan_.page_test_ms;
  report_.integrate_ms = plan_.integrate_ms;
  report_.select_ms =
      std::max(0.0, ms_between(tested, planned) - plan_.page_test_ms - plan_.integrate_ms);
  report_.planned = std::uint32_t(plan_.loads.size());
  report_.forecast_used = plan_.forecast_used;
  report_.forecast_late = plan_.forecast_late;
  report_.forecast_ms = plan_.forecast_ms;

  // 3. Evictions and loads under the budget.
  if (plan_.evict_all) cache_.evict_all();
  unrendered_.clear();
  idle_victim_ = 0;
  for (std::size_t i = 0; i < plan_.loads.size(); ++i) {
    const PageIndex p = plan_.loads[i];
    if (render_source_ && !render_source_->page_rendered(p)) {
      unrendered_.push_back(p);
      continue;
    }
    cache_.enqueue(p);
  }
  report_.not_rendered = std::uint32_t(unrendered_.size());
  const std::size_t limit = budget_.page_limit(cache_.page_bytes());
  const bool clocked = !budget_.deterministic();
  // Compared in double milliseconds since the frame's start, measured plus the modelled
  // transfers: no time_point arithmetic that a budget of 1e13 ms could overflow.
  double modelled_ms = 0.0;
  const auto out_of_time = [&] {
    return clocked && ms_between(start, Clock::now()) + modelled_ms >= budget_.amount;
  };
  std::size_t next_victim = 0, started = 0, load_index = 0;
  bool stop = false;
  while (!stop) {
    if (out_of_time()) break;
    batch_.clear();
    const std::size_t batch_cap = clocked ? kClockBatch : std::numeric_limits<std::size_t>::max();
    while (batch_.size() < batch_cap && started < limit) {
      const PageIndex p = cache_.pop_queued();
      if (p == kNoPage) {
        stop = true;
        break;
      }
      // Priority of p: loads were enqueued in plan order, so walk the plan alongside.
      float priority = 0.f;
      while (load_index < plan_.loads.size() && plan_.loads[load_index] != p) ++load_index;
      if (load_index < plan_.loads.size() && load_index < plan_.load_priority.size())
        priority = plan_.load_priority[load_index];
      std::int32_t slot = cache_.start_load(p, priority);
      while (slot < 0 && next_victim < plan_.evictions.size()) {
        const PageIndex v = plan_.evictions[next_victim++];
        if (cache_.state(v) != CacheState::Resident) continue;
        cache_.evict(v);
        slot = cache_.start_load(p, priority);
      }
      if (slot < 0) {  // no room the plan allows: the rest stays missing this frame
        stop = true;
        break;
      }
      batch_.push_back({p, slot});
      ++started;
    }
    if (started >= limit) stop = true;
    if (uploader_ && !batch_.empty()) {
      try {
        uploader_->upload(batch_.data(), batch_.size());
      } catch (...) {
        // A failed copy must not leave slots LOADING forever: give them back, drop the
        // queue, and let the error through (the cache stays consistent).
        for (const SlotAssignment& a : batch_) cache_.abort_load(a.page);
        cache_.cancel_queued();
        throw;
      }
    }
    for (const SlotAssignment& a : batch_) cache_.commit_load(a.page);
    modelled_ms += upload_cost_.batch_ms(batch_.size(), cache_.page_bytes());
  }
  cache_.cancel_queued();
  report_.loaded = std::uint32_t(started);
  report_.evicted = std::uint32_t(cache_.transfers().evictions.size());

  const Clock::time_point done = Clock::now();
  report_.modelled_upload_ms = modelled_ms;
  report_.upload_ms = ms_between(planned, done) + modelled_ms;

  // 4. What the renderer reads this frame: hits (resident and not uploaded this frame:
  // uploads stamp the slot with this frame, reads are stamped only here), missing pages,
  // LRU stamps.
  for (const PageIndex p : current_) {
    const CacheState s = cache_.state(p);
    if (s == CacheState::Resident) {
      if (cache_.slot_last_use(cache_.table_entry(p)) != frame_) ++report_.hits;
      cache_.touch(p);
    } else if (s == CacheState::Empty) {
      ++report_.required_empty;
    } else {
      ++report_.missing;
    }
  }
  if (started > 0) {
    const double per_page = report_.upload_ms / double(started);
    ms_per_page_ = ms_per_page_ > 0.0 ? 0.8 * ms_per_page_ + 0.2 * per_page : per_page;
  }
  strategy_.end_frame();  // outside the frame's timed parts
  return report_;
}

}  // namespace lfc
