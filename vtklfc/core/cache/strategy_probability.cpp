#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "vtklfc/core/cache/forecast_worker.h"
#include "vtklfc/core/cache/selection.h"
#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/error.h"

namespace lfc {

namespace {

bool same_view(const ViewParams& a, const ViewParams& b) {
  for (int i = 0; i < ViewParams::kCount; ++i)
    if (a.get(i) != b.get(i)) return false;
  return true;
}

// The eviction rank of a resident page the plan does not score but a frame saw lately
// (keep_seen_frames): above every prefetch page's (tier 0, any probability's bits), below
// every current-tier page's.
constexpr std::uint64_t kSeenRank = 0x7fffffffu;

void check_settings(const ProbabilitySettings& s) {
  LFC_CHECK_MSG(s.future_frames >= 0 && s.future_frames <= 60,
                "probability strategy: future frames n = " << s.future_frames << " (0..60)");
  LFC_CHECK_MSG(s.neighbour_steps >= 0 && s.neighbour_steps <= 60,
                "probability strategy: neighbour steps m = " << s.neighbour_steps << " (0..60)");
  LFC_CHECK_MSG(std::isfinite(s.dead_reckoning_weight) && s.dead_reckoning_weight > 0.0,
                "probability strategy: dead-reckoning weight " << s.dead_reckoning_weight);
  LFC_CHECK_MSG(s.keep_seen_frames >= 0,
                "probability strategy: keep seen frames " << s.keep_seen_frames << " (>= 0)");
  for (int i = 0; i < ViewParams::kCount; ++i) {
    LFC_CHECK_MSG(std::isfinite(s.step[i]) && s.step[i] >= 0.0,
                  "probability strategy: step of " << ViewParams::name(i) << " = " << s.step[i]);
    LFC_CHECK_MSG(std::isfinite(s.neighbour_weight[i]) && s.neighbour_weight[i] >= 0.0,
                  "probability strategy: weight of " << ViewParams::name(i) << " = "
                                                     << s.neighbour_weight[i]);
  }
}

/// Camera holding `page`, starting from a guess (pages arrive sorted, so the guess is
/// almost always right or the next camera).
std::uint32_t camera_of(const PageLayout& layout, PageIndex page, std::uint32_t guess) {
  const auto& cams = layout.cameras();
  if (guess < cams.size()) {
    const CameraPages& c = cams[guess];
    if (page >= c.first_page && page < c.first_page + c.page_count()) return guess;
  }
  const auto it =
      std::upper_bound(cams.begin(), cams.end(), page,
                       [](PageIndex p, const CameraPages& c) { return p < c.first_page; });
  return std::uint32_t(std::distance(cams.begin(), it) - 1);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ProbabilityStrategy::ProbabilityStrategy(const ProbabilitySettings& settings, Unit unit,
                                         const char* name)
    : settings_(settings), unit_(unit), name_(name) {
  check_settings(settings_);
  LFC_CHECK_MSG(!settings_.plan_ahead || unit_ == Unit::Page,
                name_ << ": planning ahead is for the page unit");
  if (settings_.plan_ahead) {
    worker_ = std::make_unique<ForecastWorker>(settings_);
    forecast_ = std::make_unique<Forecast>();
  }
}

ProbabilityStrategy::~ProbabilityStrategy() = default;

void ProbabilityStrategy::await_forecast(std::chrono::steady_clock::time_point until) {
  if (worker_) worker_->wait(frames_planned_ + 1, until);
}

void ProbabilityStrategy::plan_with_forecast(const StrategyInput& in, CachePlan& plan) {
  const std::uint64_t frame = ++frames_planned_;
  // Frame 1 has no forecast: nothing was known before it.
  if (!worker_->take(frame, *forecast_)) {
    fallback_.plan(in, plan);  // lru: this frame's misses, heaviest first
    plan.forecast_late = frame > 1;
  } else {
    plan.clear();
    const auto t0 = std::chrono::steady_clock::now();
    begin(in);
    add_pages(*in.current_pages, float(settings_.dead_reckoning_weight), true);
    Score* const score = score_.data();
    for (std::size_t i = 0; i < forecast_->pages.size(); ++i) {
      const PageIndex p = forecast_->pages[i];
      Score& sc = score[p];
      if ((sc.stamp >> 1) != epoch_) {
        sc = Score{forecast_->weights[i], epoch_ << 1};
        scored_.push_back(p);
      } else {
        sc.prob += forecast_->weights[i];
      }
    }
    normalize_and_expand(in.query->layout());
    plan.integrate_ms = ms_since(t0);
    weight_starved_tier(in, plan);
    select(in, plan);
    plan.forecast_used = true;
    plan.forecast_ms = forecast_->ms;
    plan.forecast_page_tests = forecast_->page_tests;
    plan.forecast_cell_hits = forecast_->cell_hits;
  }
  // The next frame's forecast is requested at end_frame and runs while the frame renders.
  last_in_ = in;
  request_due_ = true;
}

void ProbabilityStrategy::end_frame() {
  if (!worker_ || !request_due_) return;
  request_due_ = false;
  // Per-page buffers are sized here, outside the frame's timed parts: at 10^6 pages the
  // first merge otherwise spends ~28 ms allocating them on the critical path.
  size_buffers(last_in_);
  worker_->request(frames_planned_ + 1, *last_in_.history, *last_in_.query, last_in_.frame_rate);
}

float ProbabilityStrategy::probability(PageIndex page) const {
  if (page >= score_.size() || (score_[page].stamp >> 1) != epoch_) return 0.f;
  return score_[page].prob;
}

bool ProbabilityStrategy::in_current_tier(PageIndex page) const {
  return page < score_.size() && (score_[page].stamp >> 1) == epoch_ && (score_[page].stamp & 1u);
}

std::uint32_t ProbabilityStrategy::rank_bits(PageIndex page) const {
  const Score& sc = score_[page];
  if ((sc.stamp >> 1) != epoch_) return 0;
  std::uint32_t bits;
  std::memcpy(&bits, &sc.prob, sizeof bits);  // non-negative floats order as integers
  return ((sc.stamp & 1u) << 31) | (bits & 0x7fffffffu);
}

void ProbabilityStrategy::size_buffers(const StrategyInput& in) {
  const PageIndex pages = in.cache->page_count();
  const std::size_t cams = in.query->layout().camera_count();
  // Epochs live in 31 bits (stamp = epoch << 1 | tier); on wrap, or a new light field,
  // every stamp is reset so none can alias the new epoch.
  if (score_.size() != pages || cam_stamp_.size() != cams || epoch_ >= 0x7fffffffu) {
    score_.assign(pages, Score{0.f, 0u});
    cam_prob_.assign(cams, 0.f);
    cam_stamp_.assign(cams, 0u);
    slot_stamp_.assign(slot_stamp_.size(), 0u);
    epoch_ = 0;
  }
  if (slot_stamp_.size() != std::size_t(in.cache->slot_count())) {
    slot_stamp_.assign(std::size_t(in.cache->slot_count()), 0u);
    slot_rank_.assign(std::size_t(in.cache->slot_count()), 0u);
  }
}

void ProbabilityStrategy::begin(const StrategyInput& in) {
  size_buffers(in);
  ++epoch_;
  scored_.clear();
  cams_.clear();
  views_.clear();
  queued_.clear();
}

void ProbabilityStrategy::add_pages(const std::vector<PageIndex>& pages, float weight,
                                    bool current) {
  const std::uint32_t fresh = (epoch_ << 1) | (current ? 1u : 0u);
  Score* const score = score_.data();
  for (const PageIndex p : pages) {
    Score& sc = score[p];
    if ((sc.stamp >> 1) != epoch_) {
      sc.stamp = fresh;
      sc.prob = weight;
      scored_.push_back(p);
    } else {
      sc.prob += weight;
      sc.stamp |= fresh & 1u;
    }
  }
}

void ProbabilityStrategy::add_cameras(const PageLayout& layout, const std::vector<PageIndex>& pages,
                                      float weight, bool current) {
  std::uint32_t cam = std::numeric_limits<std::uint32_t>::max(), last = cam;
  for (const PageIndex p : pages) {
    cam = camera_of(layout, p, cam);
    if (cam == last) continue;  // each camera counts once per parameter set
    last = cam;
    const std::uint32_t s = cam_stamp_[cam];
    if ((s >> 1) != epoch_) {
      cam_stamp_[cam] = (epoch_ << 1) | (current ? 1u : 0u);
      cam_prob_[cam] = weight;
      cams_.push_back(cam);
    } else {
      cam_prob_[cam] += weight;
      if (current) cam_stamp_[cam] = s | 1u;
    }
  }
}

void ProbabilityStrategy::queue(const StrategyInput& in, const ViewParams& view, float weight) {
  // The current view's pages are known; a repeat of the set tested just before (e.g. a
  // prediction while the camera rests) reuses its answer, as testing them in turn would.
  if (same_view(view, in.history->back().view)) {
    queued_.push_back({weight, -1});
    return;
  }
  if (views_.empty() || !same_view(view, views_.back())) views_.push_back(view);
  queued_.push_back({weight, int(views_.size()) - 1});
}

void ProbabilityStrategy::test_and_add(const StrategyInput& in, CachePlan& plan) {
  if (!views_.empty()) {
    if (tested_.size() < views_.size()) tested_.resize(views_.size());
    const auto t0 = std::chrono::steady_clock::now();
    in.query->pages_for_views(views_.data(), views_.size(), tested_.data());
    plan.page_test_ms += ms_since(t0);
    plan.page_tests += std::uint32_t(views_.size());
  }
  for (const Queued& q : queued_) {
    const std::vector<PageIndex>& pages =
        q.view < 0 ? *in.current_pages : tested_[std::size_t(q.view)];
    if (unit_ == Unit::Page)
      add_pages(pages, q.weight, false);
    else
      add_cameras(in.query->layout(), pages, q.weight, false);
  }
}

void ProbabilityStrategy::normalize_and_expand(const PageLayout& layout) {
  if (unit_ == Unit::Page) {
    double total = 0.0;
    for (const PageIndex p : scored_) total += score_[p].prob;
    if (total > 0.0) {
      const float inv = float(1.0 / total);
      for (const PageIndex p : scored_) score_[p].prob *= inv;
    }
    return;
  }
  double total = 0.0;
  for (const std::uint32_t c : cams_) total += cam_prob_[c];
  const float inv = total > 0.0 ? float(1.0 / total) : 1.f;
  // Whole camera images are the unit: every page of a scored camera carries its camera's
  // probability and tier.
  for (const std::uint32_t c : cams_) {
    cam_prob_[c] *= inv;
    const CameraPages& cp = layout.camera(c);
    const std::uint32_t stamp = (epoch_ << 1) | (cam_stamp_[c] & 1u);
    for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p) {
      score_[p] = Score{cam_prob_[c], stamp};
      scored_.push_back(p);
    }
  }
}

void ProbabilityStrategy::weight_starved_tier(const StrategyInput& in, CachePlan& plan) {
  const PageCache& cache = *in.cache;
  missing_current_.clear();
  for (const PageIndex p : *in.current_pages)
    if (cache.state(p) == CacheState::NotResident) missing_current_.push_back(p);
  if (missing_current_.size() <= std::min(in.max_loads, std::size_t(cache.slot_count()))) return;
  const auto t0 = std::chrono::steady_clock::now();
  in.query->page_ray_weights(in.history->back().view, missing_current_, ray_weight_);
  double tier = 0.0, rays = 0.0;
  for (std::size_t i = 0; i < missing_current_.size(); ++i) {
    tier += score_[missing_current_[i]].prob;
    rays += ray_weight_[i];
  }
  if (rays > 0.0)
    for (std::size_t i = 0; i < missing_current_.size(); ++i)
      score_[missing_current_[i]].prob = float(tier * ray_weight_[i] / rays);
  plan.integrate_ms += ms_since(t0);
}

void ProbabilityStrategy::select(const StrategyInput& in, CachePlan& plan) {
  const PageCache& cache = *in.cache;
  const std::size_t limit =
      std::min({scored_.size(), in.max_loads, std::size_t(cache.slot_count())});
  if (limit == 0) return;
  // Candidates: the `limit` best non-resident scored pages, best first (partial selection).
  const auto higher = [](const Ranked& a, const Ranked& b) { return a.key > b.key; };
  auto best = first_k(cand_, limit, scored_.size(), higher);
  for (const PageIndex p : scored_)
    if (cache.state(p) == CacheState::NotResident)
      best.offer({(std::uint64_t(rank_bits(p)) << 32) | (0xffffffffu - p), p});
  best.finish();
  const std::size_t loads = cand_.size();
  const std::size_t free = std::size_t(cache.free_slot_count());
  std::size_t need = loads > free ? loads - free : 0;
  victims_.clear();
  if (need > 0) {
    // Rank of every resident slot: its page's (tier, probability) this frame, 0 when
    // unscored; equal ranks fall back to LRU order, then slot order.
    for (const PageIndex p : scored_) {
      const std::int32_t s = cache.table_entry(p);
      if (s >= 0) {
        slot_rank_[std::size_t(s)] = rank_bits(p);
        slot_stamp_[std::size_t(s)] = epoch_;
      }
    }
    const auto lower = [](const Ranked& a, const Ranked& b) {
      return a.key < b.key || (a.key == b.key && a.id < b.id);
    };
    auto worst = first_k(victims_, need, std::size_t(cache.used_slot_count()), lower);
    const std::uint64_t keep = std::uint64_t(settings_.keep_seen_frames);
    for (std::int32_t s = 0; s < cache.slot_count(); ++s) {
      if (!cache.slot_resident(s)) continue;
      // Unscored: rank 0, or, seen within keep_seen_frames, the top of the prefetch tier
      // (only a current-tier load, which ranks above it, trades up against it).
      const bool seen = cache.frame() - cache.slot_last_use(s) < keep;
      const std::uint64_t r = slot_stamp_[std::size_t(s)] == epoch_ ? slot_rank_[std::size_t(s)]
                              : seen                                ? kSeenRank
                                                                    : 0;
      const std::uint64_t use = std::min<std::uint64_t>(cache.slot_last_use(s), 0xffffffffu);
      worst.offer({(r << 32) | use, std::uint32_t(s)});
    }
    worst.finish();
    need = victims_.size();
  }
  // Free slots first; beyond them each load must displace a strictly less probable page.
  // Both lists are sorted, so the first pair that does not trade up ends the plan.
  std::size_t accepted = std::min(loads, free), evicted = 0;
  while (accepted < loads && evicted < need &&
         (cand_[accepted].key >> 32) > (victims_[evicted].key >> 32)) {
    ++accepted;
    ++evicted;
  }
  plan.loads.reserve(accepted);
  for (std::size_t i = 0; i < accepted; ++i) {
    plan.loads.push_back(cand_[i].id);
    plan.load_priority.push_back(score_[cand_[i].id].prob);
  }
  for (std::size_t i = 0; i < evicted; ++i)
    plan.evictions.push_back(cache.slot_page(std::int32_t(victims_[i].id)));
}

void ProbabilityStrategy::plan(const StrategyInput& in, CachePlan& plan) {
  if (worker_) {
    plan_with_forecast(in, plan);
    return;
  }
  plan.clear();
  const auto t0 = std::chrono::steady_clock::now();
  begin(in);
  const PageLayout& layout = in.query->layout();
  const ViewParams& current = in.history->back().view;
  const float wdr = float(settings_.dead_reckoning_weight);

  // f = 0: the current parameter set, p = 1; its pages (cameras) form the top tier.
  if (unit_ == Unit::Page)
    add_pages(*in.current_pages, wdr, true);
  else
    add_cameras(layout, *in.current_pages, wdr, true);

  // f = 1..n: dead-reckoned parameter sets, p(f) = 1/2^f, t_f = f / frame rate.
  const int n = settings_.future_frames;
  if (n > 0) {
    ParamMotion motion[ViewParams::kCount];
    estimate_motion(*in.history, motion);
    for (int f = 1; f <= n; ++f) {
      queue(in, extrapolate(motion, double(f) / in.frame_rate), wdr * std::ldexp(1.f, -f));
    }
  }
  // Parameter neighbourhood of the current set: +-k steps, p = 1/2^|k| (page mode only).
  if (unit_ == Unit::Page) {
    for (int i = 0; i < ViewParams::kCount; ++i) {
      const double w = settings_.neighbour_weight[i], step = settings_.step[i];
      if (w <= 0.0 || step <= 0.0) continue;
      for (int k = 1; k <= settings_.neighbour_steps; ++k) {
        for (const int sign : {-1, 1}) {
          const ViewParams v = offset_param(current, i, sign * k * step);
          if (v.get(i) == current.get(i)) continue;  // clamped onto the current value
          queue(in, v, float(w) * std::ldexp(1.f, -k));
        }
      }
    }
  }
  // All parameter sets are page-tested at once (the query may run them concurrently), then
  // added in the order above.
  test_and_add(in, plan);
  normalize_and_expand(layout);
  plan.integrate_ms = std::max(0.0, ms_since(t0) - plan.page_test_ms);
  if (unit_ == Unit::Page) weight_starved_tier(in, plan);
  select(in, plan);
}

}  // namespace lfc
