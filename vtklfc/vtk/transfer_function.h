// Transfer functions for microscope stacks: a value window [lo, hi] chosen from the
// histogram (percentiles, so that a few hot pixels or a mostly dark stack do not wash the
// picture out), a colour preset (grey, green fluorescence, fire, inverted grey for EM) and
// an opacity ramp. Pure C++: volume_scene.cpp turns it into VTK's colour and opacity
// functions, and it can be tested without a display.
#pragma once

#include <string>
#include <vector>

#include "vtklfc/core/volume.h"

namespace lfc::scene {

enum class Preset { Grey, Green, Fire, Em, Red, Blue, Magenta, Cyan };

/// "grey", "green", "fire", "em", and the channel colours of a composite: "red", "blue",
/// "magenta", "cyan".
const char* to_string(Preset preset);
/// Parses a preset name (as to_string writes it; "gray" and "hot" are accepted too).
/// Throws lfc::Error listing the valid names.
Preset parse_preset(const std::string& name);
/// All preset names, for help texts and validators.
std::vector<std::string> preset_names();

/// One colour control point of a preset, at normalized window position t in [0, 1].
struct ColorPoint {
  double t, r, g, b;
};
/// The preset's colour ramp over the window, dark to bright (for Em: of the inverted value).
std::vector<ColorPoint> preset_colors(Preset preset);

/// Value window of a volume from its histogram.
struct Window {
  double lo = 0.0;
  double hi = 1.0;
};

/// Percentile window: `lo` at `lo_percent`, `hi` at `hi_percent` of all voxels (NaN
/// ignored). Exact histogram for 8- and 16-bit types, 65536 bins over the value range
/// otherwise; volumes over 64 M voxels are sampled. When the stack is so dark that both
/// percentiles coincide, `hi` is taken at `hi_percent` of the voxels brighter than `lo`
/// (then at the maximum), so a few bright structures in a black stack still show.
/// A constant volume gives [v, v + 1].
Window percentile_window(const Volume& volume, double lo_percent = 0.5, double hi_percent = 99.8);

/// Everything that decides how voxel values look.
struct TransferFunction {
  Preset preset = Preset::Green;
  Window window;  ///< values at and below lo are transparent, hi and above fully bright
  /// Opacity per `opacity_unit_distance` at the top of the window; it rises as
  /// `((t - opacity_start) / (1 - opacity_start))^opacity_gamma` across the window.
  double opacity_max = 0.35;
  double opacity_start = 0.08;
  double opacity_gamma = 1.5;
  /// World length over which `opacity_max` applies; <= 0 picks 1/100 of the bounding
  /// diameter, so the look does not depend on the number of slices.
  double opacity_unit_distance = 0.0;

  /// Opacity at normalized window position t (before the Em inversion).
  double opacity_at(double t) const;
};

/// The default transfer function for a volume: percentile window 0.5 - 99.8 %, `preset`.
TransferFunction default_transfer_function(const Volume& volume, Preset preset = Preset::Green);

}  // namespace lfc::scene
