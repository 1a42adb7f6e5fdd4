// The per-pixel level-of-detail compositor of light-field-cached volume rendering
// (DESIGN.md §3, paper sec. 5.1): every pixel of a frame is taken from the source with the
// highest level of detail among the full-resolution volume rendering (valid only for the
// camera it was rendered for), the cached full-resolution light field, the fallback light
// field and the volume renderer's fast preview; the source-colour view shows the choice.
// Header-only LFC_HOST_DEVICE code without STL, so the CPU launcher (compositor_cpu.h) and
// the CUDA kernel (cuda/compositor/compositor.cuh) run this one body. Depends on host_device.h and
// lightfield/ray_sampling's PixelLod values (restated here as plain constants).
#pragma once

#include <cstddef>
#include <cstdint>

#include "vtklfc/core/host_device.h"

namespace lfc {

/// Where a composed pixel came from.
enum class CompositorSource : std::uint8_t {
  None = 0,            ///< no source had the pixel: transparent
  FullVolume = 1,      ///< full-resolution volume rendering of this very camera
  FullLightField = 2,  ///< light field, every ray read a resident full-resolution page
  Fallback = 3,        ///< light field, some ray read the fallback light field
  Preview = 4,         ///< the volume renderer's fast (low level of detail) preview
};
constexpr int kCompositorSourceCount = 5;

/// The light-field renderer's per-pixel level of detail (lightfield/ray_sampling.h
/// PixelLod: 0 none, 1 fallback, 2 full); restated so the compositor needs only this header.
constexpr std::uint8_t kLfLodNone = 0;
constexpr std::uint8_t kLfLodFallback = 1;
constexpr std::uint8_t kLfLodFull = 2;

/// Level of detail of each source as log2 of its sampling rate relative to full
/// resolution: 0 is full resolution, -1 half the rate per axis, and so on. The compositor
/// takes the highest; on a tie the volume renderer's image wins over the light field (it
/// was rendered for exactly this camera, the light field is resampled), and the full
/// volume over the preview.
struct SourceLods {
  float full_volume = 0.f;
  float full_light_field = 0.f;
  float fallback = -3.f;  ///< -log2(fallback factor): factor 8 -> -3
  float preview = -1.f;   ///< -log2(preview sample distance): 2 -> -1
};

/// Where the light field's samples of a pixel disagree (its spread, byte units of
/// luminance standard deviation: ray_sampling.h PixelSample::spread) the preview is
/// blended in: weight 0 up to `lo`, rising linearly to 1 at `hi`. hi <= lo: off.
/// Measured (docs/engine.md, "Uncertain pixels"): with 1 % to 3 % of full scale the blend
/// is at least as good as the better of light field and preview on thin and thick stacks.
struct SpreadBlend {
  float lo = 2.55f;  ///< 1 % of full scale (kUncertainSpread)
  float hi = 7.65f;  ///< 3 %

