#include "vtklfc/core/lightfield/page_testing.h"

#include <algorithm>
#include <cmath>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

using page_tree::kSettled;

PageTester::Run PageTester::begin(const LightField& lf, const RenderParams& params,
                                  const TileCandidates& tiles) {
  const PinholeCamera& cam = params.camera;
  LFC_CHECK_MSG(
      tiles.offsets.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y + 1 &&
          tiles.tiles_x == (std::uint32_t(cam.width) + tiles.tile_size - 1) / tiles.tile_size &&
          tiles.tiles_y == (std::uint32_t(cam.height) + tiles.tile_size - 1) / tiles.tile_size,
      "tile candidate lists do not match the view");
  LFC_CHECK_MSG(lf.camera_count() < kSettled, "page testing: " << lf.camera_count() << " cameras");
  const std::size_t words = (std::size_t(lf.layout().page_count()) + 63) / 64;
  if (bits_.size() != words) bits_.assign(words, 0);
  words_.clear();
  stats_ = Stats{};
  const double tf = double(params.focal_depth);
  if (fstamp_.size() != lf.camera_count()) {
    fstamp_.assign(lf.camera_count(), 0u);
    fcams_.resize(lf.camera_count());
    run_ = 0;
  }
  if (++run_ == 0) {
    std::fill(fstamp_.begin(), fstamp_.end(), 0u);
    run_ = 1;
  }
  // With depth slabs, camera k's footprint covers the depth ranges of all its slab
  // images; run() adds its pages for every slab.
  for (const std::uint32_t k : tiles.cameras)
    if (fstamp_[k] != run_) {
      fstamp_[k] = run_;
      fcams_[k] = footprint_camera(slab_union_camera(lf, k), cam, tf);
    }
  const bool have_regions = tiles.regions.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y;
  return {&lf, &params, &tiles, lf.layout().page_size(), tf, double(params.aperture_radius),
          have_regions};
}

bool PageTester::covered(const CameraPages& c, const TexelRect& rect, std::uint32_t P) const {
  for (std::uint32_t py = rect.y0 / P; py <= rect.y1 / P; ++py) {
    const PageIndex row = c.first_page + py * c.tiles_x;
    for (std::uint32_t px = rect.x0 / P; px <= rect.x1 / P; ++px) {
      const PageIndex page = row + px;
      if (!(bits_[page >> 6] & (std::uint64_t(1) << (page & 63)))) return false;
    }
  }
  return true;
}

void PageTester::mark_rect(const CameraPages& c, const TexelRect& rect, std::uint32_t P) {
  for (std::uint32_t py = rect.y0 / P; py <= rect.y1 / P; ++py) {
    const PageIndex row = c.first_page + py * c.tiles_x;
    for (std::uint32_t px = rect.x0 / P; px <= rect.x1 / P; ++px) {
      const PageIndex page = row + px;
      std::uint64_t& word = bits_[page >> 6];
      if (word == 0) words_.push_back(page >> 6);
      word |= std::uint64_t(1) << (page & 63);
    }
  }
}

void PageTester::mark(const Run& run, std::uint32_t k, const TexelRect& rect, const FocalRect& fr,
                      const page_tree::PixelRect& px) {
  const CameraPages& c = run.lf->layout().camera(k);
  const std::uint64_t pixels = std::uint64_t(px.x1 - px.x0) * std::uint64_t(px.y1 - px.y0);
  if (page_tree::marks_whole_footprint(page_tree::footprint_pages(rect, run.page_size), pixels)) {
    mark_rect(c, rect, run.page_size);
    return;
  }
  // The rectangle's error bound holds for each of its pixel centres.
  const FootprintCamera& fc = fcams_[k];
  TexelRect pr;
  for (int y = px.y0; y < px.y1; ++y)
    for (int x = px.x0; x < px.x1; ++x) {
      ++stats_.pixel_footprints;
      if (point_footprint(fc, x + 0.5, y + 0.5, fr.error, pr)) mark_rect(c, pr, run.page_size);
    }
}

