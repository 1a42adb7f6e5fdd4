#include "vtklfc/vtk/lightfield_build.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/camera_layout.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/stats.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {

RenderedLightField render_light_field(std::shared_ptr<VolumeScene> scene, LightField lf,
                                      MapperKind mapper, const PageRenderOptions& options,
                                      const BuildProgressFn& progress) {
  RenderedLightField out;
  out.lf = std::move(lf);
  out.pages = PageStore(out.lf.layout());
  out.fallback = FallbackLightField(out.lf);
  PageRenderer renderer(std::move(scene), out.lf, mapper, options);
  auto stage = [&](BuildStage s) -> PageProgressFn {
    if (!progress) return {};
    return [&progress, s](const PageRenderProgress& p) { return progress(s, p); };
  };
  out.fallback_result = renderer.render_fallback(out.fallback, stage(BuildStage::Fallback));
  if (!out.fallback_result.cancelled)
    out.page_result = renderer.render_all_pages(out.pages, stage(BuildStage::Pages));
  return out;
}

LightField rotated_spherical_light_field(const VolumeGrid& grid, const LightFieldSpec& spec_in,
                                         const glm::dvec3& direction) {
  LightFieldSpec spec = spec_in;
  spec.parameterization = Parameterization::Spherical;
  const LightField base = build_light_field(grid, spec);
  LFC_CHECK_MSG(glm::length(direction) > 0.0, "rotated light field: zero direction");
  const glm::dvec3 b = glm::normalize(direction);
  const glm::dvec3 c(base.surface().centre);
  const double ru = double(base.surface().radius);
  const glm::dvec3 v = point_between_cameras(base, c + ru * b);
  const glm::dvec3 a = glm::normalize(v - c);
  // Rodrigues rotation taking a to b.
  const glm::dvec3 axis = glm::cross(a, b);
  const double s = glm::length(axis), cs = glm::dot(a, b);
  auto rotate = [&](const glm::dvec3& x) {
    if (s < 1e-15) return cs > 0.0 ? x : -x;  // a == b, or antipodal (point reflection)
    const glm::dvec3 k = axis / s;
    return x * cs + glm::cross(k, x) * s + k * glm::dot(k, x) * (1.0 - cs);
  };
  std::vector<glm::dvec3> dirs = fibonacci_directions(spec.camera_count);
  for (glm::dvec3& d : dirs) d = glm::normalize(rotate(d));
  const Box window = light_field_window(grid, spec);
  std::vector<LFCamera> cams =
      spherical_cameras(base.bounds(), c, ru, dirs, base.texel_size(), &window);
  return LightField(Parameterization::Spherical, base.surface(), base.bounds(), std::move(cams),
                    base.texel_size(), base.page_size(), base.fallback_factor(), -1.0,
                    base.slab_count());
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool same_view(const ViewParams& a, const ViewParams& b) {
  return std::abs(a.azimuth_deg - b.azimuth_deg) < 1e-9 &&
         std::abs(a.elevation_deg - b.elevation_deg) < 1e-9 &&
         std::abs(a.distance - b.distance) < 1e-9 && a.fov_deg == b.fov_deg;
}

}  // namespace

