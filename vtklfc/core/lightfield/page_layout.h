// Host-side owner of a light field's page grid (see page_grid.h): builds the global page
// numbering from per-camera image sizes and answers page <-> (camera, tile) queries.
#pragma once

#include <vector>

#include "vtklfc/core/lightfield/page_grid.h"

namespace lfc {

class PageLayout {
 public:
  PageLayout() = default;
  /// Camera k's image is widths[k] x heights[k] texels; pages are page_size x page_size.
  PageLayout(const std::vector<std::uint32_t>& widths, const std::vector<std::uint32_t>& heights,
             std::uint32_t page_size);

  std::uint32_t camera_count() const { return std::uint32_t(cameras_.size()); }
  std::uint32_t page_size() const { return page_size_; }
  PageIndex page_count() const { return page_count_; }
  const CameraPages& camera(std::uint32_t k) const { return cameras_[k]; }
  const std::vector<CameraPages>& cameras() const { return cameras_; }

  PageIndex index(const PageId& id) const;
  PageId id(PageIndex page) const;
  std::uint32_t camera_of(PageIndex page) const { return id(page).camera; }
  /// Texel rectangle [x0, x1) x [y0, y1) of a page, clipped to its camera image.
  void texel_rect(PageIndex page, std::uint32_t& x0, std::uint32_t& y0, std::uint32_t& x1,
                  std::uint32_t& y1) const;

  /// Non-owning flat view for host/device per-pixel code.
  PageGridView view() const {
    return {cameras_.data(), camera_count(), page_size_, page_count_};
  }

 private:
  std::vector<CameraPages> cameras_;
  std::uint32_t page_size_ = 0;
  PageIndex page_count_ = 0;
};

}  // namespace lfc
