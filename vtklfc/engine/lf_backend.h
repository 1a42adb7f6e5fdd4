// Where the light field is cached and rendered, and where frames are composed: the
// engine's backend. The CPU backend (host slot pool, CPU ray sampling and compositor)
// always builds; the CUDA backend (cuda/engine/lf_backend.cuh: device page cache, render and
// compositor kernels) is chosen by make_backend (engine.h) when lfc_cuda is built and a
// device answers. Both run the
// same per-pixel bodies (core/lightfield/ray_sampling.h, core/compositor/compositor.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/cache/view_page_query.h"
#include "vtklfc/core/compositor/compositor_cpu.h"
#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/view.h"

namespace lfc::engine {

/// What the light-field render of a frame found, for the compositor decision.
struct LightFieldSummary {
  double weight_required = 0.0;
  double weight_missing = 0.0;
  /// Pixels whose samples disagree (spread >= kUncertainSpread): where the compositor
  /// blends in the preview, if it is rendered.
  std::uint64_t uncertain_pixels = 0;
  double missing_fraction() const {
    return weight_required > 0.0 ? weight_missing / weight_required : 0.0;
  }
};

/// The host images of a composed frame.
struct ComposedFrame {
  ImageRGBA8 colour;   ///< premultiplied RGBA8
  ImageGray8 sources;  ///< CompositorSource per pixel
  CompositorCounts counts;
};

class LightFieldBackend {
 public:
  virtual ~LightFieldBackend() = default;
  virtual std::string name() const = 0;
  /// One line: where pages are cached and frames rendered.
  virtual std::string description() const = 0;
  /// The cache capacity this backend offers for a request (the CUDA backend may give less,
  /// sized from the memory left after the volume renderer's textures).
  virtual std::uint64_t cache_capacity(std::uint64_t requested_bytes) = 0;
  /// Binds the host bookkeeping and the page source (the engine's page store).
  virtual void attach(PageCache& cache, const PageSource& source) = 0;
  /// Where the frame driver's loads go.
  virtual SlotUploader& uploader() = 0;
  /// The frame's cache work is done (CUDA: publish the device table).
  virtual void cache_step_done() {}
  /// A page became EMPTY after attach (rendered at idle time).
  virtual void page_marked_empty(PageIndex page) { (void)page; }
  /// Fallback image `camera` has been (re)rendered in `fallback`.
  virtual void fallback_image_updated(const FallbackLightField& fallback, std::uint32_t camera) {
    (void)fallback;
    (void)camera;
  }
  /// The strategies' page test for this backend (CPU: LightFieldPageQuery; CUDA: on the GPU,
  /// the same page lists).
  virtual std::unique_ptr<ViewPageQuery> make_page_query(int width, int height,
                                                         std::uint32_t tile_size,
                                                         int threads) = 0;
  /// Ray samples `view` (width x height) from the resident pages and the fallback;
  /// `view_pages` is the frame's page test (a superset of the pages the render reads).
  virtual LightFieldSummary render(const ViewParams& view, int width, int height,
                                   const std::vector<PageIndex>& view_pages) = 0;
  /// Composes the last rendered light-field frame with the other sources (null: not
  /// available this frame) into `out`; with a valid full volume the light field is not used.
  virtual void compose(const ImageRGBA8* full_volume, bool full_volume_valid,
                       const ImageRGBA8* preview, const SourceLods& lods,
                       const SpreadBlend& blend, ComposedFrame& out) = 0;
  /// The last rendered light-field frame's colour on the host (for diagnostics).
  virtual const ImageRGBA8& light_field_colour() = 0;
};

/// The CPU backend.
std::unique_ptr<LightFieldBackend> make_cpu_backend(const LightField& lf,
                                                    const FallbackLightField& fallback,
                                                    int threads, std::uint32_t tile_size);

}  // namespace lfc::engine
