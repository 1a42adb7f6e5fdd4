// The LFCVR loop (DESIGN.md §3, paper sec. 3 and 5.1), free of VTK and Qt: one Engine per
// open stack owns the host page store, the cache (CPU slot pool or CUDA device cache) with
// its frame driver and strategy, the fallback light field, the light-field backend and the
// compositor. A viewer calls frame(view, time) for every frame it shows and idle(deadline)
// whenever it has time to spare; the engine reaches the volume renderer through
// VolumeRenderer (vtklfc/vtk implements it). README.md draws the loop and the page states.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/compositor/compositor_cpu.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/lightfield/page_store_source.h"
#include "vtklfc/engine/lf_backend.h"
#include "vtklfc/engine/volume_renderer.h"
#include "vtklfc/engine/work_clock.h"

namespace lfc::engine {

/// When the preview is rendered in a frame.
enum class PreviewMode {
  Auto,    ///< when some pixel is not served by resident full-resolution pages
  Always,  ///< every frame the full volume frame does not cover
  Never,   ///< never (pixels without a full page show the fallback light field)
};
const char* to_string(PreviewMode m);
PreviewMode parse_preview_mode(const std::string& s);

struct EngineSettings {
  int width = 1280, height = 720;   ///< the viewport: part of the view
  std::string backend = "auto";  ///< light-field backend: auto, cpu, cuda
  std::string strategy = "probability";
  StrategySettings strategy_settings;
  Budget upload_budget = Budget::pages(64);  ///< per frame: loads into the cache
  double frame_rate = 25.0;                   ///< the prediction's frame spacing
  std::uint64_t cache_bytes = 256ull << 20;   ///< requested slot pool
  double preview_lod = 2.0;
  PreviewMode preview = PreviewMode::Auto;
  /// Light-field pixels whose samples disagree are blended with the preview (compositor.h
  /// SpreadBlend; hi <= lo: never). In Auto mode the preview is rendered for a frame when
  /// at least `uncertain_share` of its pixels are uncertain (spread >= blend.lo).
  SpreadBlend spread_blend;
  double uncertain_share = 0.002;
  std::uint32_t render_tile = 16;      ///< ray-sampling candidate tiles (16: exact lists)
  std::uint32_t page_test_tile = 64;   ///< the strategy's page testing tiles
  int threads = 0;                     ///< CPU renderer and page-test threads (0: all)
  /// Pages the strategy ranks beyond the frame's loads, for the idle-time renderer.
  std::size_t idle_queue = 1024;
  /// Largest page run of one camera per render call (the deadline check is between calls).
  std::size_t max_batch_pages = 64;
  /// Render the resting full-resolution frame in bands of rows (2 or more) sized to the idle deadline
  /// (a viewer: no idle call blocks its event loop for a whole frame render) instead of in
  /// one render that may overrun the deadline (a session).
  bool full_frame_in_bands = false;
  /// Likewise pages (a viewer on a slow ray caster, where one page outlasts an idle
  /// slice): a render starts only when it is predicted to end by the deadline, a page that
  /// does not fit the time left renders in bands of its rows continued at the next idle
  /// calls, and a fallback image waits for the next call unless it fits. Needs the
  /// renderer's render_page_rows (else whole pages).
  bool pages_in_bands = false;
  /// At rest, once the strategy's ranking is rendered: pages of the views on rings 1, 2,
  /// ... of one neighbourhood step (the probability strategy's azimuth step) around the
  /// resting view, nearest ring first, up to this many rings (0: none).
  int rest_rings = 30;
  /// Depth layers (README "Depth-aware sampling") at this many full-resolution texels per
  /// depth texel, rendered with the fallback images: ray sampling then takes each
  /// candidate's sample on its depth layer instead of the focal plane. 0: none.
  std::uint32_t depth_factor = 4;
  DepthEstimate depth_estimate = DepthEstimate::HalfOpacity;
  /// The layers' quartile planes too (DepthField::kPlanesWithQuartiles): the sample spread
  /// of pixels that read one camera (aperture 0), where the compositor trusts the preview.
  bool depth_quartiles = true;
  /// Render the depth layers on a background thread (a viewer: a layer of a big stack
  /// takes longer than an idle slice) and take them in at idle calls, instead of at idle
  /// time on the clock (a session: reproducible). Needs the renderer's depth_layer_source.
  bool depth_in_background = false;
};

/// What one frame did and cost.
struct FrameResult {
  std::uint64_t index = 0;
  double time_s = 0.0;
  ViewParams view;
  FrameReport cache;               ///< the frame driver's report
  double missing_fraction = 0.0;   ///< missing ray contribution of the light-field render
  std::uint64_t uncertain_pixels = 0;  ///< light-field pixels whose samples disagree
  bool light_field_rendered = false;
  bool preview_rendered = false;
  bool full_volume_used = false;   ///< the resting frame covered it
  CompositorCounts counts;         ///< pixels per source
  double cache_ms = 0, light_field_ms = 0, preview_ms = 0, compose_ms = 0, total_ms = 0;
  /// Fraction of the frame's non-transparent pixels from source s.
  double source_fraction(CompositorSource s) const;
};

/// What one idle call did.
struct IdleResult {
  std::uint64_t fallback_images = 0;
  std::uint64_t depth_images = 0;  ///< depth layers rendered
  std::uint64_t pages_rendered = 0;
  std::uint64_t pages_stored = 0, pages_empty = 0;
  std::uint64_t pages_loaded = 0;  ///< rendered pages that went straight into the cache
  std::uint64_t renders = 0;
  bool full_frame_rendered = false;
  double clock_ms = 0.0;           ///< spent on the idle clock
  double wall_ms = 0.0;
  IdleResult& operator+=(const IdleResult& o);
};

/// Running totals.
struct EngineStats {
  std::uint64_t frames = 0;
  std::uint64_t pages_rendered = 0, pages_stored = 0, pages_empty = 0, pages_loaded_idle = 0;
  std::uint64_t fallback_images = 0, full_frames = 0, renders = 0;
  double idle_wall_ms = 0.0;
};

class Engine {
 public:
  /// `lf` is the light field's geometry (build_light_field); `seed`, when given, holds
  /// pages rendered earlier (a store read from disk) and `seed_fallback` a complete
  /// fallback light field (both are moved from). The renderer must outlive the engine.
  /// The backend is settings.backend (make_backend).
  Engine(LightField lf, VolumeRenderer& renderer, const EngineSettings& settings,
         PageStore* seed = nullptr, FallbackLightField* seed_fallback = nullptr);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Composes the frame for `view` shown at `time_s` (strictly increasing): the cache step
  /// (page test, plan, uploads under the budget), the light-field render, the preview when
  /// needed, the per-pixel compositor. Throws lfc::Error for a view it cannot serve.
  /// `use_full_frame` false composes from the light field even where the resting frame is
  /// valid (a viewer's "compare this view": what the light field gives for it).
  const FrameResult& frame(const ViewParams& view, double time_s, bool use_full_frame = true);
  /// The last frame's report and images.
  const FrameResult& last_frame() const { return result_; }
  const ComposedFrame& composed() const { return composed_; }
  const ImageRGBA8& last_preview() const { return preview_; }

