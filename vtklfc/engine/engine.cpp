#include "vtklfc/engine/engine.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>
#include <utility>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/depth_render.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/engine/view_check.h"

namespace lfc::engine {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

const char* to_string(PreviewMode m) {
  switch (m) {
    case PreviewMode::Auto:
      return "auto";
    case PreviewMode::Always:
      return "always";
    case PreviewMode::Never:
      return "never";
  }
  return "?";
}

PreviewMode parse_preview_mode(const std::string& s) {
  if (s == "auto") return PreviewMode::Auto;
  if (s == "always") return PreviewMode::Always;
  if (s == "never") return PreviewMode::Never;
  throw Error("preview mode must be auto, always or never, got '" + s + "'");
}

double FrameResult::source_fraction(CompositorSource s) const {
  const std::uint64_t shown = counts.total() - counts[CompositorSource::None];
  return shown ? double(counts[s]) / double(shown) : 0.0;
}

IdleResult& IdleResult::operator+=(const IdleResult& o) {
  fallback_images += o.fallback_images;
  depth_images += o.depth_images;
  pages_rendered += o.pages_rendered;
  pages_stored += o.pages_stored;
  pages_empty += o.pages_empty;
  pages_loaded += o.pages_loaded;
  renders += o.renders;
  full_frame_rendered = full_frame_rendered || o.full_frame_rendered;
  clock_ms += o.clock_ms;
  wall_ms += o.wall_ms;
  return *this;
}

Engine::Engine(LightField lf, VolumeRenderer& renderer, const EngineSettings& settings,
               PageStore* seed, FallbackLightField* seed_fallback)
    : lf_(std::move(lf)), renderer_(renderer), settings_(settings), source_(store_) {
  if (settings_.width < 1 || settings_.height < 1)
    throw Error("engine: the viewport must be at least 1 x 1 pixels, got " +
                std::to_string(settings_.width) + " x " + std::to_string(settings_.height));
  if (!(settings_.frame_rate > 0.0) || !std::isfinite(settings_.frame_rate))
    throw Error("engine: the frame rate must be a positive number");
  if (!(settings_.preview_lod >= 1.0) || settings_.preview_lod > 16.0)
    throw Error("engine: the preview level of detail must be 1 to 16");
  const SpreadBlend& b = settings_.spread_blend;
  if (!std::isfinite(b.lo) || !std::isfinite(b.hi) || b.lo < 0.f || b.hi > 255.f ||
      !(settings_.uncertain_share >= 0.0 && settings_.uncertain_share <= 1.0))
    throw Error("engine: the spread blend must lie in 0 to 255 (byte units) and the uncertain "
                "share in 0 to 1");
  if (settings_.max_batch_pages < 1) settings_.max_batch_pages = 1;
  store_ = PageStore(lf_.layout());
  if (seed) {
    if (seed->layout().page_count() != lf_.layout().page_count() ||
        seed->page_size() != lf_.page_size())
      throw Error("engine: the seed page store does not match the light field's pages");
    store_ = std::move(*seed);
  }
  fallback_ = FallbackLightField(lf_);
  if (seed_fallback) {
    if (seed_fallback->camera_count() != lf_.image_count() ||
        seed_fallback->factor() != lf_.fallback_factor())
      throw Error("engine: the seed fallback light field does not match the light field");
    fallback_ = std::move(*seed_fallback);
  }
  if (settings_.depth_factor > 0) {
    if (renderer_.can_render_depth(&depth_note_)) {
      // Ranges first (the box's: what any layer can hold), so page testing covers the
      // layers as they arrive; the backend's device copy of the cameras includes them.
      set_box_depth_ranges(lf_);
      const std::uint32_t planes =
          settings_.depth_quartiles ? DepthField::kPlanesWithQuartiles : 1u;
      if (fallback_.depth().empty() || fallback_.depth().factor() != settings_.depth_factor ||
          fallback_.depth().planes() != planes ||
          fallback_.depth().camera_count() != lf_.image_count())
        fallback_.set_depth(DepthField(lf_, settings_.depth_factor, planes));
      depth_note_.clear();
    }
  } else {
    depth_note_ = "depth layers off";
    fallback_.set_depth(DepthField());
  }
  backend_ = make_backend(settings_.backend, lf_, fallback_, settings_, &backend_note_);
  const std::uint64_t page_bytes = std::uint64_t(lf_.page_size()) * lf_.page_size() * 4u;
  const std::uint64_t all_pages = page_bytes * lf_.layout().page_count();
  const std::uint64_t want = std::min(settings_.cache_bytes, all_pages);
  cache_ = std::make_unique<PageCache>(lf_.layout().page_count(), lf_.page_size(),
                                       backend_->cache_capacity(want));
  backend_->attach(*cache_, source_);
  query_ = backend_->make_page_query(settings_.width, settings_.height, settings_.page_test_tile,
                                     settings_.threads);
  strategy_ = make_strategy(settings_.strategy, settings_.strategy_settings);
  driver_ = std::make_unique<CacheFrameDriver>(*cache_, *query_, *strategy_,
                                               settings_.upload_budget, settings_.frame_rate,
                                               &backend_->uploader());
  driver_->set_render_source(&source_, settings_.idle_queue);
  lods_ = make_source_lods(double(lf_.fallback_factor()), settings_.preview_lod);
  if (settings_.depth_in_background && !fallback_.depth().empty() &&
      !fallback_.depth().complete()) {
    auto source = renderer_.depth_layer_source(settings_.depth_factor, settings_.depth_estimate,
                                               fallback_.depth().planes());
    if (source)  // the worker reads lf_, which no longer changes
      depth_worker_ = std::make_unique<DepthWorker>(std::move(source), lf_, fallback_.depth());
  }
}

/// The background renderer of depth layers: one thread, cameras in index order, each
/// finished layer queued for the next idle call (the engine's own thread sets it into the
/// fallback and the backend); stops at the next camera when the engine goes.
struct Engine::DepthWorker {
  std::shared_ptr<const DepthLayerSource> source;
  std::mutex mutex;
  std::vector<std::pair<std::uint32_t, std::vector<float>>> done;
  std::atomic<bool> stop{false};
  std::atomic<bool> finished{false};  // the thread has queued all it will
  std::thread thread;

