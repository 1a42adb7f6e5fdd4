// Where page texels come from when the cache loads a page: the light field's page store
// (lfc_io), a renderer that makes pages on demand, or a synthetic source in tests and
// benchmarks. The cache backends copy from it into their slots.
#pragma once

#include <cstdint>

#include "vtklfc/core/lightfield/page_layout.h"

namespace lfc {

class PageSource {
 public:
  virtual ~PageSource() = default;
  virtual const PageLayout& layout() const = 0;
  /// True when the page is known to hold only alpha 0 (it then never takes a slot).
  virtual bool page_is_empty(PageIndex page) const = 0;
  /// Writes the page's P*P premultiplied RGBA8 texels, row-major, to dst (P*P*4 bytes);
  /// texels outside the camera image are zero. Throws lfc::Error when it cannot.
  virtual void read_page(PageIndex page, std::uint8_t* dst) const = 0;
  /// False while the page has not been rendered yet (the engine renders pages at idle
  /// time): such a page cannot be loaded, the renderer reads the fallback for it, and the
  /// frame driver hands it to the idle-time renderer instead. Sources that hold every page
  /// keep the default.
  virtual bool page_rendered(PageIndex page) const {
    (void)page;
    return true;
  }
};

}  // namespace lfc
