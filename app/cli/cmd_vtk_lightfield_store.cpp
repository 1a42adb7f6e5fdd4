// `lfcvr lightfield info|render`: a store's shape, and a view of it rendered on the CPU (ray
// sampling) with an optional partial residency, the source-colour map and the
// missing-contribution map. No display needed.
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
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/view.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfcvr::lightfield_cmd {

namespace {

using namespace vtkcli;

struct InfoArgs {
  std::string lf;
};

std::uint64_t file_bytes(const std::string& dir, const char* name) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(std::filesystem::path(dir) / name, ec);
  return ec ? 0 : std::uint64_t(n);
}

void run_info(const InfoArgs& a) {
  const auto t0 = Clock::now();
  const lfc::io::StoredLightField d = lfc::io::read_light_field_store(a.lf);
  std::printf("store %s: format version %d, read and verified in %.2f s\n", a.lf.c_str(),
              lfc::io::kLightFieldStoreVersion, since(t0));
  const lfc::Box& b = d.light_field.bounds();
  std::printf("volume bounds (%g, %g, %g) - (%g, %g, %g)\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y,
              b.hi.z);
  print_shape(d.light_field, d.pages.stored_count(), d.pages.empty_count(), d.pages.missing_count(),
              d.fallback.bytes(), "units");
  std::printf("files: pages.bin %s, fallback.bin %s, manifest.json %s; fallback %s\n",
              mib(double(file_bytes(a.lf, "pages.bin"))).c_str(),
              mib(double(file_bytes(a.lf, "fallback.bin"))).c_str(),
              mib(double(file_bytes(a.lf, "manifest.json"))).c_str(),
              d.fallback.complete() ? "complete" : "INCOMPLETE");
  std::printf("transfer function: %s (hash %s)\n", d.metadata.transfer_function_id.c_str(),
              d.metadata.transfer_function_hash.c_str());
}

// ------------------------------------------------------------------ render

struct RenderArgs {
  std::string lf;
  lfc::ViewParams view;
  std::string size = "1280x720";
  std::string resident = "all";
  std::uint32_t seed = 1;
  std::string background = "0,0,0";
  std::string out, sources_map, missing_map;
  int threads = 0;
  int repeat = 1;
};

void run_render(const RenderArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  double fraction = 1.0;
  parse_resident(a.resident, fraction);
  glm::vec3 bg;
  parse_rgb(a.background, bg);
  const auto t_read = Clock::now();
  const lfc::io::StoredLightField d = lfc::io::read_light_field_store(a.lf);
  const double read_s = since(t_read);
  const lfc::LightField& lf = d.light_field;
  ServableViews servable(lf);
  servable.check(a.view, "the view from " + a.lf);
  servable.print_warnings();
  if (!d.fallback.complete())
    std::fprintf(stderr, "lfcvr: warning: %s: the fallback light field is incomplete\n",
                 a.lf.c_str());
  const std::vector<std::int32_t> table = lfc::scene::resident_subset(d.pages, fraction, a.seed);
  const lfc::PageTableView view{table.data(), d.pages.slot_data().data(), lf.page_size()};
  lfc::CpuRenderOptions cpu;
  cpu.threads = a.threads;
  lfc::LightFieldFrame frame;
  std::vector<double> times;
  for (int i = 0; i < a.repeat; ++i) {
    const auto t0 = Clock::now();
    lfc::render_view_cpu(lf, a.view, w, h, view, d.fallback.view(), frame, 16, cpu);
    times.push_back(since(t0));
  }
  lfc::io::write_png(a.out, lfc::scene::over_background(frame.colour, bg.x, bg.y, bg.z));
  if (!a.sources_map.empty()) lfc::io::write_png(a.sources_map, lfc::scene::sources_map(frame));
  if (!a.missing_map.empty()) lfc::io::write_png(a.missing_map, lfc::scene::missing_map(frame));

  std::uint64_t resident = 0;
  for (std::int32_t e : table) resident += e >= 0;
  std::printf("store %s read in %.2f s: %u cameras, %" PRIu64
              " of %u stored pages resident (%s, seed %u)\n",
              a.lf.c_str(), read_s, lf.camera_count(), resident, d.pages.stored_count(),
              a.resident.c_str(), a.seed);
  std::printf(
      "view: azimuth %g, elevation %g, distance %g, fov %g, focus %g, aperture %g spacings "
      "(r = %.4g)\n",
      a.view.azimuth_deg, a.view.elevation_deg, a.view.distance, a.view.fov_deg, a.view.focus,
      a.view.aperture, lf.aperture_radius(a.view.aperture));
  if (d.fallback.depth().empty())
    std::printf("sampling: the focal plane (the store has no depth layers)\n");
  else
    std::printf("sampling: depth-aware (depth layers at 1/%u resolution)\n",
                d.fallback.depth().factor());
  std::printf("rendered %d x %d on the CPU in %.3f s", w, h, times[0]);
  if (times.size() > 1) std::printf(" (median of %zu: %.3f s)", times.size(), median(times));
  std::printf("; missing ray contribution %.2f %%\n", 100.0 * frame.missing_fraction());
  std::printf("wrote %s", a.out.c_str());
  if (!a.sources_map.empty())
    std::printf(", %s (grey full light field, blue fallback)", a.sources_map.c_str());
  if (!a.missing_map.empty()) std::printf(", %s (white = all rays missing)", a.missing_map.c_str());
  std::printf("\n");
}

}  // namespace

