// Building a complete light field through the VTK scene (geometry from the core builder,
// every full-resolution page and the fallback light field rendered by the PageRenderer),
// and the measurement it exists for: SSIM of light-field renderings of a view between
// cameras against the full-resolution VTK rendering of that view, as the number of
// cameras grows (the "SSIM vs camera count" curve of docs/lightfield.md).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/vtk/page_renderer.h"

namespace lfc::scene {

/// A light field with its texels in host memory.
struct RenderedLightField {
  LightField lf;
  PageStore pages;
  FallbackLightField fallback;
  PageRenderResult page_result;      ///< the full-resolution pages
  PageRenderResult fallback_result;  ///< the fallback images
  bool complete() const { return !page_result.cancelled && !fallback_result.cancelled; }
};

/// Which part of a build a progress report is about.
enum class BuildStage { Fallback, Pages };
using BuildProgressFn = std::function<bool(BuildStage, const PageRenderProgress&)>;

/// Renders every page of `lf` and its fallback light field (fallback first: it is what a
/// viewer needs before anything else). A cancelled build returns what was rendered.
RenderedLightField render_light_field(std::shared_ptr<VolumeScene> scene, LightField lf,
                                      MapperKind mapper, const PageRenderOptions& options = {},
                                      const BuildProgressFn& progress = {});

/// The spherical light field of `spec` with its Fibonacci layout rotated about C so that a
/// vertex of the cameras' Voronoi diagram (a point between cameras) lies in `direction`
/// from C: a fixed view can then sit between cameras for every camera count. Texel and
/// page size are chosen as build_light_field chooses them.
LightField rotated_spherical_light_field(const VolumeGrid& grid, const LightFieldSpec& spec,
                                         const glm::dvec3& direction);

/// Settings of the SSIM-vs-camera-count measurement.
struct CurveOptions {
  Parameterization parameterization = Parameterization::Spherical;
  std::vector<std::uint32_t> camera_counts{12, 48, 192};
  int width = 160, height = 160;  ///< viewport of the view and of the resolution choice
  /// The view: orbit angles and fov. Spherical: the layout is rotated so that the eye
  /// (on U, at distance R_U) sits between cameras. Two-plane: the eye moves to the
  /// Voronoi vertex (cell centre) nearest to where this view's eye line meets U.
  ViewParams view;
  /// The frames zoom this many times into the view (its fov narrowed) while the light
  /// field keeps the resolution chosen for the view: 1 samples at the texel footprint,
  /// Z > 1 magnifies the texels Z times (stability past the resolution).
  double zoom = 1.0;
  std::vector<double> apertures{0.0, 1.0};  ///< in mean camera spacings
  MapperKind mapper = MapperKind::Cpu;      ///< for the pages and the reference alike
  PageRenderOptions render;
  std::uint32_t fallback_factor = 8;
  std::optional<Box> content;  ///< LightFieldSpec::content of every light field
  glm::vec3 background{0.f, 0.f, 0.f};  ///< SSIM luminance is taken over this
  int threads = 0;                      ///< CPU light-field renderer threads (0: all)
  /// Keep the reference and every light-field frame in the curve points.
  bool keep_images = false;
  /// Also render the cameras' depth layers and every aperture with depth-aware sampling
  /// beside the focal-plane frame (the same pages); the scene must support depth.
  bool depth = false;
  DepthRenderOptions depth_options;
  /// With depth and slabs >= 2: also build every camera as that many depth slabs
  /// (depth_slab.h), each with its own pages and depth layer, and composite the slabs'
  /// depth-aware frames front to back (the slab rows: up to `slabs` times the pages).
  std::uint32_t slabs = 0;
};

/// One camera count of the curve.
struct CurvePoint {
  std::uint32_t cameras = 0;
  std::uint32_t typical_width = 0, typical_height = 0;  ///< median camera image
  std::uint32_t page_size = 0;
  std::uint64_t pages = 0, stored_pages = 0;
  double mean_spacing_deg = 0.0;       ///< spherical: mean spacing as an angle at C; plane: 0
  double mean_spacing = 0.0;           ///< world units
  double eye_to_nearest = 0.0;         ///< eye to its nearest camera, in mean spacings
  ViewParams view;                     ///< the view rendered
  double build_seconds = 0.0;          ///< pages + fallback
  std::vector<double> ssim;            ///< per aperture (CurveOptions::apertures)
  std::vector<double> object_ssim;     ///< per aperture: over the object's footprint
  std::vector<double> object_share;    ///< per aperture: footprint / interior pixels
  std::vector<double> render_seconds;  ///< CPU light-field render per aperture
  double reference_seconds = 0.0;      ///< the VTK reference render (0 when reused)
  /// VTK's lod-2 preview of the same view against the reference (frame, object).
  double preview_ssim = 0.0, preview_object_ssim = 0.0;
  ImageRGBA8 reference;                ///< when keep_images: the VTK rendering of the view
  std::vector<ImageRGBA8> frames;      ///< when keep_images: per aperture
  // With CurveOptions::depth: the depth layers and the depth-aware frames.
  double depth_seconds = 0.0;            ///< rendering the depth layers
  /// Pages page testing (T = 64) gives the view at the largest aperture: focal plane only,
  /// with the box's depth ranges (the engine's), with the layers' own ranges.
  std::size_t pages_tested_focal = 0, pages_tested_box = 0, pages_tested_layers = 0;
  std::uint64_t depth_bytes = 0;         ///< their resident size
  std::vector<double> depth_ssim, depth_object_ssim, depth_render_seconds;  ///< per aperture
  std::vector<ImageRGBA8> depth_frames;  ///< when keep_images
  // With CurveOptions::slabs: the light field of depth slabs.
  double slab_build_seconds = 0.0;       ///< every slab's pages, fallback and layers
  std::uint64_t slab_stored_pages = 0;   ///< all slabs
  std::vector<double> slab_ssim, slab_object_ssim;  ///< per aperture
  std::vector<ImageRGBA8> slab_frames;   ///< when keep_images
};

/// Runs the measurement; `log`, when given, gets one line per camera count as it finishes.
std::vector<CurvePoint> ssim_curve(std::shared_ptr<VolumeScene> scene, const CurveOptions& options,
                                   const std::function<void(const CurvePoint&)>& log = {});

}  // namespace lfc::scene
