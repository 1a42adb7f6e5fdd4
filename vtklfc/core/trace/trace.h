// Navigation traces: timestamped camera parameter sets, replayed identically for every
// method being compared (DESIGN.md §3). Generators and JSON reading/writing live beside
// this header.
#pragma once

#include <string>
#include <vector>

#include "vtklfc/core/view.h"

namespace lfc {

struct TraceFrame {
  double time_s = 0.0;  ///< seconds since the start of the trace, strictly increasing
  ViewParams view;
};

struct Trace {
  std::string name;       ///< e.g. "orbit", "reversal", or the recording's name
  double frame_rate = 25.0;  ///< frames per second the trace was generated or recorded at
  std::vector<TraceFrame> frames;
};

}  // namespace lfc
