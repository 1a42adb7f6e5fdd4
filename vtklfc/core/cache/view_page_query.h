// The one question caching strategies ask of a light field: which full-resolution pages
// does rendering this view read? Strategies (core/cache) depend only on this interface;
// lightfield/light_field_page_query.h answers it with page testing, so the prefetcher and
// the renderer share one definition of "the pages a view reads".
#pragma once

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
};

}  // namespace lfc
