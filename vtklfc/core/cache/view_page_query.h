// The one question the caching strategies ask of a light field: which full-resolution
// pages does rendering this view read? Page testing (core/lightfield) answers it for the
// spherical and two-plane parameterizations with the same candidate lists that ray
// sampling uses, so the renderer and the prefetcher cannot disagree.
#pragma once

#include <vector>

#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/view.h"

namespace lfc {

class ViewPageQuery {
 public:
  virtual ~ViewPageQuery() = default;
  virtual const PageLayout& layout() const = 0;  // vtklfc/core/lightfield/page_layout.h
  /// Sorted unique full-resolution pages that rendering `view` reads (conservative).
  virtual void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const = 0;
};

}  // namespace lfc
