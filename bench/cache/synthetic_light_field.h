// A synthetic spherical light field for testing and benchmarking the caching strategies
// without pixels: N cameras on a Fibonacci sphere, square W x W images cut into P x P
// pages, and a closed-form page test (a model, not the ray-sampling page test of
// core/lightfield). It is its own ground truth: "required" means what this model says.
// Scales to millions of pages at no memory cost beyond the cache's own tables.
//
// Model of pages_for_view: cameras within an angle (aperture radius, never below the
// lattice's covering radius, plus the spread of the view's rays over the camera sphere
// when the eye is off the sphere) of the view direction; in each, the window of pages the
// view's frustum covers at the reference plane (shrinks when zooming in), shifted by the
// focus offset times the camera's parallax. Pages wholly outside the image's inscribed
// disc (scaled by `empty_margin`) are EMPTY, like the corners around a volume's silhouette.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/cache/view_page_query.h"

namespace lfc {

struct SyntheticSphereSpec {
  std::uint32_t cameras = 1000;  ///< N
  std::uint32_t width = 1024;    ///< W: texels per image side
  std::uint32_t page_size = 64;  ///< P
  double sphere_radius = 3.0;    ///< R_U in bounding radii (the default orbit distance)
  double empty_margin = 1.0;     ///< EMPTY outside the disc of radius margin * W/2; 0: none

  /// "model:cameras=1000,width=1024,page=64[,radius=3][,empty=1]" (also N=, W=, P=).
  /// Throws lfc::Error naming the bad part.
  static SyntheticSphereSpec parse(const std::string& text);
  std::string to_string() const;
  std::uint64_t page_count() const;
};

class SyntheticSphereLightField : public ViewPageQuery, public PageSource {
 public:
  explicit SyntheticSphereLightField(const SyntheticSphereSpec& spec);

  const SyntheticSphereSpec& spec() const { return spec_; }
  const PageLayout& layout() const override { return layout_; }
  void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const override;
  bool page_is_empty(PageIndex page) const override;
  /// A premultiplied RGBA pattern that depends on the page (copied from a small set of
  /// prepared pages, so a load costs what a real memcpy of a page costs).
  void read_page(PageIndex page, std::uint8_t* dst) const override;

  const glm::dvec3& camera_direction(std::uint32_t k) const { return dirs_[k]; }
  /// Mean angular spacing of the cameras, radians: sqrt(4 pi / N).
  double spacing() const { return spacing_; }

 private:
  SyntheticSphereSpec spec_;
  PageLayout layout_;
  std::vector<glm::dvec3> dirs_, ex_, ey_;
  double spacing_ = 0.0;
  std::vector<std::uint8_t> patterns_;  // kPatterns pages of P*P*4 bytes
  static constexpr std::uint32_t kPatterns = 16;
};

}  // namespace lfc
