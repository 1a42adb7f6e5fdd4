#include "vtklfc/core/lightfield/page_testing.h"

#include <algorithm>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

void PageTester::run(const LightField& lf, const RenderParams& params, const TileCandidates& tiles,
                     std::vector<PageIndex>& out) {
  const PinholeCamera& cam = params.camera;
  LFC_CHECK_MSG(
      tiles.offsets.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y + 1 &&
          tiles.tiles_x == (std::uint32_t(cam.width) + tiles.tile_size - 1) / tiles.tile_size &&
          tiles.tiles_y == (std::uint32_t(cam.height) + tiles.tile_size - 1) / tiles.tile_size,
      "tile candidate lists do not match the view");
  const PageLayout& layout = lf.layout();
  const std::size_t words = (std::size_t(layout.page_count()) + 63) / 64;
  if (bits_.size() != words) bits_.assign(words, 0);
  words_.clear();
  const std::uint32_t P = layout.page_size();
  const double tf = double(params.focal_depth);
  const double r = double(params.aperture_radius);
  const CameraIndex& index = lf.index();
  auto mark_rect = [&](const CameraPages& c, const TexelRect& rect) {
    const std::uint32_t px0 = rect.x0 / P, px1 = rect.x1 / P, py0 = rect.y0 / P, py1 = rect.y1 / P;
    for (std::uint32_t py = py0; py <= py1; ++py) {
      const PageIndex row = c.first_page + py * c.tiles_x;
      for (std::uint32_t px = px0; px <= px1; ++px) {
        const PageIndex page = row + px;
        std::uint64_t& word = bits_[page >> 6];
        if (word == 0) words_.push_back(page >> 6);
        word |= std::uint64_t(1) << (page & 63);
      }
    }
  };
  // Marks the pages camera k's footprint of pixel rectangle [x0, x1) x [y0, y1) covers.
  // Where one pixel step jumps pages (a focal plane through the cameras magnifies F onto
  // S_k without bound), the rectangle's pixels are projected one by one instead: the
  // same bound for a single ray, so still conservative, and as tight as sampling.
  auto mark = [&](std::uint32_t k, const TileFocalQuad& quad, int x0, int y0, int x1, int y1) {
    TexelRect rect;
    const LFCamera& lfc = lf.camera(k);
    if (!tile_footprint(lfc, quad, rect)) return;
    const CameraPages& c = layout.camera(k);
    const std::uint64_t pages =
        std::uint64_t(rect.x1 / P - rect.x0 / P + 1) * (rect.y1 / P - rect.y0 / P + 1);
    const std::uint64_t pixels = std::uint64_t(x1 - x0) * std::uint64_t(y1 - y0);
    if (pages <= 2 * pixels + 4) {
      mark_rect(c, rect);
      return;
    }
    TileFocalQuad one;
    one.error = quad.error;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const glm::dvec3 f = glm::dvec3(cam.eye) + tf * pixel_direction_d(cam, x + 0.5, y + 0.5);
        one.f[0] = one.f[1] = one.f[2] = one.f[3] = f;
        if (tile_footprint(lfc, one, rect)) mark_rect(c, rect);
      }
  };
  // A rectangle with the cameras that may serve its pixels (a superset of what each
  // pixel needs). When the region's ball is loose against the reach of the aperture or
  // nearest-camera test, the rectangle is split and the cameras filtered again, with
  // the same test as the candidate lists (README "Page testing"; tile_candidates.h).
  scratch_.clear();
  std::vector<Job>& jobs = jobs_;  // depth-first, so scratch_ only grows within a tile
  const bool have_regions = tiles.regions.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y;
  for (std::uint32_t ty = 0; ty < tiles.tiles_y; ++ty)
    for (std::uint32_t tx = 0; tx < tiles.tiles_x; ++tx) {
      const std::uint32_t t = ty * tiles.tiles_x + tx;
      const std::uint32_t begin = tiles.offsets[t], end = tiles.offsets[t + 1];
      if (begin == end) continue;
      const int x0 = int(tx * tiles.tile_size), y0 = int(ty * tiles.tile_size);
      const int x1 = std::min(cam.width, x0 + int(tiles.tile_size));
      const int y1 = std::min(cam.height, y0 + int(tiles.tile_size));
      scratch_.assign(tiles.cameras.begin() + begin, tiles.cameras.begin() + end);
      jobs.clear();
      jobs.push_back({x0, y0, x1, y1, 0, end - begin});
      bool top = true;
      while (!jobs.empty()) {
        const Job j = jobs.back();
        jobs.pop_back();
        const TileRays rays = tile_rays(cam, j.x0, j.y0, j.x1, j.y1);
        std::uint32_t first = j.first, count = j.count;
        bool split = false;
        // The tile's own region was found with its list; sub-rectangles compute theirs.
        const TileRegion reg =
            top && have_regions ? tiles.regions[t] : tile_region(lf.surface(), rays);
        top = false;
        if (!reg.rays) continue;
        if (reg.bounded && count > 1) {
          const double eps = 1e-5 * reg.scale;
          double dub = 1e300;
          for (std::uint32_t i = 0; i < count; ++i)
            dub = std::min(dub, glm::length(index.point(scratch_[first + i]) - reg.q));
          const double reach = std::max(r + eps, dub + reg.radius + eps);
          const double limit = reach + reg.radius;
          const std::uint32_t out_first = std::uint32_t(scratch_.size());
          for (std::uint32_t i = 0; i < count; ++i) {
            const std::uint32_t k = scratch_[first + i];
            if (glm::length(index.point(k) - reg.q) < limit) scratch_.push_back(k);
          }
          first = out_first;
          count = std::uint32_t(scratch_.size()) - out_first;
          split = count > 1 && reg.radius > kSplitSlack * reach;
        }
        const int w = j.x1 - j.x0, h = j.y1 - j.y0;
        if (split && (w >= 2 * kMinSplit || h >= 2 * kMinSplit)) {
          const int mx = w >= 2 * kMinSplit ? j.x0 + w / 2 : j.x1;
          const int my = h >= 2 * kMinSplit ? j.y0 + h / 2 : j.y1;
          jobs.push_back({j.x0, j.y0, mx, my, first, count});
          if (mx < j.x1) jobs.push_back({mx, j.y0, j.x1, my, first, count});
          if (my < j.y1) jobs.push_back({j.x0, my, mx, j.y1, first, count});
          if (mx < j.x1 && my < j.y1) jobs.push_back({mx, my, j.x1, j.y1, first, count});
          continue;
        }
        const TileFocalQuad quad = tile_focal_quad(rays, tf);
        for (std::uint32_t i = 0; i < count; ++i)
          mark(scratch_[first + i], quad, j.x0, j.y0, j.x1, j.y1);
      }
    }
  std::sort(words_.begin(), words_.end());
  out.clear();
  for (const std::uint32_t wi : words_) {
    std::uint64_t word = bits_[wi];
    while (word) {
      const int b = __builtin_ctzll(word);
      out.push_back(PageIndex(wi) * 64u + PageIndex(b));
      word &= word - 1;
    }
    bits_[wi] = 0;
  }
}

void PageTester::run(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                     std::vector<PageIndex>& out) {
  build_tile_candidates(lf, params, tile_size, tiles_);
  run(lf, params, tiles_, out);
}

void test_pages(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                std::vector<PageIndex>& out) {
  PageTester tester;
  tester.run(lf, params, tile_size, out);
}

}  // namespace lfc
