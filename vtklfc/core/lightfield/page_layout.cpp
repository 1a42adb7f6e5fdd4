#include "vtklfc/core/lightfield/page_layout.h"

#include <algorithm>
#include <cstdint>

#include "vtklfc/core/error.h"

namespace lfc {

PageLayout::PageLayout(const std::vector<std::uint32_t>& widths,
                       const std::vector<std::uint32_t>& heights, std::uint32_t page_size)
    : page_size_(page_size) {
  LFC_CHECK_MSG(widths.size() == heights.size(), "camera size lists differ in length");
  LFC_CHECK_MSG(page_size > 0, "page size must be positive");
  std::uint64_t total = 0;
  cameras_.reserve(widths.size());
  for (std::size_t k = 0; k < widths.size(); ++k) {
    CameraPages c;
    c.width = widths[k];
    c.height = heights[k];
    c.tiles_x = (widths[k] + page_size - 1) / page_size;
    c.tiles_y = (heights[k] + page_size - 1) / page_size;
    c.first_page = PageIndex(total);
    total += std::uint64_t(c.tiles_x) * c.tiles_y;
    if (total >= kNoPage) throw Error("light field has too many pages (" + std::to_string(total) + ")");
    cameras_.push_back(c);
  }
  page_count_ = PageIndex(total);
}

PageIndex PageLayout::index(const PageId& id) const {
  LFC_CHECK_MSG(id.camera < cameras_.size(), "camera " << id.camera);
  const CameraPages& c = cameras_[id.camera];
  LFC_CHECK_MSG(id.tile_x < c.tiles_x && id.tile_y < c.tiles_y,
                "tile (" << id.tile_x << "," << id.tile_y << ") of camera " << id.camera);
  return c.first_page + id.tile_y * c.tiles_x + id.tile_x;
}

PageId PageLayout::id(PageIndex page) const {
  LFC_CHECK_MSG(page < page_count_, "page " << page << " of " << page_count_);
  // Last camera whose first page is <= page; cameras with no pages are skipped over.
  auto it = std::upper_bound(cameras_.begin(), cameras_.end(), page,
                             [](PageIndex p, const CameraPages& c) { return p < c.first_page; });
  const std::uint32_t k = std::uint32_t(std::distance(cameras_.begin(), it) - 1);
  const CameraPages& c = cameras_[k];
  const std::uint32_t local = page - c.first_page;
  return {k, local % c.tiles_x, local / c.tiles_x};
}

void PageLayout::texel_rect(PageIndex page, std::uint32_t& x0, std::uint32_t& y0,
                            std::uint32_t& x1, std::uint32_t& y1) const {
  const PageId pid = id(page);
  const CameraPages& c = cameras_[pid.camera];
  x0 = pid.tile_x * page_size_;
  y0 = pid.tile_y * page_size_;
  x1 = std::min(c.width, x0 + page_size_);
  y1 = std::min(c.height, y0 + page_size_);
}

}  // namespace lfc
