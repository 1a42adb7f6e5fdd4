#include "vtklfc/core/lightfield/light_field.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {
constexpr double kPi = 3.14159265358979323846;

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

void check_camera(const LFCamera& c, std::uint32_t k) {
  LFC_CHECK_MSG(finite(c.centre) && finite(c.origin) && finite(c.ex) && finite(c.ey) &&
                    finite(c.normal) && std::isfinite(c.texel),
                "light-field camera " << k << " has non-finite geometry");
  LFC_CHECK_MSG(c.texel > 0.f, "light-field camera " << k << " texel size " << c.texel);
  LFC_CHECK_MSG(c.width > 0 && c.height > 0 && c.width <= 65536 && c.height <= 65536,
                "light-field camera " << k << " image " << c.width << " x " << c.height);
  const float tol = 1e-4f;
  LFC_CHECK_MSG(
      std::abs(glm::length(c.ex) - 1.f) < tol && std::abs(glm::length(c.ey) - 1.f) < tol &&
          std::abs(glm::length(c.normal) - 1.f) < tol && std::abs(glm::dot(c.ex, c.ey)) < tol &&
          std::abs(glm::dot(c.ex, c.normal)) < tol &&
          glm::length(glm::cross(c.ex, c.ey) - c.normal) < 10.f * tol,
      "light-field camera " << k << " frame is not right-handed orthonormal");
  LFC_CHECK_MSG(c.plane_distance() > 0.f, "light-field camera " << k << " image plane behind it");
}

// Grid spacing of a two-plane layout, or an error if the centres are not a regular
// square grid in the plane (row-major, as two_plane_cameras makes them).
double verify_grid(const LFCamera* cams, std::uint32_t n, const SurfaceU& s) {
  const std::uint32_t g = std::uint32_t(std::lround(std::sqrt(double(n))));
  LFC_CHECK_MSG(g * g == n, "two-plane light field with " << n << " cameras is not a square grid");
  if (g == 1) return 0.0;
  const glm::dvec3 u0(cams[0].centre), ex(cams[0].ex), ey(cams[0].ey);
  const double spacing = glm::length(glm::dvec3(cams[1].centre) - u0);
  LFC_CHECK_MSG(spacing > 0.0, "two-plane cameras 0 and 1 coincide");
  for (std::uint32_t row = 0; row < g; ++row)
    for (std::uint32_t col = 0; col < g; ++col) {
      const LFCamera& c = cams[row * g + col];
      const glm::dvec3 expect = u0 + spacing * (double(col) * ex + double(row) * ey);
      LFC_CHECK_MSG(
          glm::length(glm::dvec3(c.centre) - expect) <= 1e-4 * spacing * g + 1e-6 * glm::length(u0),
          "two-plane camera " << row * g + col << " is off the regular grid");
      LFC_CHECK_MSG(
          glm::length(c.normal - s.normal) < 1e-5f,
          "two-plane camera " << row * g + col << " does not look along the plane normal");
      LFC_CHECK_MSG(std::abs(glm::dot(c.centre - s.centre, s.normal)) <=
                        1e-5f * (glm::length(s.centre) + spacing),
                    "two-plane camera " << row * g + col << " is not on the camera plane");
    }
  return spacing;
}
}  // namespace

const char* to_string(Parameterization p) {
  return p == Parameterization::TwoPlane ? "two-plane" : "spherical";
}

Parameterization parse_parameterization(const std::string& name) {
  if (name == "spherical") return Parameterization::Spherical;
  if (name == "two-plane") return Parameterization::TwoPlane;
  throw Error("unknown light-field parameterization '" + name + "' (spherical, two-plane)");
}

