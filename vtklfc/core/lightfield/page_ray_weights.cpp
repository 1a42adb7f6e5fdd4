#include "vtklfc/core/lightfield/page_ray_weights.h"

#include <algorithm>
#include <cmath>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/lightfield/tile_candidates.h"

namespace lfc {

namespace {

/// A Reader (ray_sampling.h) that reads no texels: it credits each contributing ray's
/// weight (PixelRays::read_weight, set while a contribution reads its samples; with depth
/// slabs every slab's sample carries it) to the pages of its taps.
struct RayWeightRecorder {
  const PixelRays* rays = nullptr;
  PageDivider div;
  float* page_weight;
  std::vector<PageIndex>* touched;

  bool read(std::uint32_t, const SampleCamera& c, float ix, float iy, glm::vec4& colour) const {
    const float w = rays->read_weight;
    const PageTaps pt = page_taps(c, ix, iy, div);
    for (int i = 0; i < 4; ++i) {
      float& acc = page_weight[pt.page[i]];
      if (acc == 0.f) touched->push_back(pt.page[i]);
      acc += 0.25f * w + 1e-30f;  // never 0 once read, so `touched` lists it once
    }
    colour = glm::vec4(0.f);
    return false;
  }
};

}  // namespace

void page_ray_weights(const LightField& lf, const ViewParams& view, int width, int height,
                      std::uint32_t tile_size, const std::vector<PageIndex>& pages,
                      std::vector<float>& weights, int samples) {
  LFC_CHECK_MSG(width > 0 && height > 0 && samples > 0,
                "ray weights: viewport " << width << " x " << height);
  thread_local TileCandidates tiles;
  thread_local std::vector<float> page_weight;
  thread_local std::vector<PageIndex> touched;
  const RenderParams params = make_render_params(view, lf, width, height);
  build_tile_candidates(lf, params, tile_size, tiles);
  const RaySamplingInputs in =
      make_ray_sampling_inputs(lf, params, tiles, PageTableView{}, FallbackView{});
  page_weight.resize(lf.layout().page_count(), 0.f);
  touched.clear();
  const int stride =
      std::max(1, int(std::lround(std::sqrt(double(width) * height / double(samples)))));
  PixelRays rays;
  RayWeightRecorder rec{&rays, PageDivider(in.grid.page_size), page_weight.data(), &touched};
  for (int y = stride / 2; y < height; y += stride) {
    for (int x = stride / 2; x < width; x += stride) {
      // sample_pixel_with, spelled out so the recorder can watch this pixel's rays.
      if (!rays.begin(in, x, y)) continue;
      const std::uint32_t* cand;
      std::uint32_t n;
      in.tiles.list(in.tiles.tile_of(x, y), cand, n);
      for (std::uint32_t i = 0; i < n; ++i) rays.step(sample_camera_of(in, cand[i]), cand[i], rec);
      rays.finish(in, rec, [&](std::uint32_t k) { return sample_camera_of(in, k); });
    }
  }
  weights.resize(pages.size());
  for (std::size_t i = 0; i < pages.size(); ++i) weights[i] = page_weight[pages[i]];
  for (const PageIndex p : touched) page_weight[p] = 0.f;
}

}  // namespace lfc
