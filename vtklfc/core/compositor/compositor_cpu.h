// CPU launcher of the per-pixel compositor (compositor.h): composes a frame from host
// images, fills the per-pixel source map and the source-colour view, and counts pixels per
// source. The reference the CUDA kernel (cuda/compositor/compositor.cuh) is tested against.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "vtklfc/core/compositor/compositor.h"
#include "vtklfc/core/image.h"
#include "vtklfc/core/view.h"

namespace lfc {

/// A frame's sources on the host; an empty image is "not available".
struct CompositorFrame {
  const ImageRGBA8* full_volume = nullptr;
  /// The camera the full volume was rendered for equals the current one (see same_view).
  bool full_volume_valid = false;
  const ImageRGBA8* light_field = nullptr;
  const ImageGray8* light_field_lod = nullptr;  ///< kLfLod* per pixel
  const ImageRGBA8* preview = nullptr;
  SourceLods lods;
  /// LightFieldFrame::spread per pixel (null or empty: no blending with the preview).
  const ImageGray8* light_field_spread = nullptr;
  SpreadBlend blend;
};

/// Pixels taken from each source (indexed by CompositorSource).
struct CompositorCounts {
  std::array<std::uint64_t, kCompositorSourceCount> pixels{};
  std::uint64_t operator[](CompositorSource s) const { return pixels[std::size_t(s)]; }
  std::uint64_t total() const;
};

/// The LODs of SourceLods for a fallback light field of `fallback_factor` (full-resolution
/// texels per fallback texel, per axis) and a preview at `preview_factor` times the pixel
/// spacing of the full rendering (both >= 1; throws lfc::Error otherwise).
SourceLods make_source_lods(double fallback_factor, double preview_factor);

/// True when two views give the same camera (every parameter equal within `tolerance`,
/// azimuth modulo 360): the full-resolution volume rendering of `rendered` is valid for
/// `current` only then.
bool same_view(const ViewParams& rendered, const ViewParams& current, double tolerance = 1e-9);

/// Checks that the frame's available images are `width` x `height`; throws lfc::Error naming
/// the first one that is not.
void check_compositor_frame(const CompositorFrame& frame, int width, int height);

/// The flat view of a frame for per-pixel code (images must have been checked).
CompositorView make_compositor_view(const CompositorFrame& frame, int width, int height);

/// Composes every pixel: `colour` gets the chosen premultiplied RGBA8, `sources` the
/// CompositorSource per pixel, `source_view` (if not null) the source colours. Outputs are
/// resized to width x height. Returns the per-source pixel counts.
CompositorCounts composite_cpu(const CompositorFrame& frame, int width, int height,
                               ImageRGBA8& colour, ImageGray8& sources,
                               ImageRGBA8* source_view = nullptr);

/// "full volume" / "full light field" / "fallback" / "preview" / "none".
const char* to_string(CompositorSource s);

}  // namespace lfc
