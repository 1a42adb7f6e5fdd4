#include "vtklfc/core/lightfield/depth_field.h"

#include <algorithm>
#include <cmath>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

const char* to_string(DepthEstimate e) {
  switch (e) {
    case DepthEstimate::MeanDepth: return "mean";
    case DepthEstimate::HalfOpacity: return "half-opacity";
  }
  return "?";
}

DepthEstimate parse_depth_estimate(const std::string& name) {
  if (name == "half-opacity") return DepthEstimate::HalfOpacity;
  if (name == "mean") return DepthEstimate::MeanDepth;
  throw Error("depth estimate '" + name + "': expected half-opacity or mean");
}

DepthField::DepthField(const LightField& lf, std::uint32_t factor, std::uint32_t planes)
    : factor_(factor), planes_(planes) {
  LFC_CHECK_MSG(factor >= 1, "depth factor " << factor);
  LFC_CHECK_MSG(planes == 1 || planes == kPlanesWithQuartiles,
                "depth planes " << planes << " (1, or " << kPlanesWithQuartiles
                                << " with the quartiles)");
  const std::uint32_t n = lf.image_count();  // one layer per image (a slab's its own)
  images_.resize(n);
  sizes_.resize(2 * std::size_t(n));
  near_.assign(n, 0.f);
  far_.assign(n, 0.f);
  std::uint64_t offset = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const LFCamera& c = lf.camera(k);
    sizes_[2 * k] = (c.width + factor - 1) / factor;
    sizes_[2 * k + 1] = (c.height + factor - 1) / factor;
    images_[k].offset = offset;
    offset += std::uint64_t(planes) * sizes_[2 * k] * sizes_[2 * k + 1];
  }
  texels_.assign(offset, 0);
}

void DepthField::set_image(std::uint32_t k, const float* depth) {
  LFC_CHECK_MSG(k < camera_count(), "depth image of camera " << k << " of " << camera_count());
  const std::uint32_t w = width(k), h = height(k);
  const std::size_t n = image_codes(k);
  float lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    LFC_CHECK_MSG(std::isfinite(depth[i]), "depth image of camera " << k << ": texel " << i
                                                                    << " is not finite");
    lo = std::min(lo, depth[i]);
    hi = std::max(hi, depth[i]);
  }
  DepthImageInfo& im = images_[k];
  if (im.width == 0u) ++filled_;
  im.width = w;
  im.height = h;
  im.z0 = lo;
  // A flat image still gets a positive step (its codes are all 0).
  im.zscale = hi > lo ? (hi - lo) / 65535.f : 0.f;
  std::uint16_t* t = texels_.data() + im.offset;
  for (std::size_t i = 0; i < n; ++i) {
    const float code = im.zscale > 0.f ? (depth[i] - lo) / im.zscale : 0.f;
    t[i] = std::uint16_t(std::clamp(std::lround(code), 0l, 65535l));
  }
  update_range(k);
}

void DepthField::set_codes(std::uint32_t k, float z0, float zscale, const std::uint16_t* codes) {
  LFC_CHECK_MSG(k < camera_count(), "depth image of camera " << k << " of " << camera_count());
  LFC_CHECK_MSG(std::isfinite(z0) && std::isfinite(zscale) && zscale >= 0.f &&
                    std::isfinite(z0 + 65535.f * zscale),
                "depth image of camera " << k << ": range " << z0 << " + " << zscale << " per code");
  DepthImageInfo& im = images_[k];
  if (im.width == 0u) ++filled_;
  im.width = width(k);
  im.height = height(k);
  im.z0 = z0;
  im.zscale = zscale;
  std::copy_n(codes, image_codes(k), texels_.data() + im.offset);
  update_range(k);
}

void DepthField::update_range(std::uint32_t k) {
  // The extremes a bilinear lookup can return: the smallest and largest code, dequantized
  // as lookups do.
  const DepthImageInfo& im = images_[k];
  const std::uint16_t* t = texels_.data() + im.offset;
  const std::size_t n = image_codes(k);
  std::uint16_t cmin = 65535, cmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cmin = std::min(cmin, t[i]);
    cmax = std::max(cmax, t[i]);
  }
  near_[k] = im.z0 + im.zscale * float(cmin);
  far_[k] = im.z0 + im.zscale * float(cmax);
}

DepthView DepthField::view() const {
  DepthView v;
  if (images_.empty()) return v;
  v.texels = texels_.data();
  v.images = images_.data();
  v.factor = factor_;
  v.inv_factor = 1.f / float(factor_);
  v.planes = planes_;
  return v;
}

}  // namespace lfc