LightField::LightField(Parameterization kind, const SurfaceU& surface, const Box& bounds,
                       std::vector<LFCamera> cameras, double texel, std::uint32_t page_size,
                       std::uint32_t fallback_factor, double covering_radius,
                       std::uint32_t slabs)
    : kind_(kind),
      surface_(surface),
      bounds_(bounds),
      cameras_(std::move(cameras)),
      camera_count_(std::uint32_t(cameras_.size())),
      slabs_(slabs),
      texel_(texel),
      fallback_factor_(fallback_factor) {
  LFC_CHECK_MSG(surface.kind == kind, "surface kind differs from the parameterization");
  LFC_CHECK_MSG(!cameras_.empty(), "light field without cameras");
  LFC_CHECK_MSG(slabs >= 1 && slabs <= kMaxDepthSlabs, "depth slabs " << slabs);
  LFC_CHECK_MSG(std::uint64_t(camera_count_) * slabs < 0x7fffffffu,
                camera_count_ << " cameras of " << slabs << " slabs");
  LFC_CHECK_MSG(texel > 0.0 && std::isfinite(texel), "texel size " << texel);
  LFC_CHECK_MSG(page_size >= 1 && page_size <= 4096, "page size " << page_size);
  LFC_CHECK_MSG(fallback_factor >= 1 && fallback_factor <= 256,
                "fallback factor " << fallback_factor);
  if (kind == Parameterization::Spherical)
    LFC_CHECK_MSG(surface.radius > 0.f && std::isfinite(surface.radius),
                  "sphere radius " << surface.radius);
  std::vector<std::uint32_t> widths, heights;
  std::vector<glm::dvec3> centres;
  for (std::uint32_t k = 0; k < camera_count_; ++k) {
    check_camera(cameras_[k], k);
    centres.emplace_back(cameras_[k].centre);
  }
  // Slab s of camera k is image s * N + k: the same camera (so the same window and page
  // grid), its pages after every page of slab s - 1.
  cameras_.reserve(std::size_t(camera_count_) * slabs);
  for (std::uint32_t s = 1; s < slabs; ++s)
    for (std::uint32_t k = 0; k < camera_count_; ++k) cameras_.push_back(cameras_[k]);
  for (const LFCamera& c : cameras_) {
    widths.push_back(c.width);
    heights.push_back(c.height);
  }
  layout_ = PageLayout(widths, heights, page_size);
  index_ = CameraIndex(std::move(centres));
  stats_ = layout_stats(index_);
  if (camera_count_ == 1) stats_.mean_spacing = stats_.min_spacing = stats_.max_spacing = 0.0;
  if (kind == Parameterization::TwoPlane) {
    const double s = verify_grid(cameras_.data(), camera_count_, surface_);
    covering_radius_ = s * 0.7071067811865476;
  } else if (covering_radius >= 0.0) {
    covering_radius_ = covering_radius;
  } else {
    const double tol = 0.02 * std::max(stats_.mean_spacing, 1e-6 * double(surface.radius));
    covering_radius_ =
        sphere_covering_radius_bound(index_, glm::dvec3(surface.centre), surface.radius, tol);
  }
}

void LightField::set_depth_ranges(const std::vector<float>& near, const std::vector<float>& far) {
  LFC_CHECK_MSG(near.size() == cameras_.size() && far.size() == cameras_.size(),
                "depth ranges of " << near.size() << " / " << far.size() << " cameras for "
                                   << cameras_.size());
  for (std::size_t k = 0; k < cameras_.size(); ++k) {
    LFC_CHECK_MSG(far[k] == 0.f || (std::isfinite(near[k]) && std::isfinite(far[k]) &&
                                    near[k] > 0.f && far[k] >= near[k]),
                  "camera " << k << ": depth range [" << near[k] << ", " << far[k] << "]");
    cameras_[k].depth_near = far[k] == 0.f ? 0.f : near[k];
    cameras_[k].depth_far = far[k];
  }
}

LightField LightField::with_slabs(std::uint32_t slabs) const {
  return LightField(kind_, surface_, bounds_,
                    std::vector<LFCamera>(cameras_.begin(), cameras_.begin() + camera_count_),
                    texel_, page_size(), fallback_factor_, covering_radius_, slabs);
}

bool LightField::has_depth() const {
  for (const LFCamera& c : cameras_)
    if (c.has_depth()) return true;
  return false;
}

std::uint32_t LightField::fallback_width(std::uint32_t k) const {
  return (cameras_[k].width + fallback_factor_ - 1) / fallback_factor_;
}
std::uint32_t LightField::fallback_height(std::uint32_t k) const {
  return (cameras_[k].height + fallback_factor_ - 1) / fallback_factor_;
}

LFCamera LightField::fallback_camera(std::uint32_t k) const {
  LFCamera c = cameras_[k];
  c.texel = float(double(c.texel) * fallback_factor_);
  c.width = fallback_width(k);
  c.height = fallback_height(k);
  return c;
}

double choose_texel_size(const VolumeGrid& grid, const LightFieldSpec& spec) {
  if (spec.texel_size > 0.0) return spec.texel_size;
  LFC_CHECK_MSG(spec.viewport_width > 0 && spec.viewport_height > 0,
                "viewport " << spec.viewport_width << " x " << spec.viewport_height);
  const ViewParams& v = spec.default_view;
  LFC_CHECK_MSG(v.fov_deg > 0.0 && v.fov_deg < 180.0, "default view field of view " << v.fov_deg);
  LFC_CHECK_MSG(v.distance > 0.0, "default view distance " << v.distance);
  const double radius = grid.bounds().radius() > 0.0 ? grid.bounds().radius() : 1.0;
  const double d = v.distance * radius;
  const double footprint_view =
      2.0 * d * std::tan(0.5 * v.fov_deg * kPi / 180.0) / double(spec.viewport_height);
  const double footprint_data = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  return std::max(footprint_view, footprint_data > 0.0 ? footprint_data : 0.0);
}

