// Navigation traces: timestamped camera parameter sets, replayed identically for every
// method being compared (DESIGN.md §3). Generators (trace_generate.h) and JSON reading and
// writing (trace_json.h) live beside this header.
//
// A valid trace has at least one frame, strictly increasing finite times from >= 0, a
// positive frame rate, and views with finite parameters, 0 < fov < 180, distance > 0 and
// aperture >= 0. Azimuth is not wrapped to [0, 360): it is continuous, so that differences
// of consecutive frames are angular velocities.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vtklfc/core/view.h"

namespace lfc {

struct TraceFrame {
  double time_s = 0.0;  ///< seconds since the start of the trace, strictly increasing
  ViewParams view;
};

struct Trace {
  std::string name;          ///< e.g. "orbit", "reversal", or the recording's name
  double frame_rate = 25.0;  ///< frames per second the trace was generated or recorded at
  std::vector<TraceFrame> frames;
  /// How the trace was made, e.g. the `lfcvr trace generate ...` command line that
  /// reproduces it; empty for recordings.
  std::string generator;
};

/// Most frames a trace may have (11 hours at 25 frames/s; the generator's limit too): a
/// longer file is refused with a clear error instead of exhausting memory.
constexpr std::size_t kMaxTraceFrames = 1000000;
/// Largest trace file read_trace opens (a frame is about 130 bytes of JSON).
constexpr std::uintmax_t kMaxTraceFileBytes = 256ull << 20;

/// Throws lfc::Error naming `source` (a file name, or "trace") and the first bad frame
/// when `trace` breaks one of the rules above, or has more than kMaxTraceFrames frames.
void validate_trace(const Trace& trace, const std::string& source = "trace");

/// Facts about a trace for `lfcvr trace show` and reports.
struct TraceSummary {
  std::size_t frames = 0;
  double duration_s = 0.0;  ///< last time minus first time
  double min[ViewParams::kCount] = {};
  double max[ViewParams::kCount] = {};
  double max_rate[ViewParams::kCount] = {};  ///< largest |change| per second between frames
  int azimuth_reversals = 0;  ///< sign changes of the azimuth velocity (ignoring rests)
  int jumps = 0;              ///< frame steps whose view direction turns by >= 20 degrees
  int rest_frames = 0;        ///< frames whose view equals the previous frame's
};
TraceSummary summarize(const Trace& trace);
/// Multi-line human-readable summary.
std::string describe(const Trace& trace);

/// Angle in degrees between the orbit directions of two views (0 for the same direction).
double view_direction_angle_deg(const ViewParams& a, const ViewParams& b);

}  // namespace lfc
