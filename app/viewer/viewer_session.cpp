#include "app/viewer/viewer_session.h"

#include <chrono>
#include <utility>

#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/compositor/compositor_cpu.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/view_check.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfcvr::viewer {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}


}  // namespace

const char* to_string(FrameOrigin origin) {
  switch (origin) {
    case FrameOrigin::Engine:
      return "engine";
    case FrameOrigin::VolumePreview:
      return "volume renderer (preview)";
    case FrameOrigin::VolumeFull:
      return "volume renderer (full resolution)";
  }
  return "?";
}

ViewerSession::ViewerSession(std::shared_ptr<lfc::scene::VolumeScene> scene,
                             const SessionOptions& options, const lfc::ViewParams& view,
                             lfc::io::StoredLightField* stored, bool staged)
    : scene_(std::move(scene)), options_(options), warm_view_(view), stored_(stored) {
  lfc::make_strategy(options_.strategy);  // a bad name is refused before any render
  lfc::Budget::parse(options_.budget);
  lfc::parse_byte_size(options_.cache_size);
  if (stored) {
    lf_ = std::move(stored->light_field);
    from_store_ = true;
    options_.cameras = lf_.camera_count();
    options_.slabs = lf_.slab_count();
  } else {
    build_own_light_field();
  }
  if (!staged)
    while (!prepare()) {
    }
}

bool ViewerSession::prepare() {
  switch (setup_step_) {
    case 0:
      renderer_ = std::make_unique<lfc::scene::VtkVolumeRenderer>(
          scene_, lf_, lfc::scene::parse_mapper(options_.mapper));
      break;
    // Warm-up before the engine sizes a device cache: the volume's textures (full and the
    // preview's copy) are on the GPU after one render of each, and the shaders are built.
    case 1:
      renderer_->render_preview(warm_view_, 64, 36, options_.preview_lod);
      break;
    case 2:
      renderer_->render_full(warm_view_, 64, 36);
      break;
    case 3:
      if (stored_)
        make_engine(&stored_->pages, &stored_->fallback);
      else
        make_engine(nullptr, nullptr);
      stored_ = nullptr;
      break;
    default:
      break;
  }
  ++setup_step_;
  return ready();
}

lfc::LightFieldSpec ViewerSession::own_spec() const {
  lfc::LightFieldSpec spec;
  spec.camera_count = options_.cameras;
  spec.slabs = options_.slabs;
  spec.viewport_width = options_.width;
  spec.viewport_height = options_.height;
  return spec;
}

void ViewerSession::build_own_light_field() {
  lf_ = lfc::build_light_field(scene_->volume().grid(), own_spec());  // in place: the renderer reads it
  from_store_ = false;
}

ViewerSession::~ViewerSession() = default;

void ViewerSession::make_engine(lfc::PageStore* seed, lfc::FallbackLightField* seed_fallback) {
  lfc::engine::EngineSettings es;
  es.width = options_.width;
  es.height = options_.height;
  es.backend = options_.backend;
  es.strategy = options_.strategy;
  es.upload_budget = lfc::Budget::parse(options_.budget);
  es.cache_bytes = lfc::parse_byte_size(options_.cache_size);
  es.preview_lod = options_.preview_lod;
  es.frame_rate = 60.0;
  es.full_frame_in_bands = true;  // no idle slice blocks the event loop for a whole frame
  es.pages_in_bands = true;       // nor for a whole page on a slow ray caster
  es.depth_in_background = true;  // nor for a depth layer (big stacks: longer than a slice)
  engine_.reset();  // the old engine's device cache goes before the new one is sized
  engine_ = std::make_unique<lfc::engine::Engine>(lf_, *renderer_, es, seed, seed_fallback);
  ++generation_;
  idle_done_ = false;
  shown_full_ = false;
  last_t_ = -1.0;
}

std::string ViewerSession::beyond_light_field(const lfc::ViewParams& view) const {
  for (const lfc::ViewProblem& p : lfc::check_view_servable(lf_, view))
    if (p.error()) return p.message;
  return {};
}

bool ViewerSession::full_frame_ready(const lfc::ViewParams& view) const {
  return !beyond_ && !shown_full_ && engine_->full_frame_valid_for(view);
}

