// A VolumeRenderer for the engine tests without VTK: every image is ray-cast from an
// analytic scene (tests/core/lf_test_scene.h), so pages, fallback images, the full frame
// and the preview are exact and cheap. The preview is cast at every second pixel and
// repeated, so it differs from the full frame as a real preview does. Counts every call.
#pragma once

#include <cstring>
#include <map>

#include "tests/core/lf_test_scene.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/volume_renderer.h"

namespace lfc::testing {

/// The engine tests' scene: a textured disc of radius 12 through the centre of `lf`'s volume.
inline DiscScene engine_test_scene(const LightField& lf) {
  DiscScene scene;
  scene.centre = lf.bounds().center();
  scene.radius = 12.0;
  scene.period = 6.0;
  return scene;
}

/// The engine tests' settings: a small viewport, one thread, the given backend.
inline engine::EngineSettings engine_test_settings(int width, int height,
                                                   const std::string& backend = "cpu") {
  engine::EngineSettings s;
  s.width = width;
  s.height = height;
  s.backend = backend;
  s.threads = 1;
  return s;
}

class AnalyticRenderer final : public engine::VolumeRenderer {
 public:
  AnalyticRenderer(const LightField& lf, const Scene& scene) : lf_(lf), scene_(scene) {}

  std::string description() const override { return "analytic ray caster (tests)"; }

  ImageRGBA8 render_full(const ViewParams& view, int w, int h) override {
    ++full_frames;
    return cast(view, w, h, 1);
  }
  ImageRGBA8 render_preview(const ViewParams& view, int w, int h, double lod) override {
    ++previews;
    return cast(view, w, h, int(lod));
  }
  engine::RenderWork render_pages(const PageIndex* pages, std::size_t n, PageStore& store) override {
    engine::RenderWork w;
    const PageLayout& layout = lf_.layout();
    const std::uint32_t P = layout.page_size();
    std::vector<std::uint8_t> page(std::size_t(P) * P * 4);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = layout.camera_of(pages[i]);
      const ImageRGBA8& img = camera_image(k);
      std::uint32_t x0, y0, x1, y1;
      layout.texel_rect(pages[i], x0, y0, x1, y1);
      std::memset(page.data(), 0, page.size());
      for (std::uint32_t y = y0; y < y1; ++y)
        std::memcpy(page.data() + std::size_t(y - y0) * P * 4, img.at(int(x0), int(y)),
                    std::size_t(x1 - x0) * 4);
      store.put(pages[i], page.data());
      ++w.pages;
      (store.state(pages[i]) == PageState::Empty ? w.empty : w.stored)++;
      w.texels += std::uint64_t(P) * P;
      ++w.renders;
      rendered_pages.push_back(pages[i]);
    }
    return w;
  }
  bool renders_bands() const override { return bands; }
  engine::RenderWork render_page_rows(PageIndex p, std::uint32_t y0, std::uint32_t y1,
                                      std::uint8_t* texels) override {
    const PageLayout& layout = lf_.layout();
    const std::uint32_t P = layout.page_size();
    const ImageRGBA8& img = camera_image(layout.camera_of(p));
    std::uint32_t x0, ty0, x1, ty1;
    layout.texel_rect(p, x0, ty0, x1, ty1);
    engine::RenderWork w;
    for (std::uint32_t y = ty0 + y0; y < std::min(ty0 + y1, ty1); ++y) {
      std::memcpy(texels + std::size_t(y - ty0) * P * 4, img.at(int(x0), int(y)),
                  std::size_t(x1 - x0) * 4);
      w.texels += x1 - x0;
    }
    w.renders = 1;
    ++page_bands;
    return w;
  }
  ImageRGBA8 render_fallback_rows(std::uint32_t k, std::uint32_t y0, std::uint32_t y1) override {
    const ImageRGBA8 whole = render_image(lf_, k, lf_.fallback_camera(k), scene_);
    ImageRGBA8 rows(whole.width, int(y1 - y0));
    std::memcpy(rows.pixels.data(), whole.at(0, int(y0)), rows.pixels.size());
    ++fallback_bands;
    return rows;
  }
  engine::RenderWork render_fallback_image(std::uint32_t k, FallbackLightField& fb) override {
    fb.set_image(k, render_image(lf_, k, lf_.fallback_camera(k), scene_));
    engine::RenderWork w;
    w.pages = 1;
    w.renders = 1;
    w.texels = std::uint64_t(lf_.fallback_width(k)) * lf_.fallback_height(k);
    ++fallback_images;
    return w;
  }

  bool can_render_depth(std::string* why) const override {
    if (!depth && why) *why = "depth layers off in this test";
    return depth;
  }
  engine::RenderWork render_depth_image(std::uint32_t k, DepthField& field,
                                        DepthEstimate) override {
    render_depth_layer(lf_, k, scene_, field);
    ++depth_images;
    engine::RenderWork w;
    w.renders = 1;
    w.texels = std::uint64_t(field.width(k)) * field.height(k);
    return w;
  }

  std::shared_ptr<const engine::DepthLayerSource> depth_layer_source(std::uint32_t factor,
                                                                     DepthEstimate,
                                                                     std::uint32_t planes) override {
    if (!depth) return nullptr;
    struct Source final : engine::DepthLayerSource {
      const Scene* scene;
      std::uint32_t factor, planes;
      void render(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                  std::vector<float>& out) const override {
        out = depth_planes(depth_layer_values(lf, k, *scene, factor, w, h), planes);
      }
    };
    auto s = std::make_shared<Source>();
    s->scene = &scene_;
    s->planes = planes;
    s->factor = factor;
    return s;
  }

  bool depth = false;  ///< whether it renders depth layers (the scene's surfaces)
  bool bands = false;  ///< whether it renders bands of page and fallback rows
  int full_frames = 0, previews = 0, fallback_images = 0, depth_images = 0;
  int page_bands = 0, fallback_bands = 0;
  std::vector<PageIndex> rendered_pages;

 private:
  const ImageRGBA8& camera_image(std::uint32_t k) {
    auto it = images_.find(k);
    if (it == images_.end())
      it = images_.emplace(k, render_image(lf_, k, lf_.camera(k), scene_)).first;
    return it->second;
  }
  ImageRGBA8 cast(const ViewParams& view, int w, int h, int step) const {
    const PinholeCamera cam = make_pinhole(view, lf_.bounds(), w, h);
    ImageRGBA8 img(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int sx = x - x % step, sy = y - y % step;
        const glm::dvec3 d = glm::normalize(glm::dvec3(cam.pixel_direction(sx, sy)));
        const glm::dvec4 c = scene_.trace(glm::dvec3(cam.eye), d);
        for (int i = 0; i < 4; ++i) img.at(x, y)[i] = to_u8(c[i]);
      }
    return img;
  }

  const LightField& lf_;
  const Scene& scene_;
  std::map<std::uint32_t, ImageRGBA8> images_;
};

}  // namespace lfc::testing