std::vector<CurvePoint> ssim_curve(std::shared_ptr<VolumeScene> scene, const CurveOptions& o,
                                   const std::function<void(const CurvePoint&)>& log) {
  LFC_CHECK_MSG(!o.camera_counts.empty(), "SSIM curve: no camera counts");
  LFC_CHECK_MSG(!o.apertures.empty(), "SSIM curve: no apertures");
  LFC_CHECK_MSG(o.zoom >= 1.0 && o.zoom <= 64.0, "SSIM curve: zoom " << o.zoom << " (1 to 64)");
  LFC_CHECK_MSG(o.width >= 11 && o.height >= 11,
                "SSIM curve: viewport " << o.width << " x " << o.height << " (SSIM needs 11 x 11)");
  const VolumeGrid& grid = scene->volume().grid();
  std::string why;
  LFC_CHECK_MSG(!o.depth || scene->depth_supported(&why), why);
  std::unique_ptr<DepthRenderer> depth_renderer;
  if (o.depth)
    depth_renderer =
        std::make_unique<DepthRenderer>(scene->volume(), scene->opacity_table(), o.depth_options);
  OffscreenRenderer reference_renderer(scene, o.mapper);
  ImageRGBA8 reference;
  ViewParams reference_view;
  bool have_reference = false;
  SsimResult preview_score;

  std::vector<CurvePoint> out;
  for (std::uint32_t n : o.camera_counts) {
    LightFieldSpec spec;
    spec.parameterization = o.parameterization;
    spec.camera_count = n;
    spec.viewport_width = o.width;
    spec.viewport_height = o.height;
    spec.default_view = o.view;
    spec.fallback_factor = o.fallback_factor;
    spec.content = o.content;
    const glm::dvec3 dir = orbit_direction(o.view.azimuth_deg, o.view.elevation_deg);
    LightField lf;
    glm::dvec3 eye;
    if (o.parameterization == Parameterization::Spherical) {
      lf = rotated_spherical_light_field(grid, spec, dir);
      eye = glm::dvec3(lf.surface().centre) + double(lf.surface().radius) * dir;
    } else {
      lf = build_light_field(grid, spec);
      const glm::dvec3 c = lf.bounds().center();
      eye = point_between_cameras(lf, c + o.view.distance * lf.bounding_radius() * dir);
    }
    CurvePoint pt;
    pt.cameras = lf.camera_count();
    std::vector<std::uint32_t> ws, hs;
    for (const LFCamera& cam : lf.cameras()) {
      ws.push_back(cam.width);
      hs.push_back(cam.height);
    }
    pt.typical_width = median(ws);
    pt.typical_height = median(hs);
    pt.page_size = lf.page_size();
    pt.pages = lf.layout().page_count();
    pt.mean_spacing = lf.mean_spacing();
    if (lf.parameterization() == Parameterization::Spherical)
      pt.mean_spacing_deg =
          2.0 * std::asin(std::min(1.0, lf.mean_spacing() / (2.0 * lf.surface().radius))) * 180.0 /
          M_PI;
    double nearest = 0.0;
    lf.index().nearest(eye, &nearest);
    pt.eye_to_nearest = lf.mean_spacing() > 0.0 ? nearest / lf.mean_spacing() : 0.0;
    pt.view = view_from_eye(lf, eye, o.view);
    if (o.zoom != 1.0)
      pt.view.fov_deg =
          2.0 * std::atan(std::tan(0.5 * pt.view.fov_deg * M_PI / 180.0) / o.zoom) * 180.0 / M_PI;

    const auto t_build = Clock::now();
    RenderedLightField built = render_light_field(scene, std::move(lf), o.mapper, o.render);
    pt.build_seconds = since(t_build);
    pt.stored_pages = built.pages.stored_count();
    if (depth_renderer) {
      const auto t_depth = Clock::now();
      DepthField field = render_depth_field(*depth_renderer, built.lf, o.threads);
      pt.depth_seconds = since(t_depth);
      pt.depth_bytes = field.bytes();
      // What the depth slab costs page testing (T = 64, as the strategies test) for the
      // view at its largest aperture: no ranges, the box's (the engine's), the layers' own.
      ViewParams tv = pt.view;
      tv.aperture = *std::max_element(o.apertures.begin(), o.apertures.end());
      const RenderParams tp = make_render_params(tv, built.lf, o.width, o.height);
      std::vector<PageIndex> tested;
      test_pages(built.lf, tp, 64, tested);
      pt.pages_tested_focal = tested.size();
      set_box_depth_ranges(built.lf);
      test_pages(built.lf, tp, 64, tested);
      pt.pages_tested_box = tested.size();
      set_depth_ranges(field, built.lf);
      test_pages(built.lf, tp, 64, tested);
      pt.pages_tested_layers = tested.size();
      built.fallback.set_depth(std::move(field));
    }
    std::vector<RenderedLightField> slabs;  // nearest the cameras first
    if (depth_renderer && o.slabs >= 2) {
      const auto t_slabs = Clock::now();
      for (std::uint32_t i = 0; i < o.slabs; ++i) {
        const DepthSlab slab{i, o.slabs};
        PageRenderOptions ro = o.render;
        ro.slab = slab;
        slabs.push_back(render_light_field(scene, built.lf, o.mapper, ro));
        RenderedLightField& part = slabs.back();
        DepthRenderOptions dopt = o.depth_options;
        dopt.slab = slab;
        const DepthRenderer slab_depth(scene->volume(), scene->opacity_table(), dopt);
        DepthField field = render_depth_field(slab_depth, part.lf, o.threads);
        set_depth_ranges(field, part.lf);
        part.fallback.set_depth(std::move(field));
        pt.slab_stored_pages += part.pages.stored_count();
      }
      pt.slab_build_seconds = since(t_slabs);
    }

    if (!have_reference || !same_view(reference_view, pt.view)) {
      ViewParams v = pt.view;
      v.aperture = 0.0;
      const PinholeCamera pin = make_pinhole(v, built.lf.bounds(), o.width, o.height);
      const auto t_ref = Clock::now();
      reference = reference_renderer.render(pin, o.render.quality);
      pt.reference_seconds = since(t_ref);
      preview_score = ssim(reference_renderer.render(pin, RenderQuality::preview(2.0)),
                           reference, o.background);
      reference_view = pt.view;
      have_reference = true;
    }
    if (o.keep_images) pt.reference = reference;
    pt.preview_ssim = preview_score.mean;
    pt.preview_object_ssim = preview_score.object_mean;
    CpuRenderOptions cpu;
    cpu.threads = o.threads;
    for (double a : o.apertures) {
      ViewParams v = pt.view;
      v.aperture = a;
      LightFieldFrame frame;
      const auto t_lf = Clock::now();
      RenderParams params = make_render_params(v, built.lf, o.width, o.height);
      params.depth_iterations = 0;  // the focal plane (the paper's method)
      TileCandidates tiles;
      build_tile_candidates(built.lf, params, 16, tiles);
      render_light_field_cpu(built.lf, params, tiles, built.pages.table_view(),
                             built.fallback.view(), frame, cpu);
      pt.render_seconds.push_back(since(t_lf));
      const SsimResult score = ssim(frame.colour, reference, o.background);
      pt.ssim.push_back(score.mean);
      pt.object_ssim.push_back(score.object_mean);
      pt.object_share.push_back(double(score.object_pixels) / double(score.interior_pixels));
      if (o.keep_images) pt.frames.push_back(std::move(frame.colour));
      if (!depth_renderer) continue;
      params.depth_iterations = RenderParams::kDefaultDepthIterations;
      LightFieldFrame dframe;
      const auto t_d = Clock::now();
      render_light_field_cpu(built.lf, params, tiles, built.pages.table_view(),
                             built.fallback.view(), dframe, cpu);
      pt.depth_render_seconds.push_back(since(t_d));
      const SsimResult ds = ssim(dframe.colour, reference, o.background);
      pt.depth_ssim.push_back(ds.mean);
      pt.depth_object_ssim.push_back(ds.object_mean);
      if (o.keep_images) pt.depth_frames.push_back(std::move(dframe.colour));
      if (slabs.empty()) continue;
      ImageRGBA8 over;
      for (std::size_t i = slabs.size(); i-- > 0;) {  // back to front
        LightFieldFrame f;
        render_light_field_cpu(slabs[i].lf, params, tiles, slabs[i].pages.table_view(),
                               slabs[i].fallback.view(), f, cpu);
        over = over.pixels.empty() ? std::move(f.colour) : composite_over(f.colour, over);
      }
      const SsimResult ss = ssim(over, reference, o.background);
      pt.slab_ssim.push_back(ss.mean);
      pt.slab_object_ssim.push_back(ss.object_mean);
      if (o.keep_images) pt.slab_frames.push_back(std::move(over));
    }
    if (log) log(pt);
    out.push_back(std::move(pt));
  }
  return out;
}

}  // namespace lfc::scene
