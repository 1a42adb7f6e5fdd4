// lfcvr: light-field-cached volume rendering of microscope z-stacks, command line.
#include <cstdio>
#include <exception>
#include <new>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "vtklfc/core/error.h"

namespace lfcvr {

std::vector<CommandAdder>& command_registry() {
  static std::vector<CommandAdder> adders;
  return adders;
}

CLI::App* bench_group(CLI::App& app) {
  for (CLI::App* s : app.get_subcommands([](CLI::App* a) { return a->get_name() == "bench"; }))
    return s;
  CLI::App* b = app.add_subcommand("bench", "Benchmarks");
  b->require_subcommand(1);
  return b;
}

namespace {
void add_version_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "Print the version and the built components");
  cmd->callback([] {
    std::printf("lfcvr 0.1.0 (io:%s vtk:%s cuda:%s mpi:%s)\n",
#ifdef LFC_HAVE_IO
                "yes",
#else
                "no",
#endif
#ifdef LFC_HAVE_VTK
                "yes",
#else
                "no",
#endif
#ifdef LFC_HAVE_CUDA
                "yes",
#else
                "no",
#endif
#ifdef LFC_HAVE_MPI
                "yes"
#else
                "no"
#endif
    );
  });
}
}  // namespace
LFCVR_COMMAND(add_version_command);

}  // namespace lfcvr

int main(int argc, char** argv) {
  CLI::App app{"lfcvr: light-field-cached volume rendering of microscope z-stacks"};
  app.require_subcommand(1);
  for (auto adder : lfcvr::command_registry()) adder(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const lfc::Cancelled&) {
    std::fprintf(stderr, "lfcvr: cancelled\n");
    return 130;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "lfcvr: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfcvr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
