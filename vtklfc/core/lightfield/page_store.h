// Host storage of light-field texels (README "Pages and storage"): the full-resolution
// pages that have been rendered (only non-empty ones take memory; all-alpha-zero pages are
// marked EMPTY) and the complete fallback light field (dense low-resolution images).
// Also the helpers that cut a rendered camera image into pages.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/fallback_view.h"
#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/lightfield/page_table.h"

namespace lfc {

class LightField;

/// True when every texel of the P x P RGBA8 page has alpha 0.
bool is_empty_page(const std::uint8_t* texels, std::uint32_t page_size);

/// Copies page `page` out of camera image `image` (W x H of that camera) into `out`
/// (P * P * 4 bytes); texels outside the image are zero.
void extract_page(const ImageRGBA8& image, const PageLayout& layout, PageIndex page,
                  std::uint8_t* out);

enum class PageState : std::uint8_t {
  Missing,  ///< not rendered yet
  Empty,    ///< rendered, all alpha 0: no storage
  Stored,   ///< rendered, texels held
};

/// Full-resolution pages of one light field in host memory. Stored pages sit in slots of
/// one contiguous buffer, so the store is also a complete index table (table_view()):
/// every rendered page resident, EMPTY pages as kEmptyPage, the rest kNotResident.
class PageStore {
 public:
  PageStore() = default;
  explicit PageStore(const PageLayout& layout);

  const PageLayout& layout() const { return layout_; }
  std::uint32_t page_size() const { return layout_.page_size(); }
  std::size_t page_bytes() const { return std::size_t(page_size()) * page_size() * 4u; }

  PageState state(PageIndex page) const;
  /// Texels of a Stored page (P * P premultiplied RGBA8, row-major), else nullptr.
  const std::uint8_t* texels(PageIndex page) const;
  /// Stores a rendered page (P * P * 4 bytes); an all-alpha-zero page becomes EMPTY and
  /// frees its slot. A page may be stored again (re-rendered).
  void put(PageIndex page, const std::uint8_t* texels);
  /// Marks a page EMPTY without texels (e.g. known to lie outside the volume).
  void put_empty(PageIndex page);
  /// Cuts camera k's full-resolution image (W_k x H_k) into pages and stores them all.
  void put_camera_image(std::uint32_t camera, const ImageRGBA8& image);
  /// Forgets a page (back to Missing).
  void erase(PageIndex page);

  std::uint32_t stored_count() const { return stored_; }
  std::uint32_t empty_count() const { return empty_; }
  std::uint32_t missing_count() const { return layout_.page_count() - stored_ - empty_; }
  /// Bytes of texels held (slots in use).
  std::size_t stored_bytes() const { return std::size_t(stored_) * page_bytes(); }
  /// Reserves room for this many stored pages (slot buffer growth moves the texels).
  void reserve(std::uint32_t pages);

  /// Index table over this store (valid until the next put/erase/reserve).
  PageTableView table_view() const { return {slot_.data(), data_.data(), page_size()}; }
  /// Raw table: PageIndex -> slot, kNotResident (Missing) or kEmptyPage.
  const std::vector<std::int32_t>& slots() const { return slot_; }
  /// Slot buffer: slot s at s * page_bytes().
  const std::vector<std::uint8_t>& slot_data() const { return data_; }

 private:
  PageLayout layout_;
  std::vector<std::int32_t> slot_;
  std::vector<std::uint8_t> data_;
  std::vector<std::int32_t> free_slots_;
  std::uint32_t stored_ = 0, empty_ = 0;
};

/// The fallback light field in host memory: camera k's image is
/// fallback_width(k) x fallback_height(k) texels, all in one buffer; images start
/// transparent and are filled with set_image().
class FallbackLightField {
 public:
  FallbackLightField() = default;
  explicit FallbackLightField(const LightField& lf);

  std::uint32_t camera_count() const { return std::uint32_t(images_.size()); }
  std::uint32_t factor() const { return factor_; }
  const FallbackImageInfo& info(std::uint32_t k) const { return images_[k]; }
  /// Camera k's texels (width * height * 4 bytes).
  std::uint8_t* image(std::uint32_t k) { return data_.data() + images_[k].offset; }
  const std::uint8_t* image(std::uint32_t k) const { return data_.data() + images_[k].offset; }
  /// Sets camera k's image; its size must be the fallback size.
  void set_image(std::uint32_t k, const ImageRGBA8& image);
  /// Marks camera k as rendered after writing through image(k).
  void mark_filled(std::uint32_t k) { filled_[k] = 1; }
  bool filled(std::uint32_t k) const { return filled_[k] != 0; }
  /// Every camera image has been set.
  bool complete() const;
  std::size_t bytes() const { return data_.size(); }
  const std::vector<std::uint8_t>& data() const { return data_; }

  /// The cameras' depth layers (empty: focal-plane sampling), kept and passed with the
  /// fallback because they are as complete and resident as it.
  const DepthField& depth() const { return depth_; }
  DepthField& depth() { return depth_; }
  void set_depth(DepthField depth) { depth_ = std::move(depth); }

  FallbackView view() const {
    FallbackView v;
    v.texels = data_.data();
    v.images = images_.data();
    v.factor = factor_;
    v.depth = depth_.view();
    return v;
  }

 private:
  DepthField depth_;
  std::vector<FallbackImageInfo> images_;
  std::vector<std::uint8_t> data_;
  std::vector<std::uint8_t> filled_;
  std::uint32_t factor_ = 1;
};

}  // namespace lfc
