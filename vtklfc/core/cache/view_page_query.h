// The one question caching strategies ask of a light field: which full-resolution pages
// does rendering this view read? Strategies (core/cache) depend only on this interface;
// lightfield/light_field_page_query.h answers it with page testing, so the prefetcher and
// the renderer share one definition of "the pages a view reads".
#pragma once

#include <cstddef>
#include <vector>

#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/view.h"

namespace lfc {

class ViewPageQuery {
 public:
  virtual ~ViewPageQuery() = default;
  virtual const PageLayout& layout() const = 0;
  /// Sorted unique full-resolution pages that rendering `view` reads (conservative).
  virtual void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const = 0;
  /// pages_for_view of views[i] into outs[i] for i < n: the same answers, which an
  /// implementation may compute concurrently (strategies ask for a frame's parameter sets
  /// at once). The default asks one after the other.
  virtual void pages_for_views(const ViewParams* views, std::size_t n,
                               std::vector<PageIndex>* outs) const {
    for (std::size_t i = 0; i < n; ++i) pages_for_view(views[i], outs[i]);
  }
  /// An estimate of the ray weight each of `pages` (pages_for_view(view)) carries in the
  /// view, weights[i] for pages[i]: strategies load a frame's missing pages heaviest first.
  /// The default knows nothing: every page 1 (loads stay in page order).
  virtual void page_ray_weights(const ViewParams& view, const std::vector<PageIndex>& pages,
                                std::vector<float>& weights) const {
    (void)view;
    weights.assign(pages.size(), 1.f);
  }
};

}  // namespace lfc
