// `lfcvr report`: what a report measured, shared by the run (cmd_vtk_report.cpp), the page
// (cmd_vtk_report_page.cpp) and the comparison of two reports (cmd_vtk_report_compare.cpp).
// Every figure here was measured in the run; a method that failed keeps its reason and no
// figures. summary.json is this model written out, and what --compare reads back.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfcvr::report {

/// One frame of one method, scored against the reference (VTK full resolution) of its view.
struct FrameScore {
  double time_s = 0;
  double ms = 0;  ///< the method's frame time (see Method::timing)
  double ssim = 0, ssim_object = 0;
  /// Pixel shares: full volume, cached light field, fallback, preview (LFCVR only).
  double full = 0, light_field = 0, fallback = 0, preview = 0;
  bool resting = false;  ///< LFCVR: the idle after this frame was a rest
  std::uint64_t pages_rendered = 0, pages_uploaded = 0;
  double missing = 0;
};

/// Stability figures of a method on one trace, against the preview's SSIM of each frame.
struct Stability {
  double min_ssim = 0;
  std::size_t worst_frame = 0;
  double seconds_below_preview = 0;  ///< frames more than 0.01 below the preview, in seconds
  int frames_to_recover = 0;         ///< from the worst frame; -1: not within the trace
};

struct Method {
  std::string id;      ///< file-name safe: "lfcvr-probability-32pages"
  std::string family;  ///< vtk-full, vtk-preview, light-field, lfcvr
  std::string label;   ///< for the reader: "LFCVR probability, idle 32pages"
  std::string timing;  ///< what `ms` is
  bool failed = false;
  std::string failure;  ///< why, with the frame it failed at
  std::vector<FrameScore> frames;
  // Summary (of frames; unset when failed).
  double mean_ssim = 0, mean_ssim_object = 0, min_ssim = 0, median_ms = 0, p95_ms = 0;
  double mean_ms = 0;              ///< the average frame rate's interval: the Pareto chart's x
  double share[4] = {0, 0, 0, 0};  ///< mean source shares (LFCVR)
  std::uint64_t pages_rendered = 0, pages_uploaded = 0;
  bool has_stability = false;
  Stability stability;         ///< on the frame SSIM
  Stability stability_object;  ///< on the object SSIM (a small object compresses the frame's)
  std::vector<std::string> worst_images;  ///< reference, method, SSIM map (report-relative)
};

struct TraceResult {
  std::string name;         ///< file-name safe
  std::string description;  ///< what breaks here
  std::string source;       ///< generator or file
  double fps = 25;
  std::size_t frames = 0;
  bool main = false;  ///< the trace of the Pareto chart and the camera sweep
  bool failed = false;
  std::string failure;
  std::vector<Method> methods;
};

struct CameraPoint {
  std::uint32_t cameras = 0;
  std::uint64_t pages = 0, stored = 0, empty = 0, bytes = 0;
  double build_s = 0;
  double mean_ssim = 0, mean_ssim_object = 0, min_ssim = 0, median_ms = 0;
  bool failed = false;
  std::string failure;
};

struct StackInfo {
  std::string path, shape, type, spacing, value_range;
  std::vector<double> histogram_x, histogram_count;  ///< bin centres, voxel counts
};

struct Report {
  std::string title;
  StackInfo stack;
  nlohmann::ordered_json machine, settings;  ///< string-valued, in order: shown as tables
  std::string commit, command_line, date;
  std::vector<TraceResult> traces;
  std::vector<CameraPoint> sweep;
  std::string default_method;  ///< the LFCVR setting of the triplets and the source mix
  double run_seconds = 0;
  std::string ssim_variant;
};

/// Fills each method's summary (means, medians, stability against `preview` of the trace).
void summarize(TraceResult& trace, const std::string& preview_id);
/// Pareto front of the successful methods of a trace (by mean frame time and mean SSIM):
/// true where no other method is both at least as fast and better.
std::vector<bool> pareto_front(const TraceResult& trace);

nlohmann::json to_json(const Report& r);
Report report_from_json(const nlohmann::json& j, const std::string& source);

/// Writes `dir`/report.html (images already under `dir`).
void write_report_page(const Report& r, const std::string& dir);
/// `lfcvr report --compare A B --out DIR`: DIR/report.html of two earlier reports.
void write_compare_page(const std::string& a, const std::string& b, const std::string& dir);

/// A colour of the SSIM map's scale (0 -> dark blue, 1 -> yellow; clamped).
void ssim_colour(double v, std::uint8_t rgb[3]);

}  // namespace lfcvr::report
