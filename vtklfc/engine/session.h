// `lfcvr session`: the LFCVR loop headless and reproducible. A navigation trace is
// replayed frame by frame through one Engine; between frames the engine gets its idle
// share of the frame interval, and the whole of a pause (a gap in the trace's clock, or
// frames that repeat the view) as resting idle time. The idle budget is either wall-clock
// milliseconds (the real machine) or pages on a model clock (the same pages rendered on
// any machine). After the loop, outside every timed part, each composed frame (and the
// preview of the same view) is scored by SSIM against the full-resolution frame.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vtklfc/core/image.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/engine/engine.h"

namespace lfc::engine {

/// Idle time per frame interval.
struct IdleBudget {
  enum class Unit { Share, Milliseconds, Pages };
  Unit unit = Unit::Share;
  double amount = 0.5;
  /// "50%" (share of the frame interval), "8ms" (wall clock), "32pages" (model clock:
  /// one page of texels per unit). Throws lfc::Error otherwise.
  static IdleBudget parse(const std::string& text);
  std::string to_string() const;
};

struct SessionSettings {
  IdleBudget idle;
  /// A gap between trace frames longer than this many frame intervals is a pause.
  double pause_intervals = 1.5;
  /// Texel rate of the model clock for a millisecond budget (0: wall clock).
  double model_texels_per_ms = 0.0;
  bool score = true;          ///< SSIM against full resolution after the loop
  bool keep_images = false;   ///< keep every composed frame, source map and reference
  glm::vec3 background{0.f};  ///< SSIM luminance is taken over this
  /// Called after every frame (and during scoring); return false to cancel.
  std::function<bool(const std::string& stage, std::size_t done, std::size_t total)> progress;
};

struct SessionFrame {
  FrameResult frame;
  IdleResult idle;             ///< idle work after this frame
  double idle_budget_ms = 0;   ///< on the idle clock
  bool resting = false;        ///< the idle after this frame was resting (pause or rest)
  double gap_s = 0.0;          ///< to the next frame
  bool fallback_complete = false;
  std::uint64_t resident_pages = 0;  ///< after the frame
  std::uint64_t stored_pages = 0;    ///< in the page store after the idle
  double ssim = -1.0;          ///< composed vs full resolution (-1: not scored)
  double preview_ssim = -1.0;  ///< preview of the same view vs full resolution
  /// The same over the object's footprint (SsimResult::object_mean): the frame SSIM of a
  /// small object in a large black frame is mostly the black.
  double object_ssim = -1.0, preview_object_ssim = -1.0;
  double reference_ms = 0.0;   ///< the full-resolution render for scoring (not in the loop)
};

struct SessionResult {
  std::vector<SessionFrame> frames;
  std::string clock;  ///< "wall" or "model (...)"
  bool cancelled = false;
  // With keep_images:
  std::vector<ImageRGBA8> composed, sources, references, previews;
};

/// Replays `trace` through `engine` (fresh or seeded); `renderer` renders the references.
SessionResult run_session(Engine& engine, VolumeRenderer& renderer, const Trace& trace,
                          const SessionSettings& settings);

/// Summary figures over a session's frames.
struct SessionSummary {
  std::size_t frames = 0, scored = 0;
  double mean_ssim = 0, min_ssim = 0, mean_preview_ssim = 0;
  double mean_object_ssim = 0, min_object_ssim = 0, mean_preview_object_ssim = 0;
  /// Frames after the fallback was complete whose SSIM is below the preview's by > 0.01.
  std::size_t below_preview = 0, after_fallback = 0;
  double worst_below_preview = 0;  ///< largest preview_ssim - ssim after the fallback
  double median_frame_ms = 0, p95_frame_ms = 0, max_frame_ms = 0;
  /// Medians of the frame's parts over the frames that had them (moving frames).
  double median_cache_ms = 0, median_light_field_ms = 0, median_compose_ms = 0;
  double median_preview_ms = 0;  ///< over frames that rendered the preview
  std::size_t preview_frames = 0;
  /// The full-resolution VTK frame of the same views (scoring), median: the frame time of
  /// plain volume rendering on this machine, beside the engine's.
  double median_reference_ms = 0;
  double mean_missing = 0;
  double fraction[kCompositorSourceCount] = {};  ///< mean over frames
  std::uint64_t pages_rendered = 0, pages_uploaded = 0, full_frames = 0;
  double first_complete_fallback_s = -1;  ///< trace time of the first frame with it
};
SessionSummary summarize(const SessionResult& r);

/// A compositor source map as colours (source_colour: paper fig. 8), opaque.
ImageRGBA8 source_view(const ImageGray8& sources);

}  // namespace lfc::engine

namespace lfc::engine {

/// The default session trace: `frames` moving frames of an orbit at 30 degrees per second
/// with the elevation swinging between 15 and 45 degrees, at `fps`, and after each third
/// a rest of `pause_s` seconds (the same view, frame after frame, as a viewer records it):
/// a user turning the stack, stopping to look, and turning on.
Trace default_session_trace(int frames, double fps, double pause_s = 2.0);

}  // namespace lfc::engine