const ShownFrame& ViewerSession::frame(const lfc::ViewParams& view, double t_s, bool moving) {
  const Clock::time_point t0 = Clock::now();
  if (!lfc::same_view(view, last_view_)) idle_done_ = false;
  last_view_ = view;
  shown_.note = beyond_light_field(view);
  beyond_ = !shown_.note.empty();
  if (beyond_) {
    // The light field cannot serve this view: the volume renderer, as a plain viewer would.
    shown_.origin = moving ? FrameOrigin::VolumePreview : FrameOrigin::VolumeFull;
    shown_.colour = moving ? renderer_->render_preview(view, options_.width, options_.height,
                                                        options_.preview_lod)
                           : renderer_->render_full(view, options_.width, options_.height);
    shown_.sources = lfc::ImageGray8();
    shown_.result = lfc::engine::FrameResult{};
    idle_done_ = !moving;  // nothing the engine could do for it
    shown_.ms = ms_since(t0);
    return shown_;
  }
  if (!(t_s > last_t_)) t_s = last_t_ + 1e-6;  // the engine wants increasing times
  last_t_ = t_s;
  shown_.result = engine_->frame(view, t_s);
  shown_.origin = FrameOrigin::Engine;
  shown_.colour = engine_->composed().colour;
  shown_.sources = engine_->composed().sources;
  shown_full_ = shown_.result.full_volume_used;
  shown_.ms = ms_since(t0);
  return shown_;
}

lfc::engine::IdleResult ViewerSession::idle(double slice_ms, bool resting) {
  if (beyond_ || idle_done_) return {};
  const double deadline = clock_.now_ms() + slice_ms;
  const lfc::engine::IdleResult r = engine_->idle(clock_, deadline, resting);
  const bool did_work = r.full_frame_rendered || r.renders > 0 || r.fallback_images > 0;
  // Resting with nothing rendered although time was left: the frame is full, the fallback
  // complete and the strategy ranks nothing unrendered; wake up again when the view moves.
  if (resting && !did_work && engine_->full_frame_valid_for(last_view_)) idle_done_ = true;
  return r;
}

void ViewerSession::invalidate_pages() {
  engine_.reset();  // it reads lf_, which may be rebuilt
  if (from_store_) build_own_light_field();
  make_engine(nullptr, nullptr);
}

void ViewerSession::set_strategy(const std::string& strategy, const std::string& budget) {
  lfc::make_strategy(strategy);
  lfc::Budget::parse(budget);
  options_.strategy = strategy;
  options_.budget = budget;
  remake_engine_with_pages();
}

bool ViewerSession::set_render_size(int width, int height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw lfc::Error("render size " + std::to_string(width) + " x " + std::to_string(height) +
                     " is outside 16 x 16 .. 8192 x 8192");
  if (width == options_.width && height == options_.height) return true;
  options_.width = width;
  options_.height = height;
  // The texel follows the window's pixels down to what the voxels support: a stack with
  // voxels to spare shows softer light-field frames in a larger window unless its light
  // field is remade (a few ms; its pages are then rendered again at idle time).
  if (!from_store_) {
    lfc::LightField finer = lfc::build_light_field(scene_->volume().grid(), own_spec());
    if (finer.texel_size() * kFinerTexels < lf_.texel_size()) {
      engine_.reset();  // it reads lf_
      lf_ = std::move(finer);
      make_engine(nullptr, nullptr);
      return false;
    }
  }
  remake_engine_with_pages();
  return true;
}

void ViewerSession::remake_engine_with_pages() {
  // Moved, not copied: the store may hold gigabytes.
  lfc::PageStore store;
  lfc::FallbackLightField fallback;
  engine_->release_pages(store, fallback);
  make_engine(&store, &fallback);
}

lfc::ImageRGBA8 ViewerSession::render_full(const lfc::ViewParams& view) {
  return renderer_->render_full(view, options_.width, options_.height);
}

lfc::ImageRGBA8 ViewerSession::render_composed_without_full_frame(const lfc::ViewParams& view,
                                                                  double t_s) {
  if (!beyond_light_field(view).empty())
    return renderer_->render_preview(view, options_.width, options_.height, options_.preview_lod);
  if (!(t_s > last_t_)) t_s = last_t_ + 1e-6;
  last_t_ = t_s;
  engine_->frame(view, t_s, false);
  shown_full_ = false;
  return engine_->composed().colour;
}

}  // namespace lfcvr::viewer
