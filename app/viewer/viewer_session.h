// What the viewer drives, free of Qt: one open stack's scene, its light field, the VTK
// volume renderer and the Engine. Every frame the window shows comes from here: the
// engine's composed frame while the view is one the light field can serve, else (zoomed in
// past the cameras, an eye inside the camera sphere) the volume renderer's preview while
// moving and its full-resolution frame at rest, and the reason why. Changing how voxels
// look (transfer function, blend mode) invalidates every page: the engine is made anew and
// its idle time renders the fallback first again. Changing the strategy or the upload
// budget keeps the pages already rendered.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/view.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/work_clock.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/vtk_volume_renderer.h"

namespace lfcvr::viewer {

struct SessionOptions {
  int width = 960, height = 540;  ///< render resolution (the light field is chosen for it)
  std::uint32_t cameras = 256;
  std::uint32_t slabs = 1;  ///< depth slabs per camera (thick translucent stacks)
  std::string strategy = "probability";
  std::string budget = "64pages";
  std::string cache_size = "512MB";
  std::string backend = "auto";
  std::string mapper = "gpu";
  double preview_lod = 2.0;
};

/// Where the shown frame came from.
enum class FrameOrigin {
  Engine,          ///< the engine's composed frame (full frame at rest, light field moving)
  VolumePreview,   ///< the view is beyond the light field: VTK preview
  VolumeFull,      ///< the view is beyond the light field: VTK full resolution, at rest
};

struct ShownFrame {
  lfc::ImageRGBA8 colour;   ///< premultiplied RGBA
  lfc::ImageGray8 sources;  ///< compositor source per pixel (empty for VolumePreview/Full)
  FrameOrigin origin = FrameOrigin::Engine;
  std::string note;         ///< why the light field does not serve the view (or empty)
  lfc::engine::FrameResult result;  ///< the engine's report (origin Engine)
  double ms = 0.0;          ///< wall time of the frame
};

class ViewerSession {
 public:
  /// Builds the light field's geometry and the engine; renders once at `view` to warm the
  /// volume renderer up (textures, shaders) before the engine sizes its cache. With
  /// `stored` (verified for this scene), its light field instead, and its pages and
  /// fallback seed the engine (moved from it); options' cameras and slabs become the store's.
  /// `staged`: the constructor only checks the options and makes the light field, and
  /// prepare() does the rest a step per call (the volume renderer, its two warm-up renders,
  /// the engine), so that a GUI thread returns to its event loop between them; `stored`
  /// must then outlive the last step.
  ViewerSession(std::shared_ptr<lfc::scene::VolumeScene> scene, const SessionOptions& options,
                const lfc::ViewParams& view, lfc::io::StoredLightField* stored = nullptr,
                bool staged = false);
  /// The next set-up step; true once the session is ready (then a no-op).
  bool prepare();
  bool ready() const { return engine_ != nullptr; }
  ~ViewerSession();

  /// The frame of `view` at wall time `t_s` (increasing). `moving`: the user is changing
  /// the view (the volume renderer's preview for views beyond the light field).
  const ShownFrame& frame(const lfc::ViewParams& view, double t_s, bool moving);
  /// Idle work until `slice_ms` from now on the wall clock. `resting`: the user stopped.
  lfc::engine::IdleResult idle(double slice_ms, bool resting);
  /// Nothing left to do at idle time for `view` (full frame shown, fallback complete and
  /// every page the strategy ranks rendered, or the view is beyond the light field).
  bool idle_done() const { return idle_done_; }
  /// The full-resolution frame for `view` is ready and not yet shown.
  bool full_frame_ready(const lfc::ViewParams& view) const;

  /// Why `view` cannot come from the light field (empty: it can).
  std::string beyond_light_field(const lfc::ViewParams& view) const;

  /// The transfer function or blend mode changed: every page is invalid. A store's light
  /// field gives way to one of the viewer's own with the store's cameras and slabs (the
  /// store's camera windows fit what its transfer function showed, not the new one).
  void invalidate_pages();
  /// Strategy or upload budget: the engine is made anew with the pages rendered so far.
  void set_strategy(const std::string& strategy, const std::string& budget);
  /// The render resolution (the window was resized): the engine is made anew with the
  /// pages rendered so far, unless the viewer's own light field for the new size has
  /// texels finer by more than kFinerTexels (a larger window of a stack with more voxels
  /// than the old size showed): then that light field replaces it and its pages and
  /// fallback are rendered afresh. A store's light field is kept. True: pages kept.
  bool set_render_size(int width, int height);
  static constexpr double kFinerTexels = 1.25;

  /// A full-resolution VTK frame of `view` (for "compare this view").
  lfc::ImageRGBA8 render_full(const lfc::ViewParams& view);
  /// The engine's composed frame of `view` that does not use a resting full frame (what the
  /// light field and the preview give for it), for "compare this view".
  lfc::ImageRGBA8 render_composed_without_full_frame(const lfc::ViewParams& view, double t_s);

  lfc::engine::Engine& engine() { return *engine_; }
  const lfc::LightField& light_field() const { return lf_; }
  lfc::scene::VolumeScene& scene() { return *scene_; }
  const SessionOptions& options() const { return options_; }
  std::string renderer_description() const { return renderer_->description(); }
  /// Engines made so far (1 + invalidations + strategy changes).
  int generation() const { return generation_; }

 private:
  void make_engine(lfc::PageStore* seed, lfc::FallbackLightField* seed_fallback);
  void remake_engine_with_pages();
  void build_own_light_field();  // lf_ from options_ (the whole box: any look can show)
  lfc::LightFieldSpec own_spec() const;

  std::shared_ptr<lfc::scene::VolumeScene> scene_;
  SessionOptions options_;
  lfc::LightField lf_;
  bool from_store_ = false;  // lf_ is a store's (its windows fitted to the store's look)
  std::unique_ptr<lfc::scene::VtkVolumeRenderer> renderer_;
  int setup_step_ = 0;                              // prepare()'s next step
  lfc::ViewParams warm_view_;                       // the warm-up renders' view
  lfc::io::StoredLightField* stored_ = nullptr;     // seeds the engine, until it is made
  std::unique_ptr<lfc::engine::Engine> engine_;
  lfc::engine::WallClock clock_;
  ShownFrame shown_;
  bool idle_done_ = false;
  bool shown_full_ = false;  // the last shown frame is the full frame of the last view
  bool beyond_ = false;      // the last view was beyond the light field
  lfc::ViewParams last_view_;
  double last_t_ = -1.0;
  int generation_ = 0;
};

const char* to_string(FrameOrigin origin);

}  // namespace lfcvr::viewer
