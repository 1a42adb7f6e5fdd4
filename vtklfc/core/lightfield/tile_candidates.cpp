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
  out.cameras.clear();
  const CameraIndex& index = lf.index();
  const double r = double(params.aperture_radius);
  std::vector<std::uint32_t> found;
  for (std::uint32_t ty = 0; ty < out.tiles_y; ++ty)
    for (std::uint32_t tx = 0; tx < out.tiles_x; ++tx) {
      const std::uint32_t t = ty * out.tiles_x + tx;
      const int x0 = int(tx * tile_size), y0 = int(ty * tile_size);
      const int x1 = std::min(cam.width, x0 + int(tile_size));
      const int y1 = std::min(cam.height, y0 + int(tile_size));
      const TileRegion reg = tile_region(lf.surface(), tile_rays(cam, x0, y0, x1, y1));
      if (reg.rays) {
        if (!reg.bounded) {
          const std::size_t at = out.cameras.size();
          out.cameras.resize(at + lf.camera_count());
          std::iota(out.cameras.begin() + std::ptrdiff_t(at), out.cameras.end(), 0u);
        } else {
          // Float distance tests of ray sampling: a margin well above their error.
          const double eps = 1e-5 * reg.scale;
          double dmin = 0.0;
          index.nearest(reg.q, &dmin);
          const double reach = std::max(r + eps, dmin + reg.radius + eps) + reg.radius;
          index.within(reg.q, reach, found);
          out.cameras.insert(out.cameras.end(), found.begin(), found.end());
        }
      }
      LFC_CHECK_MSG(out.cameras.size() < 0xffffffffu, "tile candidate lists overflow");
      out.offsets[t + 1] = std::uint32_t(out.cameras.size());
    }
}

}  // namespace lfc