  LFC_HOST_DEVICE bool on() const { return hi > lo; }
  /// The preview's weight for a pixel of spread code `s`.
  LFC_HOST_DEVICE float preview_weight(std::uint8_t s) const {
    const float t = (float(s) - lo) / (hi - lo);
    return t > 0.f ? (t < 1.f ? t : 1.f) : 0.f;
  }
};

/// The sources of one frame as flat views; a null image means "not available this frame".
/// All images are premultiplied RGBA8, width x height, row-major, row 0 at the top.
struct CompositorView {
  int width = 0;
  int height = 0;
  /// Full-resolution volume rendering; used only when full_volume_valid (the current
  /// camera is the one it was rendered for).
  const std::uint8_t* full_volume = nullptr;
  bool full_volume_valid = false;
  /// Light-field rendering and its per-pixel level of detail (kLfLod*).
  const std::uint8_t* light_field = nullptr;
  const std::uint8_t* light_field_lod = nullptr;
  /// The light field's spread codes per pixel (null: no blending).
  const std::uint8_t* light_field_spread = nullptr;
  const std::uint8_t* preview = nullptr;
  SourceLods lods;
  SpreadBlend blend;
};

/// The source-colour view (DESIGN.md): green full volume, red preview, grey full light
/// field, blue fallback, black where no source had the pixel. Opaque RGBA8.
LFC_HOST_DEVICE inline void source_colour(CompositorSource s, std::uint8_t* rgba) {
  std::uint8_t r = 0, g = 0, b = 0;
  switch (s) {
    case CompositorSource::FullVolume:
      g = 255;
      break;
    case CompositorSource::Preview:
      r = 255;
      break;
    case CompositorSource::FullLightField:
      r = g = b = 160;
      break;
    case CompositorSource::Fallback:
      b = 255;
      break;
    case CompositorSource::None:
      break;
  }
  rgba[0] = r;
  rgba[1] = g;
  rgba[2] = b;
  rgba[3] = 255;
}

/// The source of pixel i (= y * width + x): the available source of highest LOD; ties in
/// the order full volume, preview, full light field, fallback (see SourceLods).
LFC_HOST_DEVICE inline CompositorSource choose_source(const CompositorView& in, std::size_t i) {
  CompositorSource best = CompositorSource::None;
  float best_lod = 0.f;
  // Candidates in tie-break order; a later one must be strictly better to win.
  auto offer = [&](CompositorSource s, float lod) {
    if (best == CompositorSource::None || lod > best_lod) {
      best = s;
      best_lod = lod;
    }
  };
  if (in.full_volume && in.full_volume_valid)
    offer(CompositorSource::FullVolume, in.lods.full_volume);
  if (in.preview) offer(CompositorSource::Preview, in.lods.preview);
  if (in.light_field && in.light_field_lod) {
    const std::uint8_t lod = in.light_field_lod[i];
    if (lod == kLfLodFull)
      offer(CompositorSource::FullLightField, in.lods.full_light_field);
    else if (lod == kLfLodFallback)
      offer(CompositorSource::Fallback, in.lods.fallback);
  }
  return best;
}

/// Composes pixel i: writes its RGBA8 colour (premultiplied) to out_rgba, and returns the
/// source it came from. A light-field pixel whose samples disagree is blended with the
/// preview (SpreadBlend), where the preview is available; it counts as the preview's
/// once the preview's weight reaches one half.
LFC_HOST_DEVICE inline CompositorSource composite_pixel(const CompositorView& in, std::size_t i,
                                                        std::uint8_t* out_rgba) {
  CompositorSource s = choose_source(in, i);
  if ((s == CompositorSource::FullLightField || s == CompositorSource::Fallback) && in.preview &&
      in.light_field_spread && in.blend.on()) {
    // The weight in 1/256 steps and an integer blend: the same bytes on host and device.
    const std::uint32_t w =
        std::uint32_t(in.blend.preview_weight(in.light_field_spread[i]) * 256.f + 0.5f);
    if (w > 0u) {
      for (int c = 0; c < 4; ++c) {
        const std::uint32_t a = in.light_field[4 * i + c], b = in.preview[4 * i + c];
        out_rgba[c] = std::uint8_t((a * (256u - w) + b * w + 128u) >> 8);
      }
      return w >= 128u ? CompositorSource::Preview : s;
    }
  }
  const std::uint8_t* src = nullptr;
  switch (s) {
    case CompositorSource::FullVolume:
      src = in.full_volume;
      break;
    case CompositorSource::Preview:
      src = in.preview;
      break;
    case CompositorSource::FullLightField:
    case CompositorSource::Fallback:
      src = in.light_field;
      break;
    case CompositorSource::None:
      break;
  }
  for (int c = 0; c < 4; ++c) out_rgba[c] = src ? src[4 * i + c] : std::uint8_t(0);
  return s;
}

}  // namespace lfc
