#include "vtklfc/vtk/vtk_volume_renderer.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "vtklfc/vtk/projective_camera.h"

namespace lfc::scene {

namespace {
engine::RenderWork to_work(const PageRenderResult& r) {
  engine::RenderWork w;
  w.pages = r.pages;
  w.stored = r.stored;
  w.empty = r.empty;
  w.renders = r.renders;
  w.texels = r.texels;
  w.seconds = r.seconds;
  return w;
}
}  // namespace

VtkVolumeRenderer::VtkVolumeRenderer(std::shared_ptr<VolumeScene> scene, const LightField& lf,
                                     MapperKind mapper, const PageRenderOptions& options)
    : scene_(scene), pages_(scene, lf, mapper, options), lf_(lf) {
  const std::string gl = pages_.renderer().opengl_renderer();
  description_ = mapper == MapperKind::Gpu
                     ? "vtkGPUVolumeRayCastMapper (OpenGL: " + (gl.empty() ? "unknown" : gl) + ")"
                     : "vtkFixedPointVolumeRayCastMapper (CPU)";
}

ImageRGBA8 VtkVolumeRenderer::render_full(const ViewParams& view, int width, int height) {
  return pages_.renderer().render(make_pinhole(view, scene_->bounds(), width, height),
                                  RenderQuality::full());
}

ImageRGBA8 VtkVolumeRenderer::render_full_rows(const ViewParams& view, int width, int height,
                                               int y0, int y1) {
  // One off-axis render of the rows: with the GPU mapper the same pixels as the whole frame.
  TexelRect rect;
  const ProjectiveCamera cam =
      from_pinhole(make_pinhole(view, scene_->bounds(), width, height), &rect);
  rect.y0 = y0;
  rect.y1 = y1;
  return pages_.renderer().render(cam, rect, RenderQuality::full());
}

ImageRGBA8 VtkVolumeRenderer::render_preview(const ViewParams& view, int width, int height,
                                             double lod) {
  return pages_.renderer().render(make_pinhole(view, scene_->bounds(), width, height),
                                  RenderQuality::preview(lod));
}

engine::RenderWork VtkVolumeRenderer::render_pages(const PageIndex* pages, std::size_t count,
                                                   PageStore& store) {
  return to_work(pages_.render_pages(std::vector<PageIndex>(pages, pages + count), store));
}

bool VtkVolumeRenderer::renders_bands() const { return pages_.texels_independent_of_window(); }

engine::RenderWork VtkVolumeRenderer::render_page_rows(PageIndex page, std::uint32_t y0,
                                                       std::uint32_t y1, std::uint8_t* texels) {
  return to_work(pages_.render_page_rows(page, y0, y1, texels));
}

ImageRGBA8 VtkVolumeRenderer::render_fallback_rows(std::uint32_t camera, std::uint32_t y0,
                                                   std::uint32_t y1) {
  return pages_.render_fallback_rows(camera, y0, y1);
}

engine::RenderWork VtkVolumeRenderer::render_fallback_image(std::uint32_t camera,
                                                            FallbackLightField& fallback) {
  const auto t0 = std::chrono::steady_clock::now();
  const ImageRGBA8 img = pages_.render_fallback_image(camera);
  fallback.set_image(camera, img);
  engine::RenderWork w;
  w.pages = 1;
  w.renders = 1;
  w.texels = std::uint64_t(img.width) * std::uint64_t(img.height);
  w.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return w;
}

engine::RenderWork VtkVolumeRenderer::render_depth_image(std::uint32_t camera, DepthField& depth,
                                                         DepthEstimate estimate) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  LFC_CHECK_MSG(scene_->depth_supported(&why), why);
  const OpacityTable opacity = scene_->opacity_table();
  if (!depth_ || depth_->options().factor != depth.factor() ||
      depth_->options().estimate != estimate || depth_->options().planes() != depth.planes() ||
      opacity.alpha != depth_opacity_.alpha ||
      opacity.lo != depth_opacity_.lo || opacity.hi != depth_opacity_.hi ||
      opacity.unit_distance != depth_opacity_.unit_distance) {
    DepthRenderOptions o;
    o.factor = depth.factor();
    o.estimate = estimate;
    o.quartiles = depth.planes() == DepthField::kPlanesWithQuartiles;
    depth_ = std::make_unique<DepthRenderer>(scene_->volume(), opacity, o);
    depth_opacity_ = opacity;
  }
  depth_->render(lf_, camera, depth);
  engine::RenderWork w;
  w.renders = 1;
  w.texels = std::uint64_t(depth.width(camera)) * depth.height(camera);
  w.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return w;
}

namespace {
class HostDepthSource final : public engine::DepthLayerSource {
 public:
  HostDepthSource(VolumePtr volume, const OpacityTable& opacity, const DepthRenderOptions& o)
      : volume_(std::move(volume)), renderer_(*volume_, opacity, o) {}
  void render(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
              std::vector<float>& out) const override {
    renderer_.render_image(lf, k, w, h, out);
  }

 private:
  VolumePtr volume_;  // before renderer_: it reads these voxels
  DepthRenderer renderer_;
};
}  // namespace

std::shared_ptr<const engine::DepthLayerSource> VtkVolumeRenderer::depth_layer_source(
    std::uint32_t factor, DepthEstimate estimate, std::uint32_t planes) {
  if (!scene_->depth_supported(nullptr)) return nullptr;
  DepthRenderOptions o;
  o.factor = factor;
  o.estimate = estimate;
  o.quartiles = planes == DepthField::kPlanesWithQuartiles;
  o.threads = std::max(1, int(std::thread::hardware_concurrency()) / 2);
  return std::make_shared<HostDepthSource>(scene_->volume_ptr(), scene_->opacity_table(), o);
}

}  // namespace lfc::scene
