// `lfcvr view [STACK] [options]`: runs the Qt viewer, lfcvr-view, which is built beside
// this program when Qt is (the command line itself links no Qt, so it also runs on
// machines without Qt or a display). Every argument after `view` is passed on unchanged.
#include <cerrno>
#include <climits>
#include <cstring>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "vtklfc/core/error.h"

namespace lfcvr {

namespace {

std::string viewer_path() {
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return "lfcvr-view";
  std::string dir(self, std::size_t(n));
  dir = dir.substr(0, dir.find_last_of('/') + 1);
  return dir + "lfcvr-view";
}

void run_viewer(const std::vector<std::string>& args) {
  const std::string exe = viewer_path();
  if (access(exe.c_str(), X_OK) != 0)
    throw lfc::Error("this lfcvr was built without the viewer (" + exe +
                     " is missing): build with Qt (qtbase5-dev, libvtk9-qt-dev, "
                     "-DLFC_WITH_QT=ON), or use the headless `lfcvr session`");
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(exe.c_str(), argv.data());
  throw lfc::Error(exe + ": cannot start the viewer: " + std::strerror(errno));
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "view", "The viewer (Qt): open a stack and rotate around it; `lfcvr view --help` for its options");
  cmd->prefix_command();  // every argument goes to lfcvr-view as it is
  cmd->set_help_flag();   // --help too
  cmd->callback([cmd] { run_viewer(cmd->remaining()); });
}
LFCVR_COMMAND(add_view_command);

}  // namespace lfcvr
