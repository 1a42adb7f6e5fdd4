// A light field's geometry, built from the scene and the viewport (README "Resolution",
// "Page size"): parameterization and surface U, the cameras, the page layout of the
// full-resolution images, the fallback resolution and the layout measures (mean spacing:
// the unit of ViewParams::aperture; covering radius bound). It holds no texels: those live
// in the page store, the fallback light field and the caches.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vtklfc/core/lightfield/camera_index.h"
#include "vtklfc/core/lightfield/camera_layout.h"
#include "vtklfc/core/lightfield/depth_slab.h"
#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/lightfield/surface.h"
#include "vtklfc/core/view.h"
#include "vtklfc/core/volume.h"

namespace lfc {

/// "spherical" / "two-plane".
const char* to_string(Parameterization p);
/// Inverse of to_string; throws lfc::Error naming the accepted values.
Parameterization parse_parameterization(const std::string& name);

/// The largest aperture the product offers, in mean camera spacings (ViewParams::aperture).
/// At this aperture about pi a^2 s^2 / (area per camera) ~ 30 cameras contribute to each
/// pixel (tent weights over a disc of radius a spacings), against 1 at aperture 0;
/// render and page-testing cost grow accordingly (the paper reports 5 fps at full aperture
/// against 40 fps at the smallest).
constexpr double kFullAperture = 3.0;

/// Everything a light field is built from; zero overrides mean "choose from the scene".
struct LightFieldSpec {
  Parameterization parameterization = Parameterization::Spherical;
  /// Spherical: N. Two-plane: rounded to the nearest square grid (at least 2 x 2).
  std::uint32_t camera_count = 256;
  int viewport_width = 1280;
  int viewport_height = 720;
  /// The default view: its distance sets R_U, its pixel footprint at C the texel size.
  ViewParams default_view;

  double surface_distance = 0.0;      ///< override R_U (radius or plane distance), bounding radii
  double texel_size = 0.0;            ///< override, world units
  std::uint32_t page_size = 0;        ///< override P (power of two not required)
  std::uint32_t fallback_factor = 8;  ///< fallback texel = texel * factor
  double plane_extent = 1.0;          ///< two-plane: half side of the camera square, bounding radii
  glm::dvec3 plane_axis{0.0, 0.0, 1.0};  ///< two-plane: from C towards U
  /// The part of the volume that can show anything (e.g. opaque_bounds of its voxels and
  /// opacity): the camera images cover it alone (clipped to the volume's box). The surface,
  /// the cameras and the views stay those of the whole volume.
  std::optional<Box> content;
  /// Depth slabs per camera (depth_slab.h; 1: whole images): each camera also imaged as
  /// that many slabs, composited per candidate (README "Depth slabs").
  std::uint32_t slabs = 1;
};

class LightField {
 public:
  LightField() = default;
  /// Assembles a light field from its parts (the builder and the store reader use it):
  /// checks the cameras, numbers the pages and measures the layout.
  /// covering_radius < 0 computes the bound (a few ms per thousand cameras).
  /// slabs >= 2: every camera is also imaged as that many depth slabs (depth_slab.h, a
  /// multi-plane image), each slab an image of its own (README "Depth slabs").
  LightField(Parameterization kind, const SurfaceU& surface, const Box& bounds,
             std::vector<LFCamera> cameras, double texel, std::uint32_t page_size,
             std::uint32_t fallback_factor, double covering_radius = -1.0,
             std::uint32_t slabs = 1);
  /// This light field with every camera imaged as `slabs` depth slabs (1: whole images).
  LightField with_slabs(std::uint32_t slabs) const;

  Parameterization parameterization() const { return kind_; }
  const SurfaceU& surface() const { return surface_; }
  const Box& bounds() const { return bounds_; }
  double bounding_radius() const { return bounds_.radius() > 0.0 ? bounds_.radius() : 1.0; }

