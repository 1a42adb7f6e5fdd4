// ViewPageQuery (core/cache/view_page_query.h) for a light field, viewport and tile size:
// page testing of each asked view. Safe to call from several threads at once (scratch is
// per thread). The light field must outlive the query.
#pragma once

#include <cstdint>
#include <vector>

#include "vtklfc/core/cache/view_page_query.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

class LightFieldPageQuery : public ViewPageQuery {
 public:
  /// tile_size: 16 reproduces the renderer's lists; strategies use coarser tiles (64)
  /// for speed, still conservative.
  LightFieldPageQuery(const LightField& lf, int width, int height, std::uint32_t tile_size = 64);

  const PageLayout& layout() const override { return lf_.layout(); }
  void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const override;

  const LightField& light_field() const { return lf_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::uint32_t tile_size() const { return tile_size_; }

 private:
  const LightField& lf_;
  int width_, height_;
  std::uint32_t tile_size_;
};

}  // namespace lfc
