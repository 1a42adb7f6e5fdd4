// What the engine needs of a volume renderer, and nothing more: a full-resolution frame,
// a fast preview frame, light-field pages and fallback images rendered into host storage.
// vtklfc/vtk implements it with VTK (VtkVolumeRenderer); tests implement it with analytic
// images. The engine never sees VTK, Qt or a display.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/error.h"
#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/depth_field.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/view.h"

namespace lfc::engine {

/// What one call that renders pages or fallback images did.
struct RenderWork {
  std::uint64_t pages = 0;    ///< pages (or fallback images) finished
  std::uint64_t stored = 0;   ///< of those: non-empty pages now stored
  std::uint64_t empty = 0;    ///< of those: EMPTY pages
  std::uint64_t renders = 0;  ///< volume renders
  std::uint64_t texels = 0;   ///< texels rendered (including ones not asked for)
  double seconds = 0.0;       ///< wall time of the call
  RenderWork& operator+=(const RenderWork& o) {
    pages += o.pages;
    stored += o.stored;
    empty += o.empty;
    renders += o.renders;
    texels += o.texels;
    seconds += o.seconds;
    return *this;
  }
};

/// Renders depth layers on any thread (e.g. a background worker while the volume renderer
/// keeps rendering on its own): camera k's layer, its planes of w x h depths each
/// (depth_field.h), into `out`.
class DepthLayerSource {
 public:
  virtual ~DepthLayerSource() = default;
  virtual void render(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                      std::vector<float>& out) const = 0;
};

class VolumeRenderer {
 public:
  virtual ~VolumeRenderer() = default;
  /// One line for logs and reports: the ray caster and where it runs.
  virtual std::string description() const = 0;
  /// The full-resolution frame of `view`, width x height, premultiplied RGBA, row 0 at top.
  virtual ImageRGBA8 render_full(const ViewParams& view, int width, int height) = 0;
  /// Rows [y0, y1) of render_full(view, width, height), the same pixels (width x (y1 - y0)):
  /// the engine renders a resting frame in bands when one render would block a viewer's
  /// event loop too long. The default renders the whole frame and crops it.
  virtual ImageRGBA8 render_full_rows(const ViewParams& view, int width, int height, int y0,
                                      int y1);
  /// The fast preview at level of detail `lod` (>= 1: a ray every lod pixels), same size.
  virtual ImageRGBA8 render_preview(const ViewParams& view, int width, int height,
                                    double lod) = 0;
  /// Renders `pages` of the light field (global page indices, given in this order; the
  /// engine passes pages of one camera) into `store`: one render per page-aligned rectangle.
  virtual RenderWork render_pages(const PageIndex* pages, std::size_t count, PageStore& store) = 0;
  /// Whether render_page_rows and render_fallback_rows render the same texels as
  /// render_pages and render_fallback_image (a ray caster whose rays do not depend on the
  /// render's window).
  virtual bool renders_bands() const { return false; }
  /// Page-local rows [y0, y1) of `page`, the texels render_pages stores for them, written
  /// at their rows of `texels` (page_size x page_size RGBA8; rows below the camera's image
  /// stay untouched): a page that takes longer than an idle slice renders in bands.
  /// `pages` of the result stays 0 (the page is finished when its last band is in).
  virtual RenderWork render_page_rows(PageIndex page, std::uint32_t y0, std::uint32_t y1,
                                      std::uint8_t* texels) {
    (void)page, (void)y0, (void)y1, (void)texels;
    throw Error("this volume renderer renders no page rows");
  }
  /// Rows [y0, y1) of fallback image `camera` (its fallback_width x (y1 - y0) texels), the
  /// texels render_fallback_image gives them.
  virtual ImageRGBA8 render_fallback_rows(std::uint32_t camera, std::uint32_t y0, std::uint32_t y1) {
    (void)camera, (void)y0, (void)y1;
    throw Error("this volume renderer renders no fallback rows");
  }
  /// Renders fallback image `camera` into `fallback` and marks it filled.
  virtual RenderWork render_fallback_image(std::uint32_t camera, FallbackLightField& fallback) = 0;
  /// Whether render_depth_image works for the current scene (else why not).
  virtual bool can_render_depth(std::string* why) const {
    if (why) *why = "this volume renderer renders no depth layers";
    return false;
  }
  /// Renders camera `camera`'s depth layer into `depth` (depth_field.h). Texels count as
  /// the rays cast.
  virtual RenderWork render_depth_image(std::uint32_t camera, DepthField& depth,
                                        DepthEstimate estimate) {
    (void)camera, (void)depth, (void)estimate;
    throw Error("this volume renderer renders no depth layers");
  }
  /// The same layers from a source that may run on another thread (it must stay valid
  /// while it is held, even after the scene changes); null: only render_depth_image.
  /// `planes`: DepthField::planes of the images it renders.
  virtual std::shared_ptr<const DepthLayerSource> depth_layer_source(std::uint32_t factor,
                                                                     DepthEstimate estimate,
                                                                     std::uint32_t planes) {
    (void)factor, (void)estimate, (void)planes;
    return nullptr;
  }
};

}  // namespace lfc::engine
