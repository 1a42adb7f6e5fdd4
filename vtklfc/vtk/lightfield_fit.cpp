#include "vtklfc/vtk/lightfield_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The step's views: eyes spread over azimuth (two elevations), each moved to the point
/// between cameras nearest it.
std::vector<ViewParams> views_between(const LightField& lf, const FitOptions& o) {
  std::vector<ViewParams> out;
  const glm::dvec3 c = lf.bounds().center();
  for (int i = 0; i < o.views; ++i) {
    const double az = 17.0 + 360.0 * i / o.views;
    const double el = i % 2 ? -25.0 : 35.0;
    const glm::dvec3 eye = c + double(lf.surface().radius) * orbit_direction(az, el);
    ViewParams v = view_from_eye(lf, point_between_cameras(lf, eye), o.spec.default_view);
    v.aperture = o.aperture;
    out.push_back(v);
  }
  return out;
}

}  // namespace

std::vector<FitStep> fit_light_field(std::shared_ptr<VolumeScene> scene, const FitOptions& o,
                                     const std::function<void(const FitStep&)>& log,
                                     RenderedLightField* chosen) {
  LFC_CHECK_MSG(o.target_ssim > 0.0 && o.target_ssim < 1.0,
                "fit: target SSIM " << o.target_ssim << " (0 to 1)");
  LFC_CHECK_MSG(o.first_cameras >= 12 && o.max_cameras >= o.first_cameras,
                "fit: cameras " << o.first_cameras << " to " << o.max_cameras);
  const int width = o.spec.viewport_width, height = o.spec.viewport_height;
  LFC_CHECK_MSG(o.views >= 1 && width >= 11 && height >= 11, "fit: views or viewport");
  std::string why;
  LFC_CHECK_MSG(!o.depth || scene->depth_supported(&why), why);
  std::unique_ptr<DepthRenderer> depth;
  if (o.depth)
    depth = std::make_unique<DepthRenderer>(scene->volume(), scene->opacity_table(),
                                            o.depth_options);
  OffscreenRenderer reference(scene, o.mapper);
  std::vector<FitStep> steps;
  for (std::uint32_t n = o.first_cameras;; n = std::min(o.max_cameras, 2 * n)) {
    LightFieldSpec spec = o.spec;
    spec.camera_count = n;
    FitStep st;
    st.cameras = n;
    const auto t0 = std::chrono::steady_clock::now();
    RenderedLightField built =
        render_light_field(scene, build_light_field(scene->volume().grid(), spec), o.mapper,
                           o.render);
    if (depth) {
      DepthField field = render_depth_field(*depth, built.lf, o.threads);
      st.depth_bytes = field.bytes();
      set_depth_ranges(field, built.lf);
      built.fallback.set_depth(std::move(field));
    }
    st.build_seconds = since(t0);
    st.pages = built.lf.layout().page_count();
    st.stored_pages = built.pages.stored_count();
    st.stored_bytes = built.pages.stored_bytes();
    CpuRenderOptions cpu;
    cpu.threads = o.threads;
    st.min_ssim = st.min_object = 1.0;
    const std::vector<ViewParams> views = views_between(built.lf, o);
    for (const ViewParams& v : views) {
      ViewParams rv = v;
      rv.aperture = 0.0;
      const ImageRGBA8 ref =
          reference.render(make_pinhole(rv, built.lf.bounds(), width, height),
                           RenderQuality::full());
      LightFieldFrame frame;
      render_view_cpu(built.lf, v, width, height, built.pages.table_view(),
                      built.fallback.view(), frame, 16, cpu);
      const SsimResult s = ssim(frame.colour, ref, glm::vec3(0.f));
      st.mean_ssim += s.mean / double(views.size());
      st.mean_object += s.object_mean / double(views.size());
      st.min_ssim = std::min(st.min_ssim, s.mean);
      st.min_object = std::min(st.min_object, s.object_mean);
    }
    st.reached = (o.object ? st.mean_object : st.mean_ssim) >= o.target_ssim;
    steps.push_back(st);
    if (log) log(st);
    if (st.reached || n >= o.max_cameras) {
      if (chosen) *chosen = std::move(built);
      break;
    }
  }
  return steps;
}

}  // namespace lfc::scene
