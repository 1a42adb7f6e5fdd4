// Subcommands of the `lfcvr` command line. Each add_*_command registers one subcommand
// (its options and its callback) on the top-level CLI11 app; callbacks throw lfc::Error
// on failure and main() turns that into a message and a non-zero exit code.
#pragma once

namespace CLI {
class App;
}

namespace lfcvr {

void add_version_command(CLI::App& app);

}  // namespace lfcvr
