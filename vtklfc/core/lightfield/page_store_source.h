// The cache's PageSource (core/cache/page_source.h) over a host PageStore: what the cache
// loads into its slots when the light field lives in host memory (rendered at idle time
// by the engine or read from a store folder).
#pragma once

#include <cstring>
#include <string>

#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/page_store.h"

namespace lfc {

class PageStoreSource : public PageSource {
 public:
  /// The store must outlive the source.
  explicit PageStoreSource(const PageStore& store) : store_(store) {}

  const PageLayout& layout() const override { return store_.layout(); }
  bool page_is_empty(PageIndex page) const override {
    return store_.state(page) == PageState::Empty;
  }
  bool page_rendered(PageIndex page) const override {
    return store_.state(page) != PageState::Missing;
  }
  /// Copies a stored page; an EMPTY page reads as zeros; a page not rendered yet is an
  /// error (the caller asked for texels that do not exist).
  void read_page(PageIndex page, std::uint8_t* dst) const override {
    const PageState s = store_.state(page);
    if (s == PageState::Stored) {
      std::memcpy(dst, store_.texels(page), store_.page_bytes());
    } else if (s == PageState::Empty) {
      std::memset(dst, 0, store_.page_bytes());
    } else {
      throw Error("light-field page " + std::to_string(page) + " has not been rendered");
    }
  }

 private:
  const PageStore& store_;
};

}  // namespace lfc