  DepthWorker(std::shared_ptr<const DepthLayerSource> s, const LightField& lf,
              const DepthField& field)
      : source(std::move(s)) {
    std::vector<std::uint32_t> todo, sizes;
    for (std::uint32_t k = 0; k < lf.image_count(); ++k)
      if (!field.has_image(k)) {
        todo.push_back(k);
        sizes.push_back(field.width(k));
        sizes.push_back(field.height(k));
      }
    thread = std::thread([this, &lf, todo, sizes] {
      for (std::size_t i = 0; i < todo.size() && !stop; ++i) {
        std::vector<float> depth;
        try {
          source->render(lf, todo[i], sizes[2 * i], sizes[2 * i + 1], depth);
        } catch (...) {
          break;  // the layers stay unrendered: those cameras sample the focal plane
        }
        std::lock_guard<std::mutex> lock(mutex);
        done.emplace_back(todo[i], std::move(depth));
      }
      finished = true;
    });
  }
  ~DepthWorker() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

Engine::~Engine() = default;

void Engine::release_pages(PageStore& store, FallbackLightField& fallback) {
  if (depth_worker_) {
    depth_worker_->stop = true;
    depth_worker_->thread.join();  // then nothing renders into its queue
    IdleResult unused;
    take_depth_layers(unused);
    depth_worker_.reset();
  }
  store = std::move(store_);
  fallback = std::move(fallback_);
}

void Engine::take_depth_layers(IdleResult& r) {
  if (!depth_worker_) return;
  std::vector<std::pair<std::uint32_t, std::vector<float>>> done;
  {
    std::lock_guard<std::mutex> lock(depth_worker_->mutex);
    done.swap(depth_worker_->done);
  }
  for (auto& [k, depth] : done) {
    fallback_.depth().set_image(k, depth.data());
    backend_->fallback_image_updated(fallback_, k);
    ++r.depth_images;
  }
}

ImageRGBA8 VolumeRenderer::render_full_rows(const ViewParams& view, int width, int height, int y0,
                                            int y1) {
  LFC_CHECK_MSG(0 <= y0 && y0 < y1 && y1 <= height, "rows [" << y0 << ", " << y1 << ") of " << height);
  const ImageRGBA8 full = render_full(view, width, height);
  ImageRGBA8 out(width, y1 - y0);
  const std::ptrdiff_t row = std::ptrdiff_t(width) * 4;
  std::copy(full.pixels.begin() + y0 * row, full.pixels.begin() + y1 * row, out.pixels.begin());
  return out;
}

bool Engine::full_frame_valid_for(const ViewParams& view) const {
  return have_full_frame_ && same_view(full_frame_view_, view);
}

const FrameResult& Engine::frame(const ViewParams& view, double time_s, bool use_full_frame) {
  const Clock::time_point t0 = Clock::now();
  if (!std::isfinite(time_s) || (have_view_ && !(time_s > last_time_)))
    throw Error("engine: frame times must be finite and increase (got " + std::to_string(time_s) +
                " s after " + std::to_string(last_time_) + " s)");
  check_view(lf_, view);
  result_ = FrameResult{};
  result_.index = stats_.frames++;
  result_.time_s = time_s;
  result_.view = view;

  // 1. Cache work under the upload budget (page test, plan, loads), the only writer.
  result_.cache = driver_->step(time_s, view);
  backend_->cache_step_done();
  result_.cache_ms = ms_since(t0);
  have_view_ = true;
  last_view_ = view;
  last_time_ = time_s;

  const int w = settings_.width, h = settings_.height;
  const bool full_valid = use_full_frame && full_frame_valid_for(view);
  if (full_valid) {
    // The resting frame wins every pixel: nothing else needs rendering.
    const Clock::time_point tc = Clock::now();
    backend_->compose(&full_frame_, true, nullptr, lods_, settings_.spread_blend, composed_);
    result_.compose_ms = ms_since(tc);
    result_.full_volume_used = true;
    result_.counts = composed_.counts;
    result_.total_ms = ms_since(t0);
    return result_;
  }

  // 2. The light field from the resident pages and the fallback.
  const Clock::time_point tl = Clock::now();
  const LightFieldSummary lfs = backend_->render(view, w, h, driver_->current_pages());
  result_.light_field_ms = ms_since(tl);
  result_.light_field_rendered = true;
  result_.missing_fraction = lfs.missing_fraction();
  result_.uncertain_pixels = lfs.uncertain_pixels;

  // 3. The preview where the light field has no full-resolution page for a pixel, or where
  // its samples disagree (translucent layers it cannot register).
  const bool uncertain =
      settings_.spread_blend.on() &&
      double(lfs.uncertain_pixels) >= settings_.uncertain_share * double(w) * double(h);
  const bool need_preview =
      settings_.preview == PreviewMode::Always ||
      (settings_.preview == PreviewMode::Auto && (lfs.weight_missing > 0.0 || uncertain));
  if (need_preview) {
    const Clock::time_point tp = Clock::now();
    preview_ = renderer_.render_preview(view, w, h, settings_.preview_lod);
    result_.preview_ms = ms_since(tp);
    result_.preview_rendered = true;
  }

  // 4. Per pixel, the source of highest level of detail.
  const Clock::time_point tc = Clock::now();
  backend_->compose(nullptr, false, need_preview ? &preview_ : nullptr, lods_,
                    settings_.spread_blend, composed_);
  result_.compose_ms = ms_since(tc);
  result_.counts = composed_.counts;
  result_.total_ms = ms_since(t0);
  return result_;
}

void Engine::note_rate(const RenderWork& w) {
  if (w.texels == 0 || !(w.seconds > 0.0)) return;
  const double rate = double(w.texels) / (1e3 * w.seconds);
  texels_per_ms_ = texels_per_ms_ > 0.0 ? 0.7 * texels_per_ms_ + 0.3 * rate : rate;
  const double per_render = 1e3 * w.seconds / double(std::max<std::uint64_t>(1, w.renders));
  ms_per_render_ = ms_per_render_ > 0.0 ? 0.7 * ms_per_render_ + 0.3 * per_render : per_render;
}

std::size_t Engine::run_cap(WorkClock& clock, double remaining_ms) const {
  // Pages one render call may take so that it ends by the deadline, at the rate of the
  // clock the deadline is on (the model's rate, else the measured one).
  const double page_texels = double(lf_.page_size()) * lf_.page_size();
  // The rate of page runs themselves (full frames and fallback images cross the volume
  // differently), and on the wall clock at most twice the last run: the cost of a run
  // depends on what its pages cross.
  double rate = page_texels_per_ms_ > 0.0 ? page_texels_per_ms_ : texels_per_ms_;
  std::size_t growth = last_run_pages_ > 0 ? 2 * last_run_pages_ : settings_.max_batch_pages;
  double fixed = 0.0;
  if (const auto* model = dynamic_cast<const ModelClock*>(&clock)) {
    rate = model->texels_per_ms();
    fixed = model->ms_per_render();
    growth = settings_.max_batch_pages;
  }
  if (!(rate > 0.0)) return 1;  // nothing measured yet: one page, then we know
  const double pages = (remaining_ms - fixed) * rate / page_texels;
  if (!(pages >= 1.0)) return 1;
  return std::min({settings_.max_batch_pages, growth, std::size_t(pages)});
}

// Bands of the resting frame: a render has a small fixed cost (about 3 ms on Mesa), rays
// through the volume cost far more (15-25 us each on Mesa here), so bands may be thin.
constexpr int kMinBandRows = 2;
constexpr int kFirstBandRows = 4;  // before anything is measured

bool Engine::render_full_frame(WorkClock& clock, double deadline_ms, IdleResult& r) {
  if (full_frame_valid_for(last_view_)) return true;
  if (!(clock.now_ms() < deadline_ms)) return false;
  const int w = settings_.width, h = settings_.height;
  if (band_rows_ < 0 || !same_view(band_view_, last_view_)) {
    band_frame_ = ImageRGBA8(w, h);
    band_view_ = last_view_;
    band_rows_ = 0;
    band_last_rows_ = 0;
    band_last_ms_ = 0.0;
  }
  while (band_rows_ < h && clock.now_ms() < deadline_ms) {
    int rows = h - band_rows_;
    if (settings_.full_frame_in_bands) {
      // Rows that fit the time left at the measured rate; an eighth of the frame before
      // anything is measured. Never fewer than 8 rows (a render has a fixed cost).
      double rate = texels_per_ms_, fixed = 0.0;
      if (const auto* model = dynamic_cast<const ModelClock*>(&clock)) {
        rate = model->texels_per_ms();
        fixed = model->ms_per_render();
      }
      // Ray-casting cost varies with what a band crosses (empty sky is cheap, the volume is
      // not): on the wall clock, the last band of this frame is the better rate, and a band
      // is at most twice the last one.
      if (!clock.modelled() && band_last_ms_ > 0.0) rate = band_last_rows_ * double(w) / band_last_ms_;
      // With pages in bands, the slowest recent band's rate: a frame's top rows may be
      // empty sky, its middle rows the volume.
      if (!clock.modelled() && settings_.pages_in_bands && slow_band_ms_per_texel_ > 0.0)
        rate = std::min(rate, 1.0 / slow_band_ms_per_texel_);
      const double left_ms = deadline_ms - clock.now_ms() - fixed;
      int fit = rate > 0.0 ? int(left_ms * rate / double(w)) : kFirstBandRows;
      if (!clock.modelled() && band_last_rows_ > 0) fit = std::min(fit, 2 * band_last_rows_);
      // With pages in bands, a band that cannot fit waits for the next call (unless this
      // call has rendered nothing yet: every call makes progress).
      if (settings_.pages_in_bands && r.renders > 0 && fit < kMinBandRows) return false;
      rows = std::clamp(fit, kMinBandRows, std::max(kMinBandRows, h - band_rows_));
      rows = std::min(rows, h - band_rows_);
    }
    const Clock::time_point tf = Clock::now();
    const ImageRGBA8 band = rows == h ? renderer_.render_full(last_view_, w, h)
                                      : renderer_.render_full_rows(last_view_, w, h, band_rows_,
                                                                   band_rows_ + rows);
    const double s = 1e-3 * ms_since(tf);
    if (band.width != w || band.height != rows)
      throw Error("engine: the volume renderer returned a " + std::to_string(band.width) + " x " +
                  std::to_string(band.height) + " band for " + std::to_string(w) + " x " +
                  std::to_string(rows));
    std::copy(band.pixels.begin(), band.pixels.end(),
              band_frame_.pixels.begin() + std::ptrdiff_t(band_rows_) * w * 4);
    band_rows_ += rows;
    band_last_rows_ = rows;
    band_last_ms_ = 1e3 * s;
    note_band_ms_per_texel(band_last_ms_ / (double(rows) * w));
    ++r.renders;
    const std::uint64_t texels = std::uint64_t(w) * std::uint64_t(rows);
    clock.charge(1, texels);
    note_rate({0, 0, 0, 1, texels, s});
  }
  if (band_rows_ < h) return false;
  full_frame_ = std::move(band_frame_);
  full_frame_view_ = band_view_;
  have_full_frame_ = true;
  band_rows_ = -1;
  r.full_frame_rendered = true;
  ++stats_.full_frames;
  return true;
}

IdleResult Engine::complete_fallback() {
  WallClock clock;
  IdleResult r;
  const auto t0 = Clock::now();
  render_fallback(clock, std::numeric_limits<double>::infinity(), r);
  while (depth_worker_ && !fallback_complete()) {
    const bool last = depth_worker_->finished;
    take_depth_layers(r);
    if (last) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  r.wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return r;
}

bool Engine::fallback_complete() const {
  return fallback_.complete() && (fallback_.depth().empty() || fallback_.depth().complete());
}

bool Engine::render_fallback(WorkClock& clock, double deadline_ms, IdleResult& r) {
  take_depth_layers(r);
  if (fallback_complete()) return true;
  // Nearest cameras to the current view first: they are what the next frames read.
  if (fallback_order_.empty()) {
    fallback_order_.resize(lf_.image_count());  // images: a camera's slabs are its own
    for (std::uint32_t k = 0; k < lf_.image_count(); ++k) fallback_order_[k] = k;
    if (have_view_) {
      const glm::dvec3 dir = orbit_direction(last_view_.azimuth_deg, last_view_.elevation_deg);
      const glm::dvec3 c = lf_.bounds().center();
      std::stable_sort(fallback_order_.begin(), fallback_order_.end(),
                       [&](std::uint32_t a, std::uint32_t b) {
                         const glm::dvec3 da = glm::normalize(glm::dvec3(lf_.camera(a).centre) - c);
                         const glm::dvec3 db = glm::normalize(glm::dvec3(lf_.camera(b).centre) - c);
                         return glm::dot(da, dir) > glm::dot(db, dir);
                       });
    }
  }
  DepthField& depth = fallback_.depth();
  for (std::uint32_t k : fallback_order_) {
    const bool colour = !fallback_.filled(k);
    const bool layer = !depth_worker_ && !depth.empty() && !depth.has_image(k);
    if (!colour && !layer) continue;
    if (clock.now_ms() >= deadline_ms) return false;
    if (colour && !render_fallback_colour(k, clock, deadline_ms, r)) return false;
    if (layer) {
      const RenderWork w = renderer_.render_depth_image(k, depth, settings_.depth_estimate);
      clock.charge(w.renders, w.texels);
      ++r.depth_images;
    }
    backend_->fallback_image_updated(fallback_, k);
  }
  // With a background worker the colour images may be done before the layers: pages go
  // on meanwhile (a missing layer means focal-plane samples for that camera, not a gap).
  return depth_worker_ ? fallback_.complete() : fallback_complete();
}

void Engine::after_pages_rendered(const std::vector<PageIndex>& pages, IdleResult& r) {
  std::vector<PageIndex> stored;
  for (PageIndex p : pages) {
    const PageState s = store_.state(p);
    if (s == PageState::Empty) {
      if (cache_->state(p) == CacheState::NotResident) {
        driver_->page_rendered_empty(p);
        backend_->page_marked_empty(p);
      }
      ++r.pages_empty;
    } else if (s == PageState::Stored) {
      stored.push_back(p);
      ++r.pages_stored;
    }
  }
  // Ranked by the last plan, so they go straight in while there is room for them.
  if (!stored.empty()) {
    r.pages_loaded += driver_->load_outside_frame(stored.data(), stored.size());
    backend_->cache_step_done();
  }
}

bool Engine::render_page_runs(WorkClock& clock, double deadline_ms, IdleResult& r) {
  if (!finish_page_band(clock, deadline_ms, r)) return false;
  const std::vector<PageIndex>& ranked = driver_->unrendered_ranked();
  std::vector<std::uint8_t> taken(ranked.size(), 0);
  std::vector<PageIndex> run;
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    if (taken[i]) continue;
    if (clock.now_ms() >= deadline_ms) return false;
    if (store_.state(ranked[i]) != PageState::Missing) {
      taken[i] = 1;
      continue;
    }
    // A run: this page and the next-ranked missing pages of the same camera, capped so the
    // render ends by the deadline.
    const std::uint32_t camera = lf_.layout().camera_of(ranked[i]);
    const std::size_t cap = idle_run_cap(clock, deadline_ms);
    run.clear();
    for (std::size_t j = i; j < ranked.size() && run.size() < cap; ++j) {
      if (taken[j] || lf_.layout().camera_of(ranked[j]) != camera) continue;
      taken[j] = 1;
      if (store_.state(ranked[j]) == PageState::Missing) run.push_back(ranked[j]);
    }
    std::sort(run.begin(), run.end());  // page order inside a camera: rectangles
    if (!render_run_or_band(run, clock, deadline_ms, r)) return false;
  }
  return true;
}

std::size_t Engine::idle_run_cap(WorkClock& clock, double deadline_ms) const {
  const double left_ms = deadline_ms - clock.now_ms();
  return bands_on() ? std::max<std::size_t>(1, pages_that_fit(clock, left_ms))
                    : run_cap(clock, left_ms);
}

void Engine::render_run(const std::vector<PageIndex>& run, WorkClock& clock, IdleResult& r) {
  const RenderWork w = renderer_.render_pages(run.data(), run.size(), store_);
  clock.charge(w.renders, w.texels);
  note_rate(w);
  if (w.texels > 0 && w.seconds > 0.0) {
    const double rate = double(w.texels) / (1e3 * w.seconds);
    page_texels_per_ms_ = page_texels_per_ms_ > 0.0 ? 0.5 * page_texels_per_ms_ + 0.5 * rate : rate;
  }
  last_run_pages_ = run.size();
  if (w.pages > 0) note_page_ms(1e3 * w.seconds / double(w.pages));
  r.pages_rendered += w.pages;
  r.renders += w.renders;
  after_pages_rendered(run, r);
}

void Engine::render_widening_rings(WorkClock& clock, double deadline_ms, IdleResult& r) {
  if (ring_ < 0 || !same_view(ring_view_, last_view_)) {
    ring_view_ = last_view_;
    ring_ = 0;
    ring_pages_.clear();
    ring_next_ = 0;
  }
  const double step = settings_.strategy_settings.probability.step[0];
  std::vector<PageIndex> pages, run;
  if (!finish_page_band(clock, deadline_ms, r)) return;
  while (clock.now_ms() < deadline_ms) {
    if (ring_next_ >= ring_pages_.size()) {
      // The next ring: the eight views `ring_` steps away in azimuth and elevation.
      if (ring_ >= settings_.rest_rings) return;
      ++ring_;
      ring_pages_.clear();
      ring_next_ = 0;
      for (int da = -1; da <= 1; ++da)
        for (int de = -1; de <= 1; ++de) {
          if (da == 0 && de == 0) continue;
          ViewParams v = last_view_;
          v.azimuth_deg = wrap_degrees(v.azimuth_deg + da * ring_ * step);
          v.elevation_deg = std::clamp(v.elevation_deg + de * ring_ * step, -90.0, 90.0);
          query_->pages_for_view(v, pages);
          for (PageIndex p : pages)
            if (store_.state(p) == PageState::Missing) ring_pages_.push_back(p);
        }
      // Camera by camera, in page order: each camera's pages render as rectangles.
      std::sort(ring_pages_.begin(), ring_pages_.end());
      ring_pages_.erase(std::unique(ring_pages_.begin(), ring_pages_.end()), ring_pages_.end());
      continue;
    }
    const std::uint32_t camera = lf_.layout().camera_of(ring_pages_[ring_next_]);
    const std::size_t cap = idle_run_cap(clock, deadline_ms);
    run.clear();
    while (ring_next_ < ring_pages_.size() && run.size() < cap &&
           lf_.layout().camera_of(ring_pages_[ring_next_]) == camera) {
      const PageIndex p = ring_pages_[ring_next_++];
      if (store_.state(p) == PageState::Missing) run.push_back(p);
    }
    if (!render_run_or_band(run, clock, deadline_ms, r)) return;
  }
}

IdleResult Engine::idle(WorkClock& clock, double deadline_ms, bool resting) {
  const Clock::time_point t0 = Clock::now();
  const double c0 = clock.now_ms();
  IdleResult r;
  // Resting: the full-resolution frame first, it is what the user looks at (and on a slow
  // machine the fallback may take many idle slices).
  const bool full_done = !(resting && have_view_) || render_full_frame(clock, deadline_ms, r);
  // Pages of the strategy's ranking; at rest, once those are rendered, pages of views ever
  // farther around the resting view (the longer the rest, the wider the next views spread).
  if (full_done && render_fallback(clock, deadline_ms, r) &&
      render_page_runs(clock, deadline_ms, r) && resting && have_view_ && settings_.rest_rings > 0)
    render_widening_rings(clock, deadline_ms, r);
  r.clock_ms = clock.now_ms() - c0;
  r.wall_ms = ms_since(t0);
  stats_.pages_rendered += r.pages_rendered;
  stats_.pages_stored += r.pages_stored;
  stats_.pages_empty += r.pages_empty;
  stats_.pages_loaded_idle += r.pages_loaded;
  stats_.fallback_images += r.fallback_images;
  stats_.renders += r.renders;
  stats_.idle_wall_ms += r.wall_ms;
  return r;
}

}  // namespace lfc::engine
