// CPU launcher of ray sampling: runs sample_pixel over the image on std::threads (rows
// interleaved; every pixel independent, sums reduced in row order, so the output does not
// depend on the thread count) and fills the colour, missing-contribution and LOD images.
#pragma once

#include <cstdint>
#include <vector>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/fallback_view.h"
#include "vtklfc/core/lightfield/page_table.h"
#include "vtklfc/core/lightfield/ray_sampling.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/lightfield/tile_candidates.h"
#include "vtklfc/core/view.h"

namespace lfc {

class LightField;

/// One light-field rendering of a view.
struct LightFieldFrame {
  ImageRGBA8 colour;        ///< premultiplied RGBA
  ImageRGBAF colour_float;  ///< the same before rounding (filled when asked for)
  ImageF missing;           ///< per pixel: missing weight / required weight (0 if none)
  ImageGray8 lod;           ///< PixelLod per pixel
  ImageGray8 spread;        ///< spread_code(PixelSample::spread) per pixel
  /// Sum over pixels of the weights of the rays that read light-field texels (rays
  /// outside every window are known transparent and need no page).
  double weight_required = 0.0;
  double weight_missing = 0.0;  ///< ... of those whose full-resolution page was missing
  /// Pixels whose samples disagree by at least kUncertainSpread.
  std::uint64_t uncertain_pixels = 0;
  /// Missing ray contribution of the frame (DESIGN.md §3), in [0, 1]; 0 if no ray
  /// needed a page.
  double missing_fraction() const {
    return weight_required > 0.0 ? weight_missing / weight_required : 0.0;
  }
};

struct CpuRenderOptions {
  int threads = 0;            ///< 0: std::thread::hardware_concurrency()
  bool float_colour = false;  ///< also fill LightFieldFrame::colour_float
};

/// Ray sampling of every pixel of params.camera with the given candidate lists, cache
/// table and fallback light field (fallback.texels may be null).
void render_light_field_cpu(const LightField& lf, const RenderParams& params,
                            const TileCandidates& tiles, const PageTableView& table,
                            const FallbackView& fallback, LightFieldFrame& out,
                            const CpuRenderOptions& options = {});

/// As above for a view: builds the render parameters and T x T candidate lists.
void render_view_cpu(const LightField& lf, const ViewParams& view, int width, int height,
                     const PageTableView& table, const FallbackView& fallback, LightFieldFrame& out,
                     std::uint32_t tile_size = 16, const CpuRenderOptions& options = {});

/// The exact set of full-resolution pages ray sampling queries for this view (every page
/// one of its bilinear taps lies in), sorted: the ground truth that page testing bounds.
/// With `depth`, as depth-aware sampling reads them.
void pages_read_exact(const LightField& lf, const RenderParams& params, const TileCandidates& tiles,
                      std::vector<PageIndex>& out, const DepthView& depth = {});

/// The RaySamplingInputs of a light field for per-pixel code.
RaySamplingInputs make_ray_sampling_inputs(const LightField& lf, const RenderParams& params,
                                           const TileCandidates& tiles, const PageTableView& table,
                                           const FallbackView& fallback);

}  // namespace lfc
