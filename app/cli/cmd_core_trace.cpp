// `lfcvr trace generate` writes a seeded navigation trace (vtklfc/core/trace/
// trace_generate.h lists the kinds); `lfcvr trace show` summarises a trace file.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/core/trace/trace_json.h"

namespace lfcvr {

namespace {

struct GenerateArgs {
  lfc::TraceSpec spec;
  std::vector<double> focus_range{-0.5, 0.5};
  std::vector<double> aperture_range{0.0, 3.0};
  std::string out;
};

void run_generate(GenerateArgs& args) {
  args.spec.focus_min = args.focus_range[0];
  args.spec.focus_max = args.focus_range[1];
  args.spec.aperture_min = args.aperture_range[0];
  args.spec.aperture_max = args.aperture_range[1];
  const lfc::Trace trace = lfc::generate_trace(args.spec);
  lfc::write_trace(args.out, trace);
  std::printf("%s: %zu frames of '%s' at %g frames/s\n", args.out.c_str(), trace.frames.size(),
              trace.name.c_str(), trace.frame_rate);
}

void add_generate(CLI::App& trace_cmd) {
  auto args = std::make_shared<GenerateArgs>();
  lfc::TraceSpec& s = args->spec;
  auto* cmd = trace_cmd.add_subcommand("generate", "Write a seeded navigation trace (JSON)");
  cmd->add_option("--kind", s.kind, "Trace kind")
      ->check(CLI::IsMember(lfc::trace_kinds()))
      ->capture_default_str();
  cmd->add_option("--frames", s.frames, "Number of frames")
      ->check(CLI::Range(2, 1000000))
      ->capture_default_str();
  cmd->add_option("--fps", s.fps, "Frames per second")
      ->check(CLI::Range(1e-3, 1000.0))
      ->capture_default_str();
  cmd->add_option("--seed", s.seed, "Seed of the random choices")->capture_default_str();
  cmd->add_option("--azimuth", s.start.azimuth_deg, "Start azimuth, degrees")
      ->capture_default_str();
  cmd->add_option("--elevation", s.start.elevation_deg, "Start elevation, degrees")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--distance", s.start.distance, "Start distance, bounding radii")
      ->check(CLI::Range(1e-3, 1e3))
      ->capture_default_str();
  cmd->add_option("--fov", s.start.fov_deg, "Vertical field of view, degrees (0, 180)")
      ->check(CLI::Range(1e-3, 179.999))
      ->capture_default_str();
  cmd->add_option("--focus", s.start.focus, "Start focus, bounding radii")->capture_default_str();
  cmd->add_option("--aperture", s.start.aperture, "Aperture, mean camera spacings")
      ->check(CLI::Range(0.0, 1e3))
      ->capture_default_str();
  cmd->add_option("--speed", s.speed, "Azimuth rate, degrees/s (peak rate where it varies)")
      ->check(CLI::Range(-1e4, 1e4))
      ->capture_default_str();
  cmd->add_option("--elevation-speed", s.elevation_speed, "orbit: elevation rate, degrees/s")
      ->check(CLI::Range(-1e4, 1e4))
      ->capture_default_str();
  cmd->add_option("--zigzag-period", s.zigzag_period, "zigzag: seconds per back-and-forth")
      ->check(CLI::Range(1e-3, 1e4))
      ->capture_default_str();
  cmd->add_option("--dwell", s.dwell, "jumps: mean rest between jumps, seconds")
      ->check(CLI::Range(1e-3, 1e4))
      ->capture_default_str();
  cmd->add_option("--jump-min", s.jump_min, "jumps, session: smallest jump, degrees")
      ->check(CLI::Range(1e-3, 180.0))
      ->capture_default_str();
  cmd->add_option("--zoom-factor", s.zoom_factor, "zoom-in/out: distance ratio (> 1)")
      ->check(CLI::Range(1.000001, 1e3))
      ->capture_default_str();
  cmd->add_option("--focus-range", args->focus_range, "focus-sweep: MIN,MAX (bounding radii)")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  cmd->add_option("--aperture-range", args->aperture_range, "aperture-sweep: MIN,MAX (>= 0)")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Trace file to write (JSON)")->required();
  cmd->callback([args] { run_generate(*args); });
}

void add_show(CLI::App& trace_cmd) {
  auto path = std::make_shared<std::string>();
  auto* cmd = trace_cmd.add_subcommand("show", "Summarise a trace file");
  cmd->add_option("TRACE", *path, "Trace file (JSON)")->required()->check(CLI::ExistingFile);
  cmd->callback([path] {
    const lfc::Trace trace = lfc::read_trace(*path);
    std::printf("%s\n%s", path->c_str(), lfc::describe(trace).c_str());
  });
}

}  // namespace

void add_trace_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("trace", "Navigation traces: generate and show");
  cmd->require_subcommand(1);
  add_generate(*cmd);
  add_show(*cmd);
}
LFCVR_COMMAND(add_trace_command);

}  // namespace lfcvr
