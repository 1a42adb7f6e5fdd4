// `lfcvr lightfield fit`: the camera and slab count that reach a target SSIM between cameras
// (doubling; vtklfc/vtk/lightfield_fit.h). Needs an X display.
#include <cinttypes>
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/cli/depth_option.h"
#include "app/cli/lightfield_commands.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/view.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/vtk/lightfield_fit.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfcvr::lightfield_cmd {

namespace {

using namespace vtkcli;

struct FitArgs {
  StackArgs stack;
  double target = 0.98;
  bool object = false;
  std::uint32_t first = 64, max = 4096;
  int views = 6;
  std::string size = "320x320";
  double aperture = 1.5;
  std::string mapper = "cpu";
  int threads = 0;
  DepthArgs depth;
  bool no_depth = false;
  bool whole_box = false;
  std::uint32_t slabs = 1;
  std::uint32_t max_slabs = lfc::kMaxDepthSlabs;
  std::string csv;
};

void run_fit(FitArgs& a) {
  lfc::scene::FitOptions o;
  o.target_ssim = a.target;
  o.object = a.object;
  o.first_cameras = a.first;
  o.max_cameras = a.max;
  o.views = a.views;
  parse_size(a.size, o.spec.viewport_width, o.spec.viewport_height);
  o.spec.default_view.distance = 3.0;
  o.spec.slabs = a.slabs;
  o.aperture = a.aperture;
  o.mapper = lfc::scene::parse_mapper(a.mapper);
  o.threads = a.threads;
  o.depth = !a.no_depth;
  o.max_slabs = o.depth ? a.max_slabs : a.slabs;  // the focal plane has no slabs to fit
  o.depth_options = a.depth.options(a.threads);
  auto scene = load_scene(a.stack);
  std::string why;
  if (o.depth && !scene->depth_supported(&why)) throw lfc::Error(a.stack.stack + ": " + why);
  o.spec.content = content_window(*scene, a.whole_box, a.stack.quiet);
  const std::string slabs = o.max_slabs > a.slabs
                                ? ", " + std::to_string(a.slabs) + " to " +
                                      std::to_string(o.max_slabs) +
                                      " depth slabs (smallest predicted size first)"
                            : a.slabs > 1 ? ", " + std::to_string(a.slabs) + " depth slabs"
                                          : "";
  std::printf(
      "fit: mean %s SSIM >= %.4f over %d views between cameras, aperture %g, %s%s, "
      "%u to %u cameras\n",
      a.object ? "object" : "frame", a.target, a.views, a.aperture,
      o.depth ? "depth-aware" : "focal plane", slabs.c_str(), a.first, a.max);
  std::printf("%-8s %-6s %-9s %-9s %-9s %-9s %-8s %-9s %-10s %-9s %s\n", "cameras", "slabs", "ssim",
              "min", "object", "min_obj", "pages", "stored", "stored_MB", "depth_MB", "build_s");
  InterruptGuard interrupt;
  const auto steps = lfc::scene::fit_light_field(scene, o, [&](const lfc::scene::FitStep& s) {
    if (s.skipped) {
      std::printf("%-8u %-6u skipped: predicted SSIM %.4f, short of the target\n", s.cameras,
                  s.slabs, s.predicted_ssim);
      std::fflush(stdout);
      return;
    }
    std::printf("%-8u %-6u %-9.4f %-9.4f %-9.4f %-9.4f %-8" PRIu64 " %-9" PRIu64
                " %-10.2f %-9.2f %.1f%s\n",
                s.cameras, s.slabs, s.mean_ssim, s.min_ssim, s.mean_object, s.min_object, s.pages,
                s.stored_pages, s.stored_bytes / 1e6, s.depth_bytes / 1e6, s.build_seconds,
                s.reached ? "  <- target reached" : "");
    std::fflush(stdout);
    if (g_interrupted) throw lfc::Cancelled();
  });
  const auto& last = lfc::scene::chosen_step(steps);
  std::printf(
      "fit: %s at %u cameras, %u slab%s (mean SSIM %.4f, object %.4f; %.2f MB of "
      "pages)\n",
      last.reached ? "target reached" : "the caps came first; the best tried", last.cameras,
      last.slabs, last.slabs == 1 ? "" : "s", last.mean_ssim, last.mean_object,
      last.stored_bytes / 1e6);
  if (!last.reached && o.depth && o.max_slabs < 8)
    // What lets a thick translucent stack reach a target that cameras alone do not
    // (docs/lightfield.md "Depth slabs in the product").
    std::printf(
        "fit: to go higher, a larger cap (--max-cameras) or, for a thick translucent "
        "stack, more depth slabs (--max-slabs %u): one depth per texel registers one of "
        "the layers a ray crosses\n",
        o.max_slabs < 4 ? 4u : 8u);
  if (!a.csv.empty()) {
    lfc::io::CsvTable t({"cameras", "slabs", "mean_ssim", "min_ssim", "mean_object_ssim",
                         "min_object_ssim", "pages", "stored_pages", "stored_bytes", "depth_bytes",
                         "build_seconds", "reached", "chosen", "skipped", "predicted_ssim"});
    for (const auto& s : steps)
      t.row()
          .add(std::uint64_t(s.cameras))
          .add(std::uint64_t(s.slabs))
          .add(s.mean_ssim)
          .add(s.min_ssim)
          .add(s.mean_object)
          .add(s.min_object)
          .add(s.pages)
          .add(s.stored_pages)
          .add(s.stored_bytes)
          .add(s.depth_bytes)
          .add(s.build_seconds)
          .add(std::uint64_t(s.reached))
          .add(std::uint64_t(s.chosen))
          .add(std::uint64_t(s.skipped))
          .add(s.predicted_ssim);
    t.write(a.csv);
    std::printf("wrote %s\n", a.csv.c_str());
  }
}

}  // namespace

