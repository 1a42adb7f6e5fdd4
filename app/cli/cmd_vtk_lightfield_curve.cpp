// `lfcvr lightfield curve`: SSIM of a view between cameras against the full-resolution VTK
// rendering, for several camera counts, focal plane and depth layers (docs/lightfield.md).
// Needs an X display.
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/depth_option.h"
#include "app/cli/lightfield_commands.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/view.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/svg_chart.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfcvr::lightfield_cmd {

namespace {

using namespace vtkcli;

struct CurveArgs {
  StackArgs stack;
  std::vector<std::uint32_t> cameras{12, 48, 192, 768};
  std::string parameterization = "spherical";
  std::string size = "320x320";
  lfc::ViewParams view;
  std::vector<double> apertures{0.0, 1.0, 3.0};
  std::string mapper = "cpu";
  std::string csv, chart, images;
  int threads = 0;
  DepthArgs depth;
  bool whole_box = false;
  double zoom = 1.0;
  std::uint32_t slabs = 0;
};

void run_curve(CurveArgs& a) {
  lfc::scene::CurveOptions o;
  o.parameterization = lfc::parse_parameterization(a.parameterization);
  o.camera_counts = a.cameras;
  parse_size(a.size, o.width, o.height);
  o.view = a.view;
  o.view.distance = 3.0;
  o.apertures = a.apertures;
  o.mapper = lfc::scene::parse_mapper(a.mapper);
  o.threads = a.threads;
  o.keep_images = !a.images.empty();
  o.depth = a.depth.on;
  o.depth_options = a.depth.options(a.threads);
  o.zoom = a.zoom;
  o.slabs = a.slabs;
  if (o.slabs >= 2 && !o.depth)
    throw lfc::Error("--slabs needs --depth (each slab has its own depth layer)");
  if (!a.images.empty() && !std::filesystem::is_directory(a.images))
    throw lfc::Error(a.images + ": no such folder");
  auto scene = load_scene(a.stack);
  std::string why;
  if (o.depth && !scene->depth_supported(&why)) throw lfc::Error(a.stack.stack + ": " + why);
  o.content = content_window(*scene, a.whole_box, a.stack.quiet);
  // Every camera count and aperture checked before the first (long) build; the view's eye
  // is moved between cameras on U, which changes nothing the check looks at.
  for (std::uint32_t n : a.cameras) {
    lfc::LightFieldSpec spec;
    spec.parameterization = o.parameterization;
    spec.camera_count = n;
    spec.viewport_width = o.width;
    spec.viewport_height = o.height;
    spec.default_view = o.view;
    const lfc::LightField geometry = lfc::build_light_field(scene->volume().grid(), spec);
    ServableViews servable(geometry);
    for (double ap : a.apertures) {
      lfc::ViewParams v = o.view;
      v.aperture = ap;
      char where[64];
      std::snprintf(where, sizeof where, "%u cameras, aperture %g", n, ap);
      servable.check(v, where);
    }
    servable.print_warnings();
  }
  std::printf("%-8s %-11s %-6s %-9s %-10s %-8s", "cameras", "image", "pages", "stored", "spacing",
              "eye/sp");
  for (double ap : a.apertures) std::printf(" ssim@a=%-4g", ap);
  for (double ap : a.apertures) std::printf(" object@a=%-4g", ap);
  if (o.depth) {
    for (double ap : a.apertures) std::printf(" depth@a=%-4g", ap);
    for (double ap : a.apertures) std::printf(" dobject@a=%-4g", ap);
  }
  std::printf(" preview2 pobject2 build_s%s\n", o.depth ? " depth_s depth_MB" : "");
  InterruptGuard interrupt;
  const auto points = lfc::scene::ssim_curve(scene, o, [&](const lfc::scene::CurvePoint& p) {
    char spacing[32];
    std::snprintf(spacing, sizeof spacing, "%.2f%s",
                  p.mean_spacing_deg > 0 ? p.mean_spacing_deg : p.mean_spacing,
                  p.mean_spacing_deg > 0 ? "deg" : "");
    char image[32];
    std::snprintf(image, sizeof image, "%ux%u", p.typical_width, p.typical_height);
    std::printf("%-8u %-11s %-6" PRIu64 " %-9" PRIu64 " %-10s %-8.3f", p.cameras, image, p.pages,
                p.stored_pages, spacing, p.eye_to_nearest);
    for (double s : p.ssim) std::printf(" %-11.4f", s);
    for (double s : p.object_ssim) std::printf(" %-13.4f", s);
    for (double s : p.depth_ssim) std::printf(" %-12.4f", s);
    for (double s : p.depth_object_ssim) std::printf(" %-14.4f", s);
    std::printf(" %-8.4f %-8.4f %.1f", p.preview_ssim, p.preview_object_ssim, p.build_seconds);
    if (!p.depth_ssim.empty())
      std::printf(" %.2f %.2f  pages tested focal/box/layers %zu/%zu/%zu", p.depth_seconds,
                  p.depth_bytes / 1e6, p.pages_tested_focal, p.pages_tested_box,
                  p.pages_tested_layers);
    std::printf("\n");
    if (!p.slab_ssim.empty()) {
      std::printf("%-8s %u slabs: stored %" PRIu64 ", build %.1f s; frame", "", o.slabs,
                  p.slab_stored_pages, p.slab_build_seconds);
      for (std::size_t i = 0; i < p.slab_ssim.size(); ++i)
        std::printf(" %.4f@a=%g", p.slab_ssim[i], a.apertures[i]);
      std::printf("; object");
      for (std::size_t i = 0; i < p.slab_object_ssim.size(); ++i)
        std::printf(" %.4f@a=%g", p.slab_object_ssim[i], a.apertures[i]);
      std::printf("\n");
    }
    std::fflush(stdout);
    if (g_interrupted) throw lfc::Cancelled();
  });
  const char* par = a.parameterization.c_str();
  if (!a.images.empty()) {
    const std::string dir = a.images + "/";
    lfc::io::write_png(dir + "reference_" + par + ".png",
                       lfc::scene::over_background(points.front().reference, 0, 0, 0));
    for (const auto& p : points)
      for (std::size_t i = 0; i < p.frames.size(); ++i) {
        char name[128];
        std::snprintf(name, sizeof name, "lf_%s_n%u_a%g.png", par, p.cameras, a.apertures[i]);
        lfc::io::write_png(dir + name, lfc::scene::over_background(p.frames[i], 0, 0, 0));
        if (i < p.depth_frames.size()) {
          std::snprintf(name, sizeof name, "lf_depth_%s_n%u_a%g.png", par, p.cameras,
                        a.apertures[i]);
          lfc::io::write_png(dir + name, lfc::scene::over_background(p.depth_frames[i], 0, 0, 0));
        }
        if (i < p.slab_frames.size()) {
          std::snprintf(name, sizeof name, "lf_slabs_%s_n%u_a%g.png", par, p.cameras,
                        a.apertures[i]);
          lfc::io::write_png(dir + name, lfc::scene::over_background(p.slab_frames[i], 0, 0, 0));
        }
      }
  }
  if (!a.csv.empty()) {
    lfc::io::CsvTable t({"parameterization",
                         "cameras",
                         "aperture",
                         "ssim",
                         "ssim_object",
                         "object_share",
                         "image_w",
                         "image_h",
                         "page_size",
                         "pages",
                         "stored_pages",
                         "mean_spacing",
                         "mean_spacing_deg",
                         "eye_to_nearest_spacings",
                         "azimuth",
                         "elevation",
                         "distance",
                         "build_seconds",
                         "render_seconds",
                         "depth_ssim",
                         "depth_ssim_object",
                         "depth_render_seconds",
                         "depth_seconds",
                         "depth_bytes",
                         "preview2_ssim",
                         "preview2_ssim_object",
                         "slabs",
                         "slab_ssim",
                         "slab_ssim_object",
                         "slab_stored_pages",
                         "slab_build_seconds"});
    for (const auto& p : points)
      for (std::size_t i = 0; i < p.ssim.size(); ++i)
        t.row()
            .add(a.parameterization)
            .add(std::uint64_t(p.cameras))
            .add(a.apertures[i])
            .add(p.ssim[i])
            .add(p.object_ssim[i])
            .add(p.object_share[i])
            .add(std::uint64_t(p.typical_width))
            .add(std::uint64_t(p.typical_height))
            .add(std::uint64_t(p.page_size))
            .add(p.pages)
            .add(p.stored_pages)
            .add(p.mean_spacing)
            .add(p.mean_spacing_deg)
            .add(p.eye_to_nearest)
            .add(p.view.azimuth_deg)
            .add(p.view.elevation_deg)
            .add(p.view.distance)
            .add(p.build_seconds)
            .add(p.render_seconds[i])
            .add(i < p.depth_ssim.size() ? p.depth_ssim[i] : 0.0)
            .add(i < p.depth_ssim.size() ? p.depth_object_ssim[i] : 0.0)
            .add(i < p.depth_ssim.size() ? p.depth_render_seconds[i] : 0.0)
            .add(p.depth_seconds)
            .add(p.depth_bytes)
            .add(p.preview_ssim)
            .add(p.preview_object_ssim)
            .add(std::uint64_t(p.slab_ssim.empty() ? 0 : a.slabs))
            .add(i < p.slab_ssim.size() ? p.slab_ssim[i] : 0.0)
            .add(i < p.slab_ssim.size() ? p.slab_object_ssim[i] : 0.0)
            .add(p.slab_stored_pages)
            .add(p.slab_build_seconds);
    t.write(a.csv);
    std::printf("wrote %s\n", a.csv.c_str());
  }
  if (!a.chart.empty()) {
    lfc::io::Chart c;
    c.title = std::string("SSIM vs camera count (") + par + ", " + a.size + ")";
    c.x_label = "cameras";
    c.log_x = true;
    c.y_label = "SSIM vs VTK full resolution (lines: frame, points: object)";
    for (std::size_t i = 0; i < a.apertures.size(); ++i) {
      lfc::io::ChartSeries s;
      char name[64];
      std::snprintf(name, sizeof name, "aperture %g", a.apertures[i]);
      s.name = name;
      s.style = lfc::io::SeriesStyle::LineAndPoints;
      lfc::io::ChartSeries obj;
      obj.name = s.name + ", object";
      obj.style = lfc::io::SeriesStyle::Points;
      obj.color = lfc::io::chart_color(int(i));
      s.color = obj.color;
      for (const auto& p : points) {
        s.x.push_back(double(p.cameras));
        s.y.push_back(p.ssim[i]);
        obj.x.push_back(s.x.back());
        obj.y.push_back(p.object_ssim[i]);
      }
      c.series.push_back(std::move(s));
      c.series.push_back(std::move(obj));
      if (points.front().depth_ssim.empty()) continue;
      lfc::io::ChartSeries ds;
      ds.name = std::string(name) + ", depth-aware";
      ds.style = lfc::io::SeriesStyle::LineAndPoints;
      ds.color = lfc::io::chart_color(int(a.apertures.size() + i));
      for (const auto& p : points) {
        ds.x.push_back(double(p.cameras));
        ds.y.push_back(p.depth_ssim[i]);
      }
      c.series.push_back(std::move(ds));
    }
    lfc::io::write_chart_svg(a.chart, c);
    std::printf("wrote %s\n", a.chart.c_str());
  }
}

}  // namespace