  /// Idle time until `deadline_ms` on `clock`: when `resting`, the full-resolution frame of
  /// the last view first (what the user looks at; it overruns the deadline by at most that
  /// one render), then the fallback light field (what a frame needs to be complete without
  /// the preview), then pages in the
  /// strategy's ranking, each run of one camera capped from the measured texel rate so
  /// that no call overruns the deadline by more than one render. Rendered pages go into
  /// the store and, while slots are free or the last plan names lower-ranked pages to
  /// evict, straight into the cache.
  IdleResult idle(WorkClock& clock, double deadline_ms, bool resting);
  /// Renders what the fallback light field still lacks (images, depth layers) now, with
  /// no deadline: for measurements of a complete light field (every page seeded).
  IdleResult complete_fallback();

  /// Moves the page store and the fallback light field (with the depth layers finished so
  /// far) out, for an engine with other settings over the same pages: this engine must be
  /// destroyed next, without another call.
  void release_pages(PageStore& store, FallbackLightField& fallback);

  const LightField& light_field() const { return lf_; }
  const PageStore& store() const { return store_; }
  const FallbackLightField& fallback() const { return fallback_; }
  const PageCache& cache() const { return *cache_; }
  const LightFieldBackend& backend() const { return *backend_; }
  /// Why "auto" chose the CPU backend (empty otherwise).
  const std::string& backend_note() const { return backend_note_; }
  /// Whether frames sample depth layers (as far as they are rendered), and why not.
  bool depth_layers() const { return !fallback_.depth().empty(); }
  const std::string& depth_note() const { return depth_note_; }
  /// The fallback images and, with depth layers, every camera's layer are rendered.
  bool fallback_complete() const;
  const EngineSettings& settings() const { return settings_; }
  const EngineStats& stats() const { return stats_; }

  /// A page or fallback image being rendered in bands (pages_in_bands): which, the rows
  /// done, the last band's rows and wall time.
  struct Bands {
    bool active = false;
    std::uint32_t id = 0, rows_done = 0, last_rows = 0;
    double last_ms = 0.0;
  };
  /// The full-resolution frame rendered at rest is valid for this view (and viewport).
  bool full_frame_valid_for(const ViewParams& view) const;
  /// Measured full-quality render rate (texels per wall millisecond; 0 before any render).
  double texels_per_ms() const { return texels_per_ms_; }