void add_info(CLI::App& lf_cmd) {
  auto a = std::make_shared<InfoArgs>();
  auto* cmd =
      lf_cmd.add_subcommand("info", "Print the shape of a light-field store (read and verified)");
  cmd->add_option("--lf", a->lf, "light-field store folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->callback([a] { run_info(*a); });
}

void add_render(CLI::App& lf_cmd) {
  auto a = std::make_shared<RenderArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "render", "Render a view from a light-field store on the CPU (no display needed)");
  cmd->add_option("--lf", a->lf, "light-field store folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  add_view_options(cmd, a->view);
  cmd->add_option("--distance", a->view.distance, "view: eye to centre, bounding radii")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--aperture", a->view.aperture,
                  "aperture radius in mean camera spacings (0: nearest camera; full is 3)")
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--focus", a->view.focus,
                  "focal plane offset from the centre towards the eye, bounding radii (below "
                  "the distance; between -1 and 1 it cuts the volume)")
      ->check(CLI::Range(-1000.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "image size WxH")
      ->check(size_validator())
      ->capture_default_str();
  cmd->add_option("--resident", a->resident,
                  "non-empty full-resolution pages resident: all, none or a random FRACTION of "
                  "them (EMPTY pages need no slot and always count as resident)")
      ->check(CLI::Validator(
          [](std::string& s) {
            double f;
            return parse_resident(s, f);
          },
          "all|none|FRACTION"))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the random residency")->capture_default_str();
  cmd->add_option("--background", a->background, "background R,G,B (0..1 or 0..255)")
      ->check(CLI::Validator(
          [](std::string& s) {
            glm::vec3 c;
            return parse_rgb(s, c);
          },
          "R,G,B"))
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "output PNG")->required()->check(png_validator());
  cmd->add_option("--sources-map", a->sources_map,
                  "PNG of where each pixel came from: grey full light field, blue fallback")
      ->check(png_validator());
  cmd->add_option("--missing-map", a->missing_map,
                  "PNG of the per-pixel missing ray contribution (white = 100 %)")
      ->check(png_validator());
  cmd->add_option("--threads", a->threads, "CPU threads (0: all)")->check(CLI::Range(0, 1024));
  cmd->add_option("--repeat", a->repeat, "render N times, report the median")
      ->check(CLI::Range(1, 1000));
  cmd->callback([a] { run_render(*a); });
}

}  // namespace lfcvr::lightfield_cmd
