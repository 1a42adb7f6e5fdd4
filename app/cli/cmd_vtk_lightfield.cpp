// `lfcvr lightfield build|info|render|curve|fit`: light fields of a z-stack.
//   build   renders every page and the fallback light field through VTK and writes a
//           light-field store (vtklfc/io/lightfield_store.h) atomically; under mpirun the
//           cameras are split over the ranks (vtklfc/distributed, docs/distributed.md);
//   info    prints a store's shape;
//   render  renders a view from a store on the CPU (ray sampling), with an optional
//           partial residency, the source-colour map and the missing-contribution map;
//   curve   SSIM of a view between cameras against the full-resolution VTK rendering,
//           for several camera counts, focal plane and depth layers (docs/lightfield.md);
//   fit     the camera and slab count that reach a target SSIM between cameras (doubling).
// `lfcvr bench lightfield` (cmd_vtk_bench_lightfield.cpp) times builds and frames.
// build, curve and fit need an X display (VTK renders through X here); render and info
// do not.
#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/lightfield_commands.h"

namespace lfcvr {

void add_lightfield_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "lightfield", "Light fields: build (through VTK), info, render (CPU), curve, fit");
  cmd->require_subcommand(1);
  lightfield_cmd::add_build(*cmd);
  lightfield_cmd::add_info(*cmd);
  lightfield_cmd::add_render(*cmd);
  lightfield_cmd::add_curve(*cmd);
  lightfield_cmd::add_fit(*cmd);
}
LFCVR_COMMAND(add_lightfield_command);

}  // namespace lfcvr