 private:
  bool render_full_frame(WorkClock& clock, double deadline_ms, IdleResult& r);
  bool render_fallback(WorkClock& clock, double deadline_ms, IdleResult& r);
  bool render_page_runs(WorkClock& clock, double deadline_ms, IdleResult& r);
  void render_run(const std::vector<PageIndex>& run, WorkClock& clock, IdleResult& r);
  void render_widening_rings(WorkClock& clock, double deadline_ms, IdleResult& r);
  void after_pages_rendered(const std::vector<PageIndex>& pages, IdleResult& r);
  void note_rate(const RenderWork& w);
  std::size_t run_cap(WorkClock& clock, double remaining_ms) const;
  std::size_t idle_run_cap(WorkClock& clock, double deadline_ms) const;
  double fallback_image_ms(WorkClock& clock, std::uint32_t k) const;  // predicted
  // Pages and fallback images in bands (idle_bands.cpp).
  bool bands_on() const;
  double page_ms(WorkClock& clock) const;  // one page's predicted render time, 0: unknown
  std::size_t pages_that_fit(WorkClock& clock, double remaining_ms) const;
  void note_page_ms(double ms);
  void note_band_ms_per_texel(double ms);  // bands of the resting frame
  // Renders `run` whole, or with bands on and no page fitting the time left, bands of its
  // first page until the deadline. False: the deadline came first.
  bool render_run_or_band(std::vector<PageIndex>& run, WorkClock& clock, double deadline_ms,
                          IdleResult& r);
  bool render_page_band(PageIndex p, WorkClock& clock, double deadline_ms, IdleResult& r);
  // The page in bands left by the last idle call, finished first. False: deadline.
  bool finish_page_band(WorkClock& clock, double deadline_ms, IdleResult& r);
  // Fallback image k whole, or with bands on where it does not fit the time left, in
  // bands until the deadline. False: the deadline came first.
  bool render_fallback_colour(std::uint32_t k, WorkClock& clock, double deadline_ms,
                              IdleResult& r);

  LightField lf_;
  VolumeRenderer& renderer_;
  std::unique_ptr<LightFieldBackend> backend_;
  EngineSettings settings_;
  PageStore store_;
  FallbackLightField fallback_;
  PageStoreSource source_;
  std::unique_ptr<PageCache> cache_;
  std::unique_ptr<ViewPageQuery> query_;
  std::unique_ptr<CacheStrategy> strategy_;
  std::unique_ptr<CacheFrameDriver> driver_;
  SourceLods lods_;
  std::string backend_note_;
  std::string depth_note_;
  // Depth layers from a background thread (depth_in_background): finished layers wait in
  // the worker until an idle call takes them in.
  struct DepthWorker;
  std::unique_ptr<DepthWorker> depth_worker_;
  void take_depth_layers(IdleResult& r);

  FrameResult result_;
  ComposedFrame composed_;
  ImageRGBA8 preview_;
  bool have_view_ = false;
  ViewParams last_view_;
  double last_time_ = 0.0;
  // The full-resolution frame rendered at rest, and the view it is valid for.
  ImageRGBA8 full_frame_;
  bool have_full_frame_ = false;
  ViewParams full_frame_view_;
  // A full-resolution frame being rendered in bands (full_frame_in_bands): rows done.
  ImageRGBA8 band_frame_;
  ViewParams band_view_;
  int band_rows_ = -1;  // -1: none in progress
  // Widening rings at rest: the view they are around, the ring and its unrendered pages.
  ViewParams ring_view_;
  int ring_ = -1;
  std::vector<PageIndex> ring_pages_;
  std::size_t ring_next_ = 0;
  int band_last_rows_ = 0;  // the last band of this frame and its wall time
  double band_last_ms_ = 0.0;
  // The page and the fallback image in bands, and their texels so far.
  Bands page_band_, fallback_band_;
  std::vector<std::uint8_t> band_page_texels_;
  ImageRGBA8 band_fallback_;
  double slow_page_ms_ = 0.0;      // recent slowest page render, decaying (wall clock)
  double slow_fallback_ms_ = 0.0;  // the same for fallback images
  double slow_band_ms_per_texel_ = 0.0;  // and for bands of the resting frame
  std::vector<std::uint32_t> fallback_order_;  // cameras by distance to the last view
  double texels_per_ms_ = 0.0;
  double page_texels_per_ms_ = 0.0;  // page runs only
  std::size_t last_run_pages_ = 0;
  double ms_per_render_ = 0.0;
  EngineStats stats_;
};

/// The light-field backend of this name: "cpu", "cuda" (when lfc_cuda is built and a
/// device answers) or "auto" (CUDA when possible, else CPU); `note` receives why the CPU
/// was chosen under "auto". Throws lfc::Error when "cuda" cannot be had.
std::unique_ptr<LightFieldBackend> make_backend(const std::string& name, const LightField& lf,
                                                const FallbackLightField& fallback,
                                                const EngineSettings& settings,
                                                std::string* note = nullptr);

/// The backend names this build offers ("cpu", and "cuda" with lfc_cuda).
std::vector<std::string> backend_names();

}  // namespace lfc::engine