void add_fit(CLI::App& lf_cmd) {
  auto a = std::make_shared<FitArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "fit",
      "The camera and slab count a stack needs: doubles the cameras and the depth slabs "
      "until views between cameras reach a target SSIM against the VTK rendering (or "
      "the caps)");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--target-ssim", a->target, "mean SSIM to reach (0 to 1)")
      ->check(CLI::Range(0.5, 0.99999))
      ->capture_default_str();
  cmd->add_flag("--object", a->object, "the target is on the object SSIM, not the frame's");
  cmd->add_option("--first", a->first, "first camera count")
      ->check(CLI::Range(12u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--max-cameras", a->max, "the size cap")
      ->check(CLI::Range(12u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--views", a->views, "views between cameras scored per step")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH")
      ->check(size_validator(11))
      ->capture_default_str();
  cmd->add_option("--aperture", a->aperture, "aperture in mean camera spacings")
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster for pages and references")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU threads (0: all)")->check(CLI::Range(0, 1024));
  add_depth_options(cmd, a->depth);  // depth-aware unless --no-depth: no --depth flag
  auto* slabs =
      add_slabs_option(cmd, a->slabs, "depth slabs per camera of the first step (1 to 8)");
  auto* max_slabs = add_max_slabs_option(
      cmd, a->max_slabs,
      "the most depth slabs a step may have: the slab count doubles from --slabs as the camera "
      "count does, the smallest light field that reaches the target chosen (default 8; --slabs "
      "alone: that many throughout)");
  cmd->add_flag("--no-depth", a->no_depth, "fit the focal-plane light field instead");
  add_whole_box_flag(cmd, a->whole_box);
  cmd->add_option("--csv", a->csv, "CSV of every step")->check(out_file_validator("FILE.csv"));
  cmd->callback([a, slabs, max_slabs] {
    if (a->max < a->first) throw lfc::Error("--max-cameras is below --first");
    if (slabs->count() && !max_slabs->count()) a->max_slabs = a->slabs;
    if (a->max_slabs < a->slabs) throw lfc::Error("--max-slabs is below --slabs");
    run_fit(*a);
  });
}

}  // namespace lfcvr::lightfield_cmd