  /// The cameras (distinct centres): the layout, the spacing, the candidates of a pixel.
  std::uint32_t camera_count() const { return camera_count_; }
  /// Depth slabs per camera (1: each camera has one whole image).
  std::uint32_t slab_count() const { return slabs_; }
  /// Images: one per camera and slab, image j = slab * camera_count() + camera (slab 0
  /// first, nearest the cameras). Pages, the fallback and the depth layers are per image;
  /// with one slab, images are cameras.
  std::uint32_t image_count() const { return std::uint32_t(cameras_.size()); }
  std::uint32_t camera_of_image(std::uint32_t j) const { return j % camera_count_; }
  DepthSlab slab_of_image(std::uint32_t j) const { return {j / camera_count_, slabs_}; }
  /// Camera (or image) k's geometry; an image has its camera's.
  const LFCamera& camera(std::uint32_t k) const { return cameras_[k]; }
  /// Every image's camera record (image_count() entries).
  const std::vector<LFCamera>& cameras() const { return cameras_; }
  LFCameraArrayView camera_view() const { return {cameras_.data(), image_count()}; }

  double texel_size() const { return texel_; }
  std::uint32_t page_size() const { return layout_.page_size(); }
  const PageLayout& layout() const { return layout_; }

  /// Fallback light field: same cameras, texel * factor, image ceil(W / f) x ceil(H / f).
  std::uint32_t fallback_factor() const { return fallback_factor_; }
  std::uint32_t fallback_width(std::uint32_t k) const;
  std::uint32_t fallback_height(std::uint32_t k) const;
  /// Camera k at fallback resolution (for the page renderer).
  LFCamera fallback_camera(std::uint32_t k) const;

  /// Sets each image's depth range (LFCamera::depth_near/far; far 0: none), as the
  /// depth layers found them. Throws lfc::Error on a size mismatch or an inverted range.
  void set_depth_ranges(const std::vector<float>& near, const std::vector<float>& far);
  bool has_depth() const;

  const CameraIndex& index() const { return index_; }
  const LayoutStats& stats() const { return stats_; }
  double mean_spacing() const { return stats_.mean_spacing; }
  /// Proven upper bound on the distance from any point of U (two-plane: of the camera
  /// square) to its nearest camera.
  double covering_radius_bound() const { return covering_radius_; }
  /// Aperture radius r in world units for ViewParams::aperture (in mean spacings).
  double aperture_radius(double aperture) const {
    return aperture > 0.0 ? aperture * stats_.mean_spacing : 0.0;
  }

 private:
  Parameterization kind_ = Parameterization::Spherical;
  SurfaceU surface_;
  Box bounds_;
  std::vector<LFCamera> cameras_;  // one per image
  std::uint32_t camera_count_ = 0, slabs_ = 1;
  double texel_ = 0.0;
  std::uint32_t fallback_factor_ = 8;
  PageLayout layout_;
  CameraIndex index_;
  LayoutStats stats_;
  double covering_radius_ = 0.0;
};

/// Texel size chosen from the scene and viewport (README "Resolution"): the larger of the
/// default view's pixel footprint at the reference plane through C and the smallest voxel
/// spacing.
double choose_texel_size(const VolumeGrid& grid, const LightFieldSpec& spec);
/// Page size from the typical image side (README "Page size"): the power of two in
/// [32, 256] nearest (in log scale) to side / 8.
std::uint32_t choose_page_size(std::uint32_t typical_image_side);

/// Builds the light field for a volume grid and spec. Throws lfc::Error on a spec that
/// cannot work (camera count 0, U inside the box, images too large, ...).
LightField build_light_field(const VolumeGrid& grid, const LightFieldSpec& spec);
/// The box the cameras' images of build_light_field cover: spec.content clipped to the
/// volume's box, or the box. Throws lfc::Error for an inverted content box.
Box light_field_window(const VolumeGrid& grid, const LightFieldSpec& spec);

}  // namespace lfc
