#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "vtklfc/core/cpu_dispatch.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling.h"

namespace lfc {

namespace {
std::uint8_t to_u8(float v) {
  const float c = v < 0.f ? 0.f : (v > 1.f ? 1.f : v);
  return std::uint8_t(std::lround(c * 255.f));
}

void check_tiles(const RenderParams& params, const TileCandidates& tiles) {
  const PinholeCamera& cam = params.camera;
  LFC_CHECK_MSG(cam.width > 0 && cam.height > 0, "viewport " << cam.width << " x " << cam.height);
  LFC_CHECK_MSG(
      tiles.tile_size >= 1 &&
          tiles.tiles_x == (std::uint32_t(cam.width) + tiles.tile_size - 1) / tiles.tile_size &&
          tiles.tiles_y == (std::uint32_t(cam.height) + tiles.tile_size - 1) / tiles.tile_size &&
          tiles.offsets.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y + 1,
      "tile candidate lists do not match the " << cam.width << " x " << cam.height << " viewport");
}

/// One image row: the hot loop, cloned for AVX2 + FMA (the shared body's fma_f is then an
/// instruction rather than a libm call; results are identical).
LFC_CPU_CLONES LFC_FLATTEN void render_row(const RaySamplingInputs& in, int y, bool float_colour,
                                           LightFieldFrame& out, double& total, double& missing,
                                           std::uint64_t& uncertain) {
  total = 0.0;
  missing = 0.0;
  uncertain = 0;
  for (int x = 0; x < in.params.camera.width; ++x) {
    const PixelSample s = sample_pixel(in, x, y);
    std::uint8_t* c = out.colour.at(x, y);
    for (int i = 0; i < 4; ++i) c[i] = to_u8(s.rgba[i]);
    if (float_colour)
      for (int i = 0; i < 4; ++i) out.colour_float.at(x, y)[i] = s.rgba[i];
    *out.missing.at(x, y) = s.required > 0.f ? s.missing / s.required : 0.f;
    *out.lod.at(x, y) = s.lod;
    *out.spread.at(x, y) = spread_code(s.spread);
    uncertain += s.spread >= kUncertainSpread ? 1u : 0u;
    total += s.required;
    missing += s.missing;
  }
}
}  // namespace

RaySamplingInputs make_ray_sampling_inputs(const LightField& lf, const RenderParams& params,
                                           const TileCandidates& tiles, const PageTableView& table,
                                           const FallbackView& fallback) {
  RaySamplingInputs in;
  in.surface = lf.surface();
  in.cameras = lf.camera_view();
  in.grid = lf.layout().view();
  in.table = table;
  in.fallback = fallback;
  in.tiles = tiles.view();
  in.params = params;
  in.slabs = lf.slab_count();
  return in;
}

void render_light_field_cpu(const LightField& lf, const RenderParams& params,
                            const TileCandidates& tiles, const PageTableView& table,
                            const FallbackView& fallback, LightFieldFrame& out,
                            const CpuRenderOptions& options) {
  check_tiles(params, tiles);
  LFC_CHECK_MSG(table.slot_of_page != nullptr, "no page table");
  LFC_CHECK_MSG(table.page_size == lf.page_size(), "page table has page size " << table.page_size
                                                                               << ", light field "
                                                                               << lf.page_size());
  LFC_CHECK_MSG(!fallback.available() || fallback.factor == lf.fallback_factor(),
                "fallback factor " << fallback.factor << ", light field " << lf.fallback_factor());
  const int w = params.camera.width, h = params.camera.height;
  out.colour = ImageRGBA8(w, h);
  out.missing = ImageF(w, h);
  out.lod = ImageGray8(w, h);
  out.spread = ImageGray8(w, h);
  out.colour_float = options.float_colour ? ImageRGBAF(w, h) : ImageRGBAF();
  const RaySamplingInputs in = make_ray_sampling_inputs(lf, params, tiles, table, fallback);
  std::vector<double> row_total(std::size_t(h), 0.0), row_missing(std::size_t(h), 0.0);
  std::vector<std::uint64_t> row_uncertain(std::size_t(h), 0);
  auto run_rows = [&](int first, int step) {
    for (int y = first; y < h; y += step)
      render_row(in, y, options.float_colour, out, row_total[std::size_t(y)],
                 row_missing[std::size_t(y)], row_uncertain[std::size_t(y)]);
  };
  int threads = options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, h));
  if (threads == 1) {
    run_rows(0, 1);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(run_rows, t, threads);
    for (std::thread& t : pool) t.join();
  }
  out.weight_required = 0.0;
  out.weight_missing = 0.0;
  out.uncertain_pixels = 0;
  for (int y = 0; y < h; ++y) {
    out.weight_required += row_total[std::size_t(y)];
    out.weight_missing += row_missing[std::size_t(y)];
    out.uncertain_pixels += row_uncertain[std::size_t(y)];
  }
}

void render_view_cpu(const LightField& lf, const ViewParams& view, int width, int height,
                     const PageTableView& table, const FallbackView& fallback, LightFieldFrame& out,
                     std::uint32_t tile_size, const CpuRenderOptions& options) {
  const RenderParams params = make_render_params(view, lf, width, height);
  TileCandidates tiles;
  build_tile_candidates(lf, params, tile_size, tiles);
  render_light_field_cpu(lf, params, tiles, table, fallback, out, options);
}

void pages_read_exact(const LightField& lf, const RenderParams& params, const TileCandidates& tiles,
                      std::vector<PageIndex>& out, const DepthView& depth) {
  check_tiles(params, tiles);
  FallbackView none;
  none.depth = depth;
  const RaySamplingInputs in = make_ray_sampling_inputs(lf, params, tiles, PageTableView{}, none);
  std::vector<std::uint8_t> read(lf.layout().page_count(), 0);
  const PageReadRecorder rec{&in, read.data()};
  for (int y = 0; y < params.camera.height; ++y)
    for (int x = 0; x < params.camera.width; ++x) sample_pixel_with(in, x, y, rec);
  out.clear();
  for (PageIndex p = 0; p < read.size(); ++p)
    if (read[p]) out.push_back(p);
}

}  // namespace lfc
