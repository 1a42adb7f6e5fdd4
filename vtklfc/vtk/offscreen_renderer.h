// Offscreen volume rendering into host images. One OffscreenRenderer owns one offscreen
// vtkRenderWindow, its renderer and the volume prop; it renders the scene for a pinhole
// camera (the viewer's view) or for a texel rectangle of a general off-axis projective
// camera (a light-field page) into premultiplied RGBA with row 0 at the top and real
// alpha over a transparent background, so pages can be composited later. The ray caster
// is a setting: VTK's GPU ray caster (OpenGL; on Mesa it runs on the CPU) or the
// fixed-point CPU ray caster. Needs an X display (x_display.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/image.h"
#include "vtklfc/core/view.h"
#include "vtklfc/vtk/projective_camera.h"
#include "vtklfc/vtk/render_quality.h"
#include "vtklfc/vtk/volume_scene.h"

namespace lfc::scene {

enum class MapperKind { Gpu, Cpu };

/// "gpu" or "cpu".
const char* to_string(MapperKind kind);
/// Parses "gpu" / "cpu"; throws lfc::Error otherwise.
MapperKind parse_mapper(const std::string& name);

/// Largest image side a single render accepts.
constexpr int kMaxRenderSize = 8192;

/// A plane keeping the half space its normal points into.
struct ClipPlane {
  glm::dvec3 origin, normal;
};

class OffscreenRenderer {
 public:
  /// Opens the render window; throws lfc::Error when no X display can be opened.
  explicit OffscreenRenderer(std::shared_ptr<VolumeScene> scene,
                             MapperKind mapper = MapperKind::Gpu);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Renders the view of `camera` at its width x height.
  ImageRGBA8 render(const PinholeCamera& camera,
                    const RenderQuality& quality = RenderQuality::full());
  /// Renders texels `rect` of `camera` at one pixel per texel: pixel (i, j) is texel
  /// (rect.x0 + i, rect.y0 + j). The camera's axes must be orthonormal (either handedness).
  /// With the GPU mapper a page is bit-identical to the same texels of a larger render;
  /// the fixed-point CPU mapper quantizes rays per window (RMSE up to ~2.5 levels).
  /// Throws lfc::Error for bad arguments and when VTK reports a rendering error.
  ImageRGBA8 render(const ProjectiveCamera& camera, const TexelRect& rect,
                    const RenderQuality& quality = RenderQuality::full());

  /// Renders only the intersection of the half spaces {x : dot(x - origin, normal) >= 0}
  /// from now on (a depth slab of a light-field camera, depth_slab.h); none: everything.
  void set_clip_planes(std::vector<ClipPlane> planes) { clip_ = std::move(planes); }
  /// Wall time of the last render (VTK render and read-back), seconds.
  double last_render_seconds() const { return last_seconds_; }
  MapperKind mapper() const { return mapper_; }
  /// The OpenGL renderer string of the render window (e.g. "NVIDIA H100 80GB HBM3/PCIe/SSE2"
  /// or "llvmpipe (LLVM 15.0.6, 256 bits)"), for reports: it says where the GPU mapper
  /// runs. Empty when VTK does not report it.
  std::string opengl_renderer();
  VolumeScene& scene() { return *scene_; }
  const std::shared_ptr<VolumeScene>& shared_scene() const { return scene_; }

 private:
  struct Vtk;
  std::shared_ptr<VolumeScene> scene_;
  MapperKind mapper_;
  std::unique_ptr<Vtk> vtk_;
  double last_seconds_ = 0.0;
  std::vector<ClipPlane> clip_;
};

/// Composites premultiplied `image` over an opaque background colour (0..1 per channel);
/// the result has alpha 255 everywhere (for PNGs meant for people).
ImageRGBA8 over_background(const ImageRGBA8& image, double r, double g, double b);

/// Premultiplied `front` over `back` (same size): F + (1 - aF) B per channel, rounded (a
/// nearer depth slab over a farther one).
ImageRGBA8 composite_over(const ImageRGBA8& front, const ImageRGBA8& back);

}  // namespace lfc::scene