void PageTester::test_rect(const Run& run, const Job& j, const TileRegion& reg) {
  const CameraIndex& index = run.lf->index();
  const page_tree::PixelRect& px = j.px;
  const int w = px.x1 - px.x0, h = px.y1 - px.y0;
  // The rectangle's own list, after scratch_'s end: settling marks this rectangle's
  // entries, and its siblings share the parent's.
  const std::uint32_t first = std::uint32_t(scratch_.size());
  bool split = false;
  if (reg.bounded && j.count > 1) {
    double dub2 = 1e300;
    for (std::uint32_t i = 0; i < j.count; ++i)
      dub2 = std::min(dub2,
                      page_tree::distance2(index.point(scratch_[j.first + i] & ~kSettled), reg.q));
    const page_tree::ListFilter f = page_tree::list_filter(run.aperture_radius, reg, dub2);
    for (std::uint32_t i = 0; i < j.count; ++i) {
      const std::uint32_t e = scratch_[j.first + i];
      if (page_tree::distance2(index.point(e & ~kSettled), reg.q) < f.limit2) scratch_.push_back(e);
    }
    split = page_tree::wants_split(std::uint32_t(scratch_.size()) - first, reg, f.reach, w, h);
  } else {
    for (std::uint32_t i = 0; i < j.count; ++i) scratch_.push_back(scratch_[j.first + i]);
  }
  const std::uint32_t count = std::uint32_t(scratch_.size()) - first;
  const TileRays rays = tile_rays(run.params->camera, px.x0, px.y0, px.x1, px.y1);
  const FocalRect fr = focal_rect(px.x0, px.y0, px.x1, px.y1, tile_focal_quad(rays, run.focal_depth));
  const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
  std::uint32_t open = 0;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::uint32_t& e = scratch_[first + i];
    if (e & kSettled) continue;
    const std::uint32_t k = e;
    TexelRect rect;
    ++stats_.footprints;
    if (rect_footprint(fcams_[k], fr, rect)) {
      const CameraPages& c = run.lf->layout().camera(k);
      if (covered(c, rect, run.page_size)) {
        ++stats_.covered;
      } else if (page_tree::stays_open(split, rect, run.page_size, pixels, index.point(k), reg,
                                       run.aperture_radius)) {
        ++open;  // its quadrants may need fewer pages
        continue;
      } else {
        mark(run, k, rect, fr, px);
      }
    }
    e |= kSettled;
  }
  if (open == 0) return;
  page_tree::PixelRect quads[4];
  const int n = page_tree::quadrants(px, quads);
  for (int q = 0; q < n; ++q) jobs_.push_back({quads[q], first, count});
}

void PageTester::test_tile(const Run& run, std::uint32_t t) {
  const TileCandidates& tiles = *run.tiles;
  const std::uint32_t begin = tiles.offsets[t], end = tiles.offsets[t + 1];
  if (begin == end) return;
  const PinholeCamera& cam = run.params->camera;
  scratch_.assign(tiles.cameras.begin() + begin, tiles.cameras.begin() + end);
  jobs_.clear();
  jobs_.push_back(
      {page_tree::tile_pixels(t, tiles.tiles_x, tiles.tile_size, cam.width, cam.height), 0,
       end - begin});
  bool top = true;
  while (!jobs_.empty()) {
    const Job j = jobs_.back();
    jobs_.pop_back();
    ++stats_.rects;
    // The tile's own region was found with its list; sub-rectangles compute theirs.
    const TileRegion reg =
        top && run.have_regions
            ? tiles.regions[t]
            : tile_region(run.lf->surface(), tile_rays(cam, j.px.x0, j.px.y0, j.px.x1, j.px.y1));
    top = false;
    if (reg.rays) test_rect(run, j, reg);
  }
}

void PageTester::collect(std::vector<PageIndex>& out) {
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

void PageTester::run(const LightField& lf, const RenderParams& params, const TileCandidates& tiles,
                     std::vector<PageIndex>& out) {
  const Run r = begin(lf, params, tiles);
  for (std::uint32_t t = 0; t < tiles.tiles_x * tiles.tiles_y; ++t) test_tile(r, t);
  collect(out);
  add_slab_pages(lf, out);
}

void PageTester::run(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                     std::vector<PageIndex>& out) {
  build_tile_candidates(lf, params, tile_size, tiles_);
  run(lf, params, tiles_, out);
}

LFCamera slab_union_camera(const LightField& lf, std::uint32_t k) {
  LFCamera c = lf.camera(k);
  for (std::uint32_t j = k + lf.camera_count(); j < lf.image_count(); j += lf.camera_count()) {
    const LFCamera& sj = lf.camera(j);
    if (!sj.has_depth()) continue;
    c.depth_near = c.has_depth() ? std::min(c.depth_near, sj.depth_near) : sj.depth_near;
    c.depth_far = std::max(c.depth_far, sj.depth_far);
  }
  return c;
}

void add_slab_pages(const LightField& lf, std::vector<PageIndex>& pages) {
  if (lf.slab_count() <= 1) return;
  const PageIndex slab_pages = lf.layout().camera(lf.camera_count()).first_page;
  const std::size_t base = pages.size();
  for (std::uint32_t s = 1; s < lf.slab_count(); ++s)
    for (std::size_t i = 0; i < base; ++i) pages.push_back(pages[i] + s * slab_pages);
}

void test_pages(const LightField& lf, const RenderParams& params, std::uint32_t tile_size,
                std::vector<PageIndex>& out) {
  PageTester tester;
  tester.run(lf, params, tile_size, out);
}

}  // namespace lfc
