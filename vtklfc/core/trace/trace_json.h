// JSON form of a navigation trace, and trace files. The text is deterministic: the same
// trace always gives the same bytes (numbers in their shortest round-trip form, one frame
// per line), so generated traces can be compared byte for byte.
//
//   {"format": "lfcvr-trace", "version": 1, "name": "orbit", "generator": "...",
//    "frame_rate": 25,
//    "frames": [
//     {"time": 0, "azimuth": 30, "elevation": 30, "distance": 3, "fov": 30, "focus": 0,
//      "aperture": 0},
//     ...]}
//
// Parameter keys are ViewParams::name(i) (degrees for angles, bounding radii for distance
// and focus, mean camera spacings for aperture). Reading needs "frame_rate", "frames" and
// every key of every frame; "format" and "version" are checked when present; unknown keys
// are ignored. Every error names the file and, where it applies, the frame.
#pragma once

#include <string>

#include "vtklfc/core/trace/trace.h"

namespace lfc {

/// Validates and serialises; throws lfc::Error for an invalid trace.
std::string trace_to_json(const Trace& trace);
/// Parses and validates; `source` names the text in error messages.
Trace trace_from_json(const std::string& text, const std::string& source = "trace");

/// Reads and validates a trace file.
Trace read_trace(const std::string& path);
/// Writes a trace file atomically (temporary file beside it, fsync, rename).
void write_trace(const std::string& path, const Trace& trace);

}  // namespace lfc