std::uint32_t choose_page_size(std::uint32_t typical_image_side) {
  const double target = std::max(1.0, double(typical_image_side) / 8.0);
  const double e = std::round(std::log2(target));
  const double p = std::exp2(std::clamp(e, 5.0, 8.0));
  return std::uint32_t(p);
}

Box light_field_window(const VolumeGrid& grid, const LightFieldSpec& spec) {
  const Box box = grid.bounds();
  if (!spec.content) return box;
  Box w;
  w.lo = glm::clamp(spec.content->lo, box.lo, box.hi);
  w.hi = glm::clamp(spec.content->hi, box.lo, box.hi);
  LFC_CHECK_MSG(w.hi.x >= w.lo.x && w.hi.y >= w.lo.y && w.hi.z >= w.lo.z,
                "light-field content box (" << spec.content->lo.x << ", " << spec.content->lo.y
                                            << ", " << spec.content->lo.z << ") to ("
                                            << spec.content->hi.x << ", " << spec.content->hi.y
                                            << ", " << spec.content->hi.z << ") is inverted");
  return w;
}

LightField build_light_field(const VolumeGrid& grid, const LightFieldSpec& spec) {
  LFC_CHECK_MSG(grid.nx > 0 && grid.ny > 0 && grid.nz > 0,
                "volume grid " << grid.nx << " x " << grid.ny << " x " << grid.nz);
  if (spec.camera_count < 3)
    throw Error("a light field needs at least 3 cameras, got " + std::to_string(spec.camera_count) +
                ": with fewer there is no camera spacing (the unit of the aperture is 0) and no "
                "view lies between cameras");
  LFC_CHECK_MSG(spec.camera_count <= 1000000,
                "light field with " << spec.camera_count << " cameras");
  const Box box = grid.bounds();
  const double radius = box.radius() > 0.0 ? box.radius() : 1.0;
  const glm::dvec3 c = box.center();
  const double texel = choose_texel_size(grid, spec);
  LFC_CHECK_MSG(texel > 0.0 && std::isfinite(texel), "texel size " << texel);
  const Box window = light_field_window(grid, spec);
  const double dist_r = spec.surface_distance > 0.0 ? spec.surface_distance
                                                    : std::max(spec.default_view.distance, 1.05);
  std::vector<LFCamera> cams;
  SurfaceU surface;
  surface.kind = spec.parameterization;
  if (spec.parameterization == Parameterization::Spherical) {
    LFC_CHECK_MSG(dist_r >= 1.05, "sphere U radius " << dist_r << " bounding radii is below 1.05");
    const double ru = dist_r * radius;
    surface.centre = glm::vec3(c);
    surface.radius = float(ru);
    cams = spherical_cameras(box, c, ru, fibonacci_directions(spec.camera_count), texel, &window);
  } else {
    TwoPlaneGrid g;
    LFC_CHECK_MSG(glm::length(spec.plane_axis) > 0.0, "two-plane axis is zero");
    g.axis = glm::normalize(spec.plane_axis);
    g.distance = dist_r * radius;
    LFC_CHECK_MSG(spec.plane_extent > 0.0 && std::isfinite(spec.plane_extent),
                  "two-plane extent " << spec.plane_extent);
    g.extent = spec.plane_extent * radius;
    g.grid = std::max<std::uint32_t>(
        2, std::uint32_t(std::lround(std::sqrt(double(spec.camera_count)))));
    surface.centre = glm::vec3(c + g.distance * g.axis);
    surface.normal = glm::vec3(-g.axis);
    cams = two_plane_cameras(box, g, texel, &window);
  }
  std::uint32_t page = spec.page_size;
  if (page == 0) {
    std::vector<std::uint32_t> sides;
    for (const LFCamera& cam : cams) sides.push_back(std::max(cam.width, cam.height));
    std::nth_element(sides.begin(), sides.begin() + sides.size() / 2, sides.end());
    page = choose_page_size(sides[sides.size() / 2]);
  }
  if (spec.slabs < 1 || spec.slabs > kMaxDepthSlabs)
    throw Error("depth slabs " + std::to_string(spec.slabs) + ": 1 (whole images) to " +
                std::to_string(kMaxDepthSlabs));
  return LightField(spec.parameterization, surface, box, std::move(cams), texel, page,
                    spec.fallback_factor, -1.0, spec.slabs);
}

}  // namespace lfc
