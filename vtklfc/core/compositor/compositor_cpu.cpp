#include "vtklfc/core/compositor/compositor_cpu.h"

#include <cmath>

#include "vtklfc/core/error.h"

namespace lfc {

std::uint64_t CompositorCounts::total() const {
  std::uint64_t n = 0;
  for (std::uint64_t c : pixels) n += c;
  return n;
}

SourceLods make_source_lods(double fallback_factor, double preview_factor) {
  if (!(fallback_factor >= 1.0) || !std::isfinite(fallback_factor))
    throw Error("compositor: fallback factor must be >= 1, got " + std::to_string(fallback_factor));
  if (!(preview_factor >= 1.0) || !std::isfinite(preview_factor))
    throw Error("compositor: preview factor must be >= 1, got " + std::to_string(preview_factor));
  SourceLods l;
  l.fallback = -float(std::log2(fallback_factor));
  l.preview = -float(std::log2(preview_factor));
  return l;
}

bool same_view(const ViewParams& rendered, const ViewParams& current, double tolerance) {
  for (int i = 0; i < ViewParams::kCount; ++i) {
    const double diff = rendered.get(i) - current.get(i);
    const double d = std::fabs(i == 0 ? wrap_degrees(diff) : diff);  // the azimuth wraps
    if (!(d <= tolerance)) return false;
  }
  return true;
}

namespace {
template <typename Img>
void check_size(const Img* img, const char* name, int width, int height) {
  if (!img || img->empty()) return;
  if (img->width != width || img->height != height)
    throw Error(std::string("compositor: ") + name + " image is " + std::to_string(img->width) +
                "x" + std::to_string(img->height) + ", frame is " + std::to_string(width) + "x" +
                std::to_string(height));
}
template <typename Img>
const std::uint8_t* pixels_or_null(const Img* img) {
  return img && !img->empty() ? img->pixels.data() : nullptr;
}
}  // namespace

void check_compositor_frame(const CompositorFrame& frame, int width, int height) {
  if (width <= 0 || height <= 0)
    throw Error("compositor: frame size must be positive, got " + std::to_string(width) + "x" +
                std::to_string(height));
  check_size(frame.full_volume, "full volume", width, height);
  check_size(frame.light_field, "light field", width, height);
  check_size(frame.light_field_lod, "light-field LOD", width, height);
  check_size(frame.light_field_spread, "light-field spread", width, height);
  check_size(frame.preview, "preview", width, height);
  const bool has_lf = frame.light_field && !frame.light_field->empty();
  const bool has_lod = frame.light_field_lod && !frame.light_field_lod->empty();
  if (has_lf != has_lod)
    throw Error("compositor: the light-field image and its LOD map must come together");
}

CompositorView make_compositor_view(const CompositorFrame& frame, int width, int height) {
  CompositorView v;
  v.width = width;
  v.height = height;
  v.full_volume = pixels_or_null(frame.full_volume);
  v.full_volume_valid = frame.full_volume_valid;
  v.light_field = pixels_or_null(frame.light_field);
  v.light_field_lod = pixels_or_null(frame.light_field_lod);
  v.light_field_spread = pixels_or_null(frame.light_field_spread);
  v.preview = pixels_or_null(frame.preview);
  v.lods = frame.lods;
  v.blend = frame.blend;
  return v;
}

CompositorCounts composite_cpu(const CompositorFrame& frame, int width, int height,
                               ImageRGBA8& colour, ImageGray8& sources, ImageRGBA8* source_view) {
  check_compositor_frame(frame, width, height);
  const CompositorView v = make_compositor_view(frame, width, height);
  colour = ImageRGBA8(width, height);
  sources = ImageGray8(width, height);
  if (source_view) *source_view = ImageRGBA8(width, height);
  CompositorCounts counts;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  for (std::size_t i = 0; i < n; ++i) {
    const CompositorSource s = composite_pixel(v, i, colour.pixels.data() + 4 * i);
    sources.pixels[i] = std::uint8_t(s);
    if (source_view) source_colour(s, source_view->pixels.data() + 4 * i);
    ++counts.pixels[std::size_t(s)];
  }
  return counts;
}

const char* to_string(CompositorSource s) {
  switch (s) {
    case CompositorSource::FullVolume:
      return "full volume";
    case CompositorSource::FullLightField:
      return "full light field";
    case CompositorSource::Fallback:
      return "fallback";
    case CompositorSource::Preview:
      return "preview";
    case CompositorSource::None:
      return "none";
  }
  return "?";
}

}  // namespace lfc
