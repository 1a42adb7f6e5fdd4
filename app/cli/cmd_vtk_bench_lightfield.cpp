// `lfcvr bench lightfield`: build, light-field render and VTK render times side by side in
// one run (until stop 18 `lfcvr lightfield bench`). Needs an X display; built with the
// benchmarks (LFC_BUILD_BENCHMARKS).
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/depth_option.h"
#include "app/cli/commands.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/view.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/page_renderer.h"

namespace lfcvr {

namespace {

using namespace vtkcli;

struct BenchArgs {
  StackArgs stack;
  std::uint32_t cameras = 256;
  std::string parameterization = "spherical";
  std::string size = "1280x720";
  std::vector<std::string> build_mappers{"gpu", "cpu"};
  lfc::ViewParams view;
  std::vector<double> apertures{0.0, 1.5, 3.0};
  int repeat = 3;
  int single_pages = 64;
  int threads = 0;
  std::string images;
};

void run_bench(BenchArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  auto scene = load_scene(a.stack);
  lfc::LightFieldSpec spec;
  spec.parameterization = lfc::parse_parameterization(a.parameterization);
  spec.camera_count = a.cameras;
  spec.viewport_width = w;
  spec.viewport_height = h;
  const lfc::LightField geometry = lfc::build_light_field(scene->volume().grid(), spec);
  {
    ServableViews servable(geometry);
    for (double ap : a.apertures) {
      lfc::ViewParams v = a.view;
      v.aperture = ap;
      char where[32];
      std::snprintf(where, sizeof where, "aperture %g", ap);
      servable.check(v, where);
    }
    servable.print_warnings();
  }
  std::printf("light field: %u cameras, %u pages of %u x %u, texel %.4g (viewport %s)\n",
              geometry.camera_count(), geometry.layout().page_count(), geometry.page_size(),
              geometry.page_size(), geometry.texel_size(), a.size.c_str());
  InterruptGuard interrupt;
  auto cancel = [](lfc::scene::BuildStage, const lfc::scene::PageRenderProgress&) {
    return !g_interrupted;
  };

  // 1. Builds, one per mapper; the last one's texels are used below.
  lfc::scene::RenderedLightField built;
  for (const std::string& m : a.build_mappers) {
    const auto mapper = lfc::scene::parse_mapper(m);
    const auto t0 = Clock::now();
    built = lfc::scene::render_light_field(scene, geometry, mapper, {}, cancel);
    const double total = since(t0);
    if (!built.complete()) throw lfc::Cancelled();
    const auto& pr = built.page_result;
    const auto& fr = built.fallback_result;
    std::printf(
        "build (%s mapper): total %.2f s = fallback %.2f s (%u images, %.2f ms each) + "
        "pages %.2f s (%" PRIu64
        " renders, %.4f s per camera image, %.3f ms per page of "
        "%" PRIu64 ", %" PRIu64 " non-empty)\n",
        m.c_str(), total, fr.seconds, geometry.camera_count(),
        1e3 * fr.seconds / geometry.camera_count(), pr.seconds, pr.renders,
        pr.seconds / geometry.camera_count(), 1e3 * pr.seconds / double(pr.pages), pr.pages,
        pr.stored);
    // Pages one at a time (the idle-time filler's worst case): random non-empty pages of
    // different cameras, each rendered alone.
    if (a.single_pages > 0) {
      std::vector<lfc::PageIndex> stored;
      for (lfc::PageIndex p = 0; p < geometry.layout().page_count(); ++p)
        if (built.pages.state(p) == lfc::PageState::Stored) stored.push_back(p);
      std::mt19937 rng(7);
      std::shuffle(stored.begin(), stored.end(), rng);
      std::vector<lfc::PageIndex> pick;
      for (lfc::PageIndex p : stored) {
        if (int(pick.size()) >= a.single_pages) break;
        const std::uint32_t k = geometry.layout().camera_of(p);
        if (!pick.empty() && geometry.layout().camera_of(pick.back()) == k) continue;
        pick.push_back(p);
      }
      lfc::PageStore scratch(geometry.layout());
      lfc::scene::PageRenderer pr1(scene, geometry, mapper);
      if (!pick.empty()) pr1.render_pages({pick.front()}, scratch);  // warm-up: window, upload
      const auto r = pr1.render_pages(pick, scratch);
      std::printf("  single pages (%s mapper): %" PRIu64
                  " pages rendered alone, %.2f ms per page "
                  "(%.0f pages/s)\n",
                  m.c_str(), r.pages, 1e3 * r.seconds / std::max<double>(1.0, double(r.pages)),
                  double(r.pages) / std::max(1e-9, r.seconds));
    }
  }
  if (a.build_mappers.empty())
    built = lfc::scene::render_light_field(scene, geometry, lfc::scene::MapperKind::Gpu);

  // 2. Light-field frames on the CPU at each aperture, and 3. VTK frames of the same view.
  std::printf("frame %d x %d, view azimuth %g, elevation %g, distance %g, fov %g\n", w, h,
              a.view.azimuth_deg, a.view.elevation_deg, a.view.distance, a.view.fov_deg);
  const lfc::PinholeCamera pin = lfc::make_pinhole(a.view, scene->bounds(), w, h);
  std::vector<std::pair<std::string, lfc::ImageRGBA8>> vtk_frames;
  for (const char* m : {"gpu", "cpu"}) {
    lfc::scene::OffscreenRenderer r(scene, lfc::scene::parse_mapper(m));
    r.render(pin);  // warm-up: volume upload, shader compilation
    std::vector<double> t;
    lfc::ImageRGBA8 img;
    for (int i = 0; i < a.repeat; ++i) {
      img = r.render(pin);
      t.push_back(r.last_render_seconds());
    }
    std::printf("  VTK full resolution (%s mapper): %.3f s (median of %d warm frames)\n", m,
                median(t), a.repeat);
    vtk_frames.emplace_back(m, std::move(img));
  }
  lfc::CpuRenderOptions cpu;
  cpu.threads = a.threads;
  for (double ap : a.apertures) {
    lfc::ViewParams v = a.view;
    v.aperture = ap;
    lfc::LightFieldFrame frame;
    std::vector<double> t;
    for (int i = 0; i < a.repeat; ++i) {
      const auto t0 = Clock::now();
      lfc::render_view_cpu(built.lf, v, w, h, built.pages.table_view(), built.fallback.view(),
                           frame, 16, cpu);
      t.push_back(since(t0));
    }
    std::printf("  light field on the CPU, aperture %g: %.3f s (median of %d)", ap, median(t),
                a.repeat);
    for (const auto& [m, img] : vtk_frames) {
      const lfc::SsimResult s = lfc::ssim(frame.colour, img, glm::vec3(0.f));
      std::printf("; SSIM vs %s %.4f (object %.4f over %.1f %% of the frame)", m.c_str(), s.mean,
                  s.object_mean, 100.0 * double(s.object_pixels) / double(s.interior_pixels));
    }
    std::printf("\n");
    if (!a.images.empty()) {
      char name[128];
      std::snprintf(name, sizeof name, "/bench_lf_a%g.png", ap);
      lfc::io::write_png(a.images + name, lfc::scene::over_background(frame.colour, 0, 0, 0));
    }
  }
  if (!a.images.empty())
    for (const auto& [m, img] : vtk_frames)
      lfc::io::write_png(a.images + "/bench_vtk_" + m + ".png",
                         lfc::scene::over_background(img, 0, 0, 0));
  std::printf("CPU threads: %u hardware\n", std::thread::hardware_concurrency());
}

}  // namespace

void add_bench_lightfield_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  auto* cmd = bench_group(app)->add_subcommand(
      "lightfield",
      "Time a light-field build and CPU light-field frames against VTK frames, in one run");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--cameras,-n", a->cameras, "number of cameras")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--parameterization", a->parameterization, "spherical or two-plane")
      ->check(CLI::IsMember({"spherical", "two-plane"}))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH (resolution choice and frames)")
      ->check(size_validator(11))
      ->capture_default_str();
  cmd->add_option("--build-mappers", a->build_mappers, "mappers to build with, e.g. gpu,cpu")
      ->delimiter(',')
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  add_view_options(cmd, a->view);
  cmd->add_option("--distance", a->view.distance, "view: eye to centre, bounding radii")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--apertures", a->apertures, "apertures in mean camera spacings")
      ->delimiter(',')
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--repeat", a->repeat, "timed frames per measurement")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--single-pages", a->single_pages, "pages rendered one at a time (0: skip)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field renderer threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--images", a->images, "folder for the frames as PNGs")
      ->check(CLI::ExistingDirectory);
  cmd->callback([a] { run_bench(*a); });
}

LFCVR_COMMAND(add_bench_lightfield_command);

}  // namespace lfcvr
