// The engine's volume renderer (engine/volume_renderer.h) through VTK: one offscreen
// render window (PageRenderer's) renders the full-resolution and preview frames of the
// viewer's camera and the light field's pages and fallback images, so the volume's
// textures exist once on the GPU.
#pragma once

#include <memory>
#include <string>

#include "vtklfc/engine/volume_renderer.h"
#include "vtklfc/vtk/page_renderer.h"

namespace lfc::scene {

class VtkVolumeRenderer final : public engine::VolumeRenderer {
 public:
  /// The light field must outlive the renderer.
  VtkVolumeRenderer(std::shared_ptr<VolumeScene> scene, const LightField& lf,
                    MapperKind mapper = MapperKind::Gpu, const PageRenderOptions& options = {});

  std::string description() const override { return description_; }
  ImageRGBA8 render_full(const ViewParams& view, int width, int height) override;
  ImageRGBA8 render_full_rows(const ViewParams& view, int width, int height, int y0,
                              int y1) override;
  ImageRGBA8 render_preview(const ViewParams& view, int width, int height, double lod) override;
  engine::RenderWork render_pages(const PageIndex* pages, std::size_t count,
                                  PageStore& store) override;
  /// The GPU mapper's rays do not depend on the window; the fixed-point mapper's do.
  bool renders_bands() const override;
  engine::RenderWork render_page_rows(PageIndex page, std::uint32_t y0, std::uint32_t y1,
                                      std::uint8_t* texels) override;
  ImageRGBA8 render_fallback_rows(std::uint32_t camera, std::uint32_t y0, std::uint32_t y1) override;
  engine::RenderWork render_fallback_image(std::uint32_t camera,
                                           FallbackLightField& fallback) override;
  /// Depth layers are marched on the host through the scene's volume with its opacity
  /// (depth_render.h), not through VTK: single-channel composite scenes.
  bool can_render_depth(std::string* why) const override { return scene_->depth_supported(why); }
  engine::RenderWork render_depth_image(std::uint32_t camera, DepthField& depth,
                                        DepthEstimate estimate) override;
  /// A host depth renderer of the current opacity (it keeps the volume alive), for a
  /// background thread: half the cores per layer.
  std::shared_ptr<const engine::DepthLayerSource> depth_layer_source(
      std::uint32_t factor, DepthEstimate estimate, std::uint32_t planes) override;

  PageRenderer& page_renderer() { return pages_; }
  VolumeScene& scene() { return *scene_; }

 private:
  std::shared_ptr<VolumeScene> scene_;
  PageRenderer pages_;
  const LightField& lf_;
  std::string description_;
  // The depth renderer of the current opacity and options (rebuilt when they change).
  std::unique_ptr<DepthRenderer> depth_;
  OpacityTable depth_opacity_;
};

}  // namespace lfc::scene
