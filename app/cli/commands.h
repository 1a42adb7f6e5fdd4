// Subcommands of the `lfcvr` command line. Each subcommand lives in its own cmd_*.cpp and
// registers itself with LFCVR_COMMAND, so adding one needs no edit elsewhere. Callbacks
// throw lfc::Error on failure; main() prints it and exits non-zero.
#pragma once

#include <functional>
#include <vector>

namespace CLI {
class App;
}

namespace lfcvr {

using CommandAdder = void (*)(CLI::App& app);

/// All registered subcommand adders, in registration order.
std::vector<CommandAdder>& command_registry();

/// The `bench` group that several areas' benchmark subcommands (strategies, gpu,
/// pipeline) add to: created by whichever registers first.
CLI::App* bench_group(CLI::App& app);

struct CommandRegistrar {
  explicit CommandRegistrar(CommandAdder adder) { command_registry().push_back(adder); }
};

}  // namespace lfcvr

/// In a cmd_*.cpp: LFCVR_COMMAND(add_info_command) with
/// `void add_info_command(CLI::App& app)` defined above it.
#define LFCVR_COMMAND(fn) static ::lfcvr::CommandRegistrar lfcvr_registrar_##fn(&fn)
