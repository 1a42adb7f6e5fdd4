#include "vtklfc/core/lightfield/page_store.h"

#include <algorithm>
#include <cstring>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

bool is_empty_page(const std::uint8_t* texels, std::uint32_t page_size) {
  const std::size_t n = std::size_t(page_size) * page_size;
  for (std::size_t i = 0; i < n; ++i)
    if (texels[i * 4 + 3] != 0) return false;
  return true;
}

void extract_page(const ImageRGBA8& image, const PageLayout& layout, PageIndex page,
                  std::uint8_t* out) {
  const PageId id = layout.id(page);
  const CameraPages& c = layout.camera(id.camera);
  LFC_CHECK_MSG(std::uint32_t(image.width) == c.width && std::uint32_t(image.height) == c.height,
                "camera " << id.camera << " image is " << image.width << " x " << image.height
                          << ", its layout says " << c.width << " x " << c.height);
  const std::uint32_t p = layout.page_size();
  std::uint32_t x0, y0, x1, y1;
  layout.texel_rect(page, x0, y0, x1, y1);
  std::memset(out, 0, std::size_t(p) * p * 4u);
  for (std::uint32_t y = y0; y < y1; ++y)
    std::memcpy(out + std::size_t(y - y0) * p * 4u, image.at(int(x0), int(y)),
                std::size_t(x1 - x0) * 4u);
}

PageStore::PageStore(const PageLayout& layout)
    : layout_(layout), slot_(layout.page_count(), kNotResident) {}

PageState PageStore::state(PageIndex page) const {
  LFC_CHECK_MSG(page < slot_.size(), "page " << page << " of " << slot_.size());
  const std::int32_t s = slot_[page];
  return s == kNotResident ? PageState::Missing
                           : (s == kEmptyPage ? PageState::Empty : PageState::Stored);
}

const std::uint8_t* PageStore::texels(PageIndex page) const {
  LFC_CHECK_MSG(page < slot_.size(), "page " << page << " of " << slot_.size());
  const std::int32_t s = slot_[page];
  return s >= 0 ? data_.data() + std::size_t(s) * page_bytes() : nullptr;
}

void PageStore::erase(PageIndex page) {
  LFC_CHECK_MSG(page < slot_.size(), "page " << page << " of " << slot_.size());
  std::int32_t& s = slot_[page];
  if (s >= 0) {
    free_slots_.push_back(s);
    --stored_;
  } else if (s == kEmptyPage) {
    --empty_;
  }
  s = kNotResident;
}

void PageStore::put_empty(PageIndex page) {
  erase(page);
  slot_[page] = kEmptyPage;
  ++empty_;
}

void PageStore::put(PageIndex page, const std::uint8_t* texels) {
  LFC_CHECK_MSG(page < slot_.size(), "page " << page << " of " << slot_.size());
  if (is_empty_page(texels, page_size())) {
    put_empty(page);
    return;
  }
  std::int32_t s = slot_[page];
  if (s < 0) {
    if (s == kEmptyPage) --empty_;
    if (!free_slots_.empty()) {
      s = free_slots_.back();
      free_slots_.pop_back();
    } else {
      const std::size_t slots = data_.size() / page_bytes();
      LFC_CHECK_MSG(slots < 0x7fffffffu, "page store full");
      s = std::int32_t(slots);
      data_.resize(data_.size() + page_bytes());
    }
    slot_[page] = s;
    ++stored_;
  }
  std::memcpy(data_.data() + std::size_t(s) * page_bytes(), texels, page_bytes());
}

void PageStore::put_camera_image(std::uint32_t camera, const ImageRGBA8& image) {
  LFC_CHECK_MSG(camera < layout_.camera_count(), "camera " << camera);
  const CameraPages& c = layout_.camera(camera);
  std::vector<std::uint8_t> page(page_bytes());
  for (PageIndex p = c.first_page; p < c.first_page + c.page_count(); ++p) {
    extract_page(image, layout_, p, page.data());
    put(p, page.data());
  }
}

void PageStore::reserve(std::uint32_t pages) {
  data_.reserve(std::size_t(pages) * page_bytes());
}

FallbackLightField::FallbackLightField(const LightField& lf) : factor_(lf.fallback_factor()) {
  std::uint64_t offset = 0;
  images_.resize(lf.image_count());  // one per image: a slab has its own
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    images_[k].offset = offset;
    images_[k].width = lf.fallback_width(k);
    images_[k].height = lf.fallback_height(k);
    offset += std::uint64_t(images_[k].width) * images_[k].height * 4u;
  }
  data_.assign(offset, 0);
  filled_.assign(lf.image_count(), 0);
}

void FallbackLightField::set_image(std::uint32_t k, const ImageRGBA8& image) {
  LFC_CHECK_MSG(k < images_.size(), "fallback camera " << k << " of " << images_.size());
  const FallbackImageInfo& im = images_[k];
  LFC_CHECK_MSG(std::uint32_t(image.width) == im.width && std::uint32_t(image.height) == im.height,
                "fallback image of camera " << k << " is " << image.width << " x " << image.height
                                            << ", expected " << im.width << " x " << im.height);
  std::memcpy(data_.data() + im.offset, image.pixels.data(), image.pixels.size());
  filled_[k] = 1;
}

bool FallbackLightField::complete() const {
  return std::all_of(filled_.begin(), filled_.end(), [](std::uint8_t f) { return f != 0; });
}

}  // namespace lfc
