#include "vtklfc/core/lightfield/page_testing.h"

#include <algorithm>
#include <cmath>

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
  LFC_CHECK_MSG(lf.camera_count() < kSettled, "page testing: " << lf.camera_count() << " cameras");
  const PageLayout& layout = lf.layout();
  const std::size_t words = (std::size_t(layout.page_count()) + 63) / 64;
  if (bits_.size() != words) bits_.assign(words, 0);
  words_.clear();
  stats_ = Stats{};
  const std::uint32_t P = layout.page_size();
  const double tf = double(params.focal_depth);
  const double r = double(params.aperture_radius);
  const CameraIndex& index = lf.index();
  // This view's footprint records of the listed cameras (page testing projects no other).
  if (fstamp_.size() != lf.camera_count()) {
    fstamp_.assign(lf.camera_count(), 0u);
    fcams_.resize(lf.camera_count());
    run_ = 0;
  }
  if (++run_ == 0) {
    std::fill(fstamp_.begin(), fstamp_.end(), 0u);
    run_ = 1;
  }
  for (const std::uint32_t k : tiles.cameras)
    if (fstamp_[k] != run_) {
      fstamp_[k] = run_;
      fcams_[k] = footprint_camera(lf.camera(k), cam, tf);
    }
  auto dist2 = [](const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 d = a - b;
    return glm::dot(d, d);
  };
  // Pages [px0, px1] x [py0, py1] of camera c: all marked already?
  auto covered = [&](const CameraPages& c, const TexelRect& rect) {
    for (std::uint32_t py = rect.y0 / P; py <= rect.y1 / P; ++py) {
      const PageIndex row = c.first_page + py * c.tiles_x;
      for (std::uint32_t px = rect.x0 / P; px <= rect.x1 / P; ++px) {
        const PageIndex page = row + px;
        if (!(bits_[page >> 6] & (std::uint64_t(1) << (page & 63)))) return false;
      }
    }
    return true;
  };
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
  // At least kDensePixels pixels per page of the footprint: no pixel step skips pages.
  auto dense = [&](const TexelRect& rect, const Job& j) {
    const std::uint64_t pages =
        std::uint64_t(rect.x1 / P - rect.x0 / P + 1) * (rect.y1 / P - rect.y0 / P + 1);
    return kDensePixels * pages <= std::uint64_t(j.x1 - j.x0) * std::uint64_t(j.y1 - j.y0);
  };
  // Marks the pages of camera k's footprint `rect` of pixel rectangle [x0, x1) x [y0, y1).
  // Where one pixel step jumps pages (a focal plane through the cameras magnifies F onto
  // S_k without bound), the rectangle's pixels are projected one by one instead: the
  // same bound for a single ray, so still conservative, and as tight as sampling.
  auto mark = [&](std::uint32_t k, const TexelRect& rect, const FocalRect& fr, int x0, int y0,
                  int x1, int y1) {
    const CameraPages& c = layout.camera(k);
    const std::uint64_t pages =
        std::uint64_t(rect.x1 / P - rect.x0 / P + 1) * (rect.y1 / P - rect.y0 / P + 1);
    const std::uint64_t pixels = std::uint64_t(x1 - x0) * std::uint64_t(y1 - y0);
    if (pages <= 2 * pixels + 4) {
      mark_rect(c, rect);
      return;
    }
    // The rectangle's error bound holds for each of its pixel centres.
    const FootprintCamera& fc = fcams_[k];
    TexelRect pr;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        ++stats_.pixel_footprints;
        if (point_footprint(fc, x + 0.5, y + 0.5, fr.error, pr)) mark_rect(c, pr);
      }
  };
  // A rectangle with the cameras that may serve its pixels (a superset of what each
  // pixel needs). When the region's ball is loose against the reach of the aperture or
  // nearest-camera test, the rectangle is split and the cameras filtered again, with
  // the same test as the candidate lists (README "Page testing"; tile_candidates.h).
  // Only cameras whose pages a split can still save go down: a camera is settled on a
  // rectangle when its footprint reads nothing or every page of it is marked already
  // (the sub-rectangles' footprints lie inside it, so they could add none), or -- then
  // it is marked for the whole rectangle -- when the ball lies inside its aperture and
  // the footprint is dense (every pixel may read it, and the sub-rectangles' boxes
  // would cover about the same pages).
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
        ++stats_.rects;
        const TileRays rays = tile_rays(cam, j.x0, j.y0, j.x1, j.y1);
        std::uint32_t first = j.first, count = j.count;
        bool split = false;
        // The tile's own region was found with its list; sub-rectangles compute theirs.
        const TileRegion reg =
            top && have_regions ? tiles.regions[t] : tile_region(lf.surface(), rays);
        top = false;
        if (!reg.rays) continue;
        if (reg.bounded && count > 1) {
          // Settled entries stay in the list: the smallest distance over it bounds dmin.
          // Squared distances; the test keeps a relative 1e-9 more than limit, far below
          // the eps of the region, so rounding cannot drop a camera the exact test keeps.
          const double eps = 1e-5 * reg.scale;
          double dub2 = 1e300;
          for (std::uint32_t i = 0; i < count; ++i)
            dub2 = std::min(dub2, dist2(index.point(scratch_[first + i] & ~kSettled), reg.q));
          const double dub = std::sqrt(dub2) * (1.0 + 1e-12);
          const double reach = std::max(r + eps, dub + reg.radius + eps);
          const double limit = reach + reg.radius;
          const double limit2 = limit * limit * (1.0 + 1e-9);
          const std::uint32_t out_first = std::uint32_t(scratch_.size());
          for (std::uint32_t i = 0; i < count; ++i) {
            const std::uint32_t e = scratch_[first + i];
            if (dist2(index.point(e & ~kSettled), reg.q) < limit2) scratch_.push_back(e);
          }
          first = out_first;
          count = std::uint32_t(scratch_.size()) - out_first;
          split = count > 1 && reg.radius > kSplitSlack * reach;
        } else {
          // Settling below marks this rectangle's entries; its siblings share the parent's.
          const std::uint32_t out_first = std::uint32_t(scratch_.size());
          for (std::uint32_t i = 0; i < count; ++i) scratch_.push_back(scratch_[first + i]);
          first = out_first;
        }
        const int w = j.x1 - j.x0, h = j.y1 - j.y0;
        split = split && (w >= 2 * kMinSplit || h >= 2 * kMinSplit);
        const FocalRect fr = focal_rect(j.x0, j.y0, j.x1, j.y1, tile_focal_quad(rays, tf));
        std::uint32_t open = 0;
        for (std::uint32_t i = 0; i < count; ++i) {
          std::uint32_t& e = scratch_[first + i];
          if (e & kSettled) continue;
          const std::uint32_t k = e;
          TexelRect rect;
          ++stats_.footprints;
          if (rect_footprint(fcams_[k], fr, rect)) {
            if (covered(layout.camera(k), rect)) {
              ++stats_.covered;
            } else if (split &&
                       !(dense(rect, j) && glm::length(index.point(k) - reg.q) + reg.radius <= r)) {
              ++open;  // its sub-rectangles may need fewer pages
              continue;
            } else {
              mark(k, rect, fr, j.x0, j.y0, j.x1, j.y1);
            }
          }
          e |= kSettled;
        }
        if (open == 0) continue;
        const int mx = w >= 2 * kMinSplit ? j.x0 + w / 2 : j.x1;
        const int my = h >= 2 * kMinSplit ? j.y0 + h / 2 : j.y1;
        jobs.push_back({j.x0, j.y0, mx, my, first, count});
        if (mx < j.x1) jobs.push_back({mx, j.y0, j.x1, my, first, count});
        if (my < j.y1) jobs.push_back({j.x0, my, mx, j.y1, first, count});
        if (mx < j.x1 && my < j.y1) jobs.push_back({mx, my, j.x1, j.y1, first, count});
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
