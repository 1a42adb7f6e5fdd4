// What the viewer draws over a frame before showing it, into the image itself (so that a
// screenshot holds it too): an axes triad (x red, y green, z blue, the stack's axes as the
// camera sees them) and a scale bar of a round length at the depth of the volume centre.
#pragma once

#include <string>

#include "vtklfc/core/image.h"
#include "vtklfc/core/view.h"
#include "vtklfc/core/volume.h"

namespace lfcvr::viewer {

struct OverlayOptions {
  bool axes = true;
  bool scale_bar = true;
  std::string unit = "µm";  ///< world unit of the volume grid ("px" when uncalibrated)
};

/// A premultiplied frame over black, opaque, ready for the screen.
lfc::ImageRGBA8 over_black(const lfc::ImageRGBA8& premultiplied);

/// Draws the overlays into opaque `image` for `view` of a volume with `bounds`; returns the
/// scale bar's label (e.g. "20 µm"), empty without a bar.
std::string draw_overlay(lfc::ImageRGBA8& image, const lfc::ViewParams& view,
                         const lfc::Box& bounds, const OverlayOptions& options);

/// The round length (1, 2 or 5 times a power of ten) nearest below `length`.
double round_length(double length);

}  // namespace lfcvr::viewer
