// Seeded navigation-trace generators (DESIGN.md §3): the same TraceSpec always gives the
// same trace, bit for bit, so strategies and renderers are compared on identical input.
// Frame i is at time i / fps. Kinds, with what defines them:
//   orbit           azimuth at the constant rate speed (elevation at elevation_speed)
//   accelerate      azimuth rate rising linearly from 0 to speed over the trace
//   decelerate      azimuth rate falling linearly from speed to 0
//   reversal        orbit at +speed, then at -speed from a seeded time in the middle third
//   zigzag          azimuth as a triangle wave of rate +-speed and period zigzag_period
//   jumps           rests of seeded length (mean dwell) between discontinuous jumps to
//                   seeded directions at least jump_min degrees away
//   zoom-in         distance falling geometrically by zoom_factor over the trace
//   zoom-out        distance rising geometrically by zoom_factor
//   focus-sweep     focus rising linearly from focus_min to focus_max
//   aperture-sweep  aperture rising linearly from aperture_min to aperture_max
//   session         a seeded mix of 0.6-1.8 s segments (orbits both ways, rests, tilts, zooms,
//                   focus and aperture changes, jumps), as a user might navigate
// Parameters not named by a kind stay at the start view's values.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vtklfc/core/trace/trace.h"

namespace lfc {

struct TraceSpec {
  std::string kind = "orbit";
  int frames = 250;  ///< 10 s at the default 25 frames/s
  double fps = 25.0;
  std::uint64_t seed = 1;
  ViewParams start;              ///< first view (ViewParams defaults: az 30, el 30, distance 3,
                                 ///< fov 30, focus 0, aperture 0)
  double speed = 30.0;           ///< azimuth rate, degrees per second (peak for accelerate...)
  double elevation_speed = 0.0;  ///< orbit: elevation rate, degrees per second
  double zigzag_period = 2.0;    ///< seconds per full back-and-forth
  double dwell = 0.8;            ///< jumps: mean rest between jumps, seconds
  double jump_min = 30.0;        ///< jumps: smallest turn of the view direction, degrees
  double zoom_factor = 2.0;      ///< zoom-in / zoom-out: distance ratio over the trace, > 1
  double focus_min = -0.5;       ///< focus-sweep range, bounding radii
  double focus_max = 0.5;
  double aperture_min = 0.0;  ///< aperture-sweep range, mean camera spacings
  double aperture_max = 3.0;
};

/// The generator kinds, in the order of the list above.
const std::vector<std::string>& trace_kinds();

/// Generates the trace; throws lfc::Error for an unknown kind or bad parameters (naming
/// the parameter). The trace's name is the kind and its generator field the
/// `lfcvr trace generate` arguments that reproduce it.
Trace generate_trace(const TraceSpec& spec);

}  // namespace lfc
