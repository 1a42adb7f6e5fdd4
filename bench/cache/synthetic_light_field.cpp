#include "bench/cache/synthetic_light_field.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include <glm/geometric.hpp>

#include "bench/cache/spec_items.h"
#include "vtklfc/core/error.h"

namespace lfc {

namespace {

constexpr double kPi = 3.14159265358979323846;


}  // namespace

SyntheticSphereSpec SyntheticSphereSpec::parse(const std::string& text) {
  SyntheticSphereSpec s;
  std::string rest = text;
  const std::string prefix = "model";
  if (rest.compare(0, prefix.size(), prefix) != 0)
    throw Error("synthetic light field '" + text + "': expected model:cameras=N,width=W,page=P");
  rest = rest.substr(prefix.size());
  if (!rest.empty() && (rest[0] == ':' || rest[0] == ',')) rest = rest.substr(1);
  const SpecItems items{"synthetic light field", text};
  items.for_each(rest, [&](const std::string& key, const std::string& value) {
    if (key == "cameras" || key == "N")
      s.cameras = std::uint32_t(items.whole(key, value));
    else if (key == "width" || key == "W")
      s.width = std::uint32_t(items.whole(key, value));
    else if (key == "page" || key == "P")
      s.page_size = std::uint32_t(items.whole(key, value));
    else if (key == "radius")
      s.sphere_radius = items.number(key, value);
    else if (key == "empty")
      s.empty_margin = items.number(key, value);
    else
      items.fail("unknown key '" + key + "' (cameras, width, page, radius, empty)");
  });
  if (s.cameras < 1) throw Error("synthetic light field '" + text + "': needs at least one camera");
  if (s.page_size < 1 || s.page_size > 4096)
    throw Error("synthetic light field '" + text + "': page size must be 1..4096");
  if (s.width < s.page_size || s.width > 65536)
    throw Error("synthetic light field '" + text + "': width must be page size..65536");
  if (!(s.sphere_radius > 1.0))
    throw Error("synthetic light field '" + text + "': radius must exceed 1 (bounding radii)");
  if (s.empty_margin < 0.0) throw Error("synthetic light field '" + text + "': empty must be >= 0");
  if (s.page_count() >= kNoPage)
    throw Error("synthetic light field '" + text + "': " + std::to_string(s.page_count()) +
                " pages is too many");
  return s;
}

std::string SyntheticSphereSpec::to_string() const {
  std::ostringstream s;
  s << "model:cameras=" << cameras << ",width=" << width << ",page=" << page_size
    << ",radius=" << sphere_radius << ",empty=" << empty_margin;
  return s.str();
}

std::uint64_t SyntheticSphereSpec::page_count() const {
  const std::uint64_t tiles = (std::uint64_t(width) + page_size - 1) / page_size;
  return std::uint64_t(cameras) * tiles * tiles;
}

SyntheticSphereLightField::SyntheticSphereLightField(const SyntheticSphereSpec& spec)
    : spec_(spec),
      layout_(std::vector<std::uint32_t>(spec.cameras, spec.width),
              std::vector<std::uint32_t>(spec.cameras, spec.width), spec.page_size) {
  const std::uint32_t n = spec.cameras;
  dirs_.resize(n);
  ex_.resize(n);
  ey_.resize(n);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (std::uint32_t k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * k;
    dirs_[k] = {r * std::cos(phi), r * std::sin(phi), z};
    // Image axes of a camera looking at the centre from dirs_[k] (normal -dirs_[k]).
    const glm::dvec3 normal = -dirs_[k];
    glm::dvec3 ex = glm::cross(glm::dvec3(0, 0, 1), normal);
    if (glm::length(ex) < 1e-9) ex = {1, 0, 0};
    ex_[k] = glm::normalize(ex);
    ey_[k] = glm::cross(normal, ex_[k]);
  }
  spacing_ = std::sqrt(4.0 * kPi / n);

  const std::size_t page_bytes = std::size_t(spec.page_size) * spec.page_size * 4u;
  patterns_.resize(kPatterns * page_bytes);
  for (std::uint32_t i = 0; i < kPatterns; ++i) {
    std::uint8_t* p = patterns_.data() + i * page_bytes;
    for (std::uint32_t y = 0; y < spec.page_size; ++y)
      for (std::uint32_t x = 0; x < spec.page_size; ++x) {
        std::uint8_t* t = p + (std::size_t(y) * spec.page_size + x) * 4u;
        const std::uint8_t a = std::uint8_t(128 + (i * 8 + x + y) % 128);
        t[0] = std::uint8_t((std::uint32_t(a) * ((i * 37 + x) % 256)) / 255);
        t[1] = std::uint8_t((std::uint32_t(a) * ((i * 91 + y) % 256)) / 255);
        t[2] = std::uint8_t((std::uint32_t(a) * ((i * 53 + x * y) % 256)) / 255);
        t[3] = a;
      }
  }
}

bool SyntheticSphereLightField::page_is_empty(PageIndex page) const {
  if (spec_.empty_margin <= 0.0) return false;
  const PageId id = layout_.id(page);
  const double c = 0.5 * spec_.width, radius = spec_.empty_margin * c;
  const double x0 = double(id.tile_x) * spec_.page_size, y0 = double(id.tile_y) * spec_.page_size;
  const double x1 = std::min<double>(x0 + spec_.page_size, spec_.width);
  const double y1 = std::min<double>(y0 + spec_.page_size, spec_.width);
  const double dx = c < x0 ? x0 - c : (c > x1 ? c - x1 : 0.0);
  const double dy = c < y0 ? y0 - c : (c > y1 ? c - y1 : 0.0);
  return dx * dx + dy * dy > radius * radius;
}

void SyntheticSphereLightField::read_page(PageIndex page, std::uint8_t* dst) const {
  const std::size_t page_bytes = std::size_t(spec_.page_size) * spec_.page_size * 4u;
  if (page >= layout_.page_count())
    throw Error("synthetic light field: page " + std::to_string(page) + " out of range");
  if (page_is_empty(page)) {
    std::memset(dst, 0, page_bytes);
    return;
  }
  const std::uint32_t pattern = (page * 2654435761u) >> 28;  // 0..15
  std::memcpy(dst, patterns_.data() + pattern * page_bytes, page_bytes);
}

void SyntheticSphereLightField::pages_for_view(const ViewParams& view,
                                               std::vector<PageIndex>& out) const {
  out.clear();
  const glm::dvec3 d = orbit_direction(view.azimuth_deg, view.elevation_deg);
  const double ru = spec_.sphere_radius;
  const double tan_half = std::tan(0.5 * std::clamp(view.fov_deg, 0.1, 179.0) * kPi / 180.0);
  // Cameras: aperture radius (in mean spacings, never below the covering radius, so the
  // nearest camera always counts) plus the spread of the view's rays over the sphere.
  const double alpha = std::max(view.aperture, 0.75) * spacing_;
  const double beta = std::abs(view.distance - ru) * tan_half * std::sqrt(2.0) / ru;
  const double reach = std::min(kPi, alpha + beta);
  const double cos_reach = std::cos(reach);
  // Window: the frustum's half-width at the reference plane through C, in image halves
  // (the image just covers the bounding sphere), plus the bilinear reach.
  const double w = spec_.width, c = 0.5 * w;
  const double half = std::min(1.0, std::max(view.distance, 0.0) * tan_half) * c + 1.5;
  const std::uint32_t p = spec_.page_size;
  const std::uint32_t tiles = (spec_.width + p - 1) / p;
  for (std::uint32_t k = 0; k < spec_.cameras; ++k) {
    if (glm::dot(dirs_[k], d) < cos_reach) continue;
    const glm::dvec3 parallax = d - dirs_[k];
    const double cx = c + glm::dot(parallax, ex_[k]) * view.focus * c;
    const double cy = c + glm::dot(parallax, ey_[k]) * view.focus * c;
    const double x0 = std::max(0.0, cx - half), x1 = std::min(w - 1.0, cx + half);
    const double y0 = std::max(0.0, cy - half), y1 = std::min(w - 1.0, cy + half);
    if (x0 > x1 || y0 > y1) continue;
    const std::uint32_t tx0 = std::uint32_t(x0) / p, tx1 = std::uint32_t(x1) / p;
    const std::uint32_t ty0 = std::uint32_t(y0) / p, ty1 = std::uint32_t(y1) / p;
    const PageIndex first = layout_.camera(k).first_page;
    for (std::uint32_t ty = ty0; ty <= ty1; ++ty)
      for (std::uint32_t tx = tx0; tx <= tx1; ++tx) out.push_back(first + ty * tiles + tx);
  }
}

}  // namespace lfc