void add_curve(CLI::App& lf_cmd) {
  auto a = std::make_shared<CurveArgs>();
  a->view.azimuth_deg = 35.0;
  a->view.elevation_deg = 40.0;
  auto* cmd = lf_cmd.add_subcommand(
      "curve",
      "SSIM of a view between cameras against the VTK rendering, for several camera counts");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--cameras,-n", a->cameras, "camera counts, e.g. 12,48,192,768")
      ->delimiter(',')
      ->check(CLI::Range(3u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--parameterization", a->parameterization, "spherical or two-plane")
      ->check(CLI::IsMember({"spherical", "two-plane"}))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH")
      ->check(size_validator(11))
      ->capture_default_str();
  add_view_options(cmd, a->view);
  cmd->add_option("--apertures", a->apertures, "apertures in mean camera spacings, e.g. 0,1,3")
      ->delimiter(',')
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster for pages and reference: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field renderer threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--csv", a->csv, "CSV of every point")->check(out_file_validator("FILE.csv"));
  cmd->add_option("--chart", a->chart, "SVG chart of the curve (.svg)")
      ->check(out_file_validator("FILE.svg"));
  cmd->add_option("--images", a->images, "folder for the reference and light-field PNGs");
  add_depth_options(cmd, a->depth,
                    "also render depth layers and each aperture with depth-aware sampling "
                    "(the same pages), beside the focal plane");
  add_whole_box_flag(cmd, a->whole_box);
  cmd->add_option("--slabs", a->slabs,
                  "with --depth: also every camera as N depth slabs (a multi-plane image, up to "
                  "N times the pages), composited front to back")
      ->check(CLI::Range(2u, lfc::kMaxDepthSlabs));
  cmd->add_option("--zoom", a->zoom,
                  "frames zoomed Z times into the view, the light field built for the unzoomed "
                  "view (texels magnified Z times)")
      ->check(CLI::Range(1.0, 64.0))
      ->capture_default_str();
  cmd->add_option("--focus", a->view.focus,
                  "focal plane offset from the centre towards the eye, bounding radii")
      ->check(CLI::Range(-10.0, 10.0))
      ->capture_default_str();
  cmd->callback([a] { run_curve(*a); });
}

}  // namespace lfcvr::lightfield_cmd
