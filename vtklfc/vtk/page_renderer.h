// Light-field pages rendered through the VTK scene. Camera k's texels are rendered
// offscreen with OffscreenRenderer's projective-camera render at one pixel per texel,
// cut into P x P pages (an all-alpha-0 page becomes EMPTY and takes no storage) and put
// into the host page store; the fallback light field is rendered the same way through
// LightField::fallback_camera. The primitive is "render this list of pages", in the
// order given: the build renders every page in page order, the idle-time filler renders
// pages by probability. Consecutive pages of one camera are rendered together as one
// page-aligned texel rectangle (at most max_render_side texels a side, so a large camera
// image is rendered in tiles), because one VTK render of many texels costs far less than
// many renders of few. Progress (pages/s, ETA) is reported after every render, and the
// progress callback cancels by returning false.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/depth_slab.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {

/// Where a page-rendering job stands, passed to the progress callback after each render.
struct PageRenderProgress {
  std::uint64_t pages_done = 0;   ///< pages (or fallback images) finished so far
  std::uint64_t pages_total = 0;  ///< pages (or fallback images) asked for
  double seconds = 0.0;           ///< wall time since the job started
  double pages_per_second() const { return seconds > 0.0 ? double(pages_done) / seconds : 0.0; }
  /// Remaining time at the rate so far (0 before the first page).
  double eta_seconds() const {
    const double r = pages_per_second();
    return r > 0.0 ? double(pages_total - pages_done) / r : 0.0;
  }
};

/// Return false to stop after the current render (the pages finished so far stay stored).
using PageProgressFn = std::function<bool(const PageRenderProgress&)>;

/// What a page-rendering job did.
struct PageRenderResult {
  std::uint64_t pages = 0;      ///< pages (or fallback images) finished
  std::uint64_t stored = 0;     ///< of those: non-empty pages now stored
  std::uint64_t empty = 0;      ///< of those: EMPTY pages
  std::uint64_t renders = 0;    ///< VTK renders
  std::uint64_t texels = 0;     ///< texels rendered (including ones not asked for)
  double seconds = 0.0;         ///< wall time of the job
  double render_seconds = 0.0;  ///< of which VTK render and read-back
  bool cancelled = false;       ///< the progress callback asked to stop
  PageRenderResult& operator+=(const PageRenderResult& o);
};

struct PageRenderOptions {
  RenderQuality quality = RenderQuality::full();
  /// Largest side of one render, texels; rounded down to whole pages (at least one page).
  int max_render_side = 2048;
  /// A camera's pages are rendered as one rectangle when they fill at least this fraction
  /// of their bounding rectangle of pages, else one render per page.
  double min_fill = 0.5;
  /// Renders each camera's depth slab (depth_slab.h) instead of the whole volume: the
  /// pages of one layer of a two-slab light field.
  DepthSlab slab;
};

/// Renders pages and fallback images of one light field through one offscreen renderer.
/// The light field must outlive the page renderer.
class PageRenderer {
 public:
  PageRenderer(std::shared_ptr<VolumeScene> scene, const LightField& lf,
               MapperKind mapper = MapperKind::Gpu, const PageRenderOptions& options = {});

  const LightField& light_field() const { return lf_; }
  const PageRenderOptions& options() const { return options_; }
  OffscreenRenderer& renderer() { return renderer_; }
  const OffscreenRenderer& renderer() const { return renderer_; }
  /// Whether a page's texels do not depend on the window rendered around them (bands of a
  /// page, a page alone and the whole image agree): the GPU mapper's, unless the pages are
  /// clipped slabs, which the CPU ray caster renders (clipped_renderer).
  bool texels_independent_of_window() const;

  /// Renders `pages` (global page indices; duplicates are rendered once) into `store`,
  /// in the order given, grouping consecutive pages of one camera. The store must have
  /// the light field's layout.
  PageRenderResult render_pages(const std::vector<PageIndex>& pages, PageStore& store,
                                const PageProgressFn& progress = {});
  /// Page-local rows [y0, y1) of page p written at their rows of `texels` (page_size^2
  /// RGBA8, as the store holds a page), one render; rows below the image are untouched.
  /// The same texels as the page rendered whole where texels_independent_of_window().
  PageRenderResult render_page_rows(PageIndex p, std::uint32_t y0, std::uint32_t y1,
                                    std::uint8_t* texels);
  /// Every page of the light field, in page order (camera by camera).
  PageRenderResult render_all_pages(PageStore& store, const PageProgressFn& progress = {});

  /// Texels `[x0, x1) x [y0, y1)` of camera k at full resolution (clipped to its image).
  ImageRGBA8 render_texels(std::uint32_t k, std::uint32_t x0, std::uint32_t y0, std::uint32_t x1,
                           std::uint32_t y1);
  /// Camera k's whole full-resolution image, in page-aligned tiles when it is larger than
  /// max_render_side.
  ImageRGBA8 render_camera_image(std::uint32_t k);
  /// Rows [y0, y1) of camera k's fallback image, one render.
  ImageRGBA8 render_fallback_rows(std::uint32_t k, std::uint32_t y0, std::uint32_t y1);
  /// Camera k's fallback image (LightField::fallback_camera).
  ImageRGBA8 render_fallback_image(std::uint32_t k);
  /// Renders every fallback image that is not filled yet (all of them by default).
  PageRenderResult render_fallback(FallbackLightField& fallback,
                                   const PageProgressFn& progress = {}, bool only_missing = true);
  /// Renders the fallback images of `cameras`, in the order given (a rank's share of a
  /// distributed build).
  PageRenderResult render_fallback_images(FallbackLightField& fallback,
                                          const std::vector<std::uint32_t>& cameras,
                                          const PageProgressFn& progress = {});

 private:
  /// Texels [x0, x1) x [y0, y1) of image k through `cam` (its own or its fallback camera).
  ImageRGBA8 render_rect(std::uint32_t k, const LFCamera& cam, std::uint32_t x0, std::uint32_t y0,
                         std::uint32_t x1, std::uint32_t y1, PageRenderResult& stats);

  /// The renderer of image k's texels when its slab is clipped: VTK 9.1's GPU ray caster
  /// does not clip rays consistently on volumes whose voxel counts differ between axes
  /// (four slabs of a 96 x 96 x 12 volume composite to RMSE 11 from the whole image,
  /// drosophila's to 16; likely its clip code's per-axis cell-to-point mismatch,
  /// docs/lightfield.md), so clipped slabs are rendered by the fixed-point (CPU) ray
  /// caster, made on first use, whatever the mapper.
  OffscreenRenderer& clipped_renderer();

  const LightField& lf_;
  PageRenderOptions options_;
  OffscreenRenderer renderer_;
  std::unique_ptr<OffscreenRenderer> cpu_for_slabs_;  // with the GPU mapper, clipped_renderer()
};

/// A stable id of everything that decides how a transfer function looks (preset, window,
/// opacity ramp), for the light-field store's manifest: 16 hex digits.
std::string transfer_function_hash(const TransferFunction& tf);
/// A one-line description of a transfer function, e.g. "green, window 120..2200, ...".
std::string describe(const TransferFunction& tf);

}  // namespace lfc::scene
