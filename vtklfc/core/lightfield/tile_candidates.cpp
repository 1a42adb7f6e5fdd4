#include "vtklfc/core/lightfield/tile_candidates.h"

#include <algorithm>
#include <numeric>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

void build_tile_candidates(const LightField& lf, const RenderParams& params,
                           std::uint32_t tile_size, TileCandidates& out) {
  const PinholeCamera& cam = params.camera;
  LFC_CHECK_MSG(tile_size >= 1, "tile size " << tile_size);
  LFC_CHECK_MSG(cam.width > 0 && cam.height > 0, "viewport " << cam.width << " x " << cam.height);
  out.tile_size = tile_size;
  out.tiles_x = (std::uint32_t(cam.width) + tile_size - 1) / tile_size;
  out.tiles_y = (std::uint32_t(cam.height) + tile_size - 1) / tile_size;
  const std::uint32_t tiles = out.tiles_x * out.tiles_y;
  out.offsets.assign(tiles + 1, 0);
  out.regions.assign(tiles, TileRegion{});
  out.cameras.clear();
  const CameraIndex& index = lf.index();
  const double r = double(params.aperture_radius);
  // Small tiles are grouped into blocks of about 64 pixels: the block's list comes from
  // the k-d tree, each tile's from filtering it with the same test (the block's list
  // holds every camera any of its pixels needs, so the smallest distance to it bounds
  // dmin, as README "Page testing" explains).
  const std::uint32_t group = tile_group_size(tile_size);
  std::vector<std::uint32_t> block, all, lists;
  std::vector<std::uint64_t> span(tiles, 0);  // (begin << 32 | count) into lists
  auto query = [&](const TileRegion& reg, std::vector<std::uint32_t>& found) {
    if (!reg.bounded) {
      if (all.size() != lf.camera_count()) {
        all.resize(lf.camera_count());
        std::iota(all.begin(), all.end(), 0u);
      }
      found = all;
      return;
    }
    double dmin = 0.0;
    index.nearest(reg.q, &dmin);
    index.within(reg.q, candidate_reach(r, reg, dmin), found);
  };
  for (std::uint32_t by = 0; by < out.tiles_y; by += group)
    for (std::uint32_t bx = 0; bx < out.tiles_x; bx += group) {
      const std::uint32_t ex = std::min(out.tiles_x, bx + group),
                          ey = std::min(out.tiles_y, by + group);
      bool block_rays = true;
      if (group > 1) {
        const int x0 = int(bx * tile_size), y0 = int(by * tile_size);
        const int x1 = std::min(cam.width, int(ex * tile_size));
        const int y1 = std::min(cam.height, int(ey * tile_size));
        const TileRegion breg = tile_region(lf.surface(), tile_rays(cam, x0, y0, x1, y1));
        block_rays = breg.rays;
        if (block_rays) query(breg, block);
      }
      for (std::uint32_t ty = by; ty < ey; ++ty)
        for (std::uint32_t tx = bx; tx < ex; ++tx) {
          const std::uint32_t t = ty * out.tiles_x + tx;
          if (!block_rays) continue;  // regions stay "no rays"
          const int x0 = int(tx * tile_size), y0 = int(ty * tile_size);
          const int x1 = std::min(cam.width, x0 + int(tile_size));
          const int y1 = std::min(cam.height, y0 + int(tile_size));
          const TileRegion reg = tile_region(lf.surface(), tile_rays(cam, x0, y0, x1, y1));
          out.regions[t] = reg;
          if (!reg.rays) continue;
          const std::size_t begin = lists.size();
          if (group == 1) {
            query(reg, block);
            lists.insert(lists.end(), block.begin(), block.end());
          } else if (!reg.bounded) {
            lists.insert(lists.end(), block.begin(), block.end());
          } else {
            double dub = 1e300;
            for (const std::uint32_t k : block)
              dub = std::min(dub, glm::length(index.point(k) - reg.q));
            const double reach = candidate_reach(r, reg, dub);
            for (const std::uint32_t k : block)
              if (glm::length(index.point(k) - reg.q) < reach) lists.push_back(k);
          }
          LFC_CHECK_MSG(lists.size() < 0xffffffffu, "tile candidate lists overflow");
          span[t] = (std::uint64_t(begin) << 32) | std::uint64_t(lists.size() - begin);
        }
    }
  // Blocks visit tiles out of row order: lay the lists out in tile order.
  out.cameras.resize(lists.size());
  std::uint32_t at = 0;
  for (std::uint32_t t = 0; t < tiles; ++t) {
    const std::uint32_t begin = std::uint32_t(span[t] >> 32), n = std::uint32_t(span[t]);
    std::copy(lists.begin() + begin, lists.begin() + begin + n, out.cameras.begin() + at);
    at += n;
    out.offsets[t + 1] = at;
  }
  // The listed cameras' per-frame records (ray sampling reads only these), and those of
  // their slab images (image s * N + k).
  const std::uint32_t n = lf.camera_count();
  out.sample_cameras.resize(lf.image_count());
  std::vector<std::uint8_t> done(n, 0);
  for (const std::uint32_t k : out.cameras)
    if (!done[k]) {
      done[k] = 1;
      for (std::uint32_t j = k; j < lf.image_count(); j += n)
        out.sample_cameras[j] =
            make_sample_camera(lf.camera(j), lf.layout().camera(j), cam, params.focal_depth);
    }
}

}  // namespace lfc
