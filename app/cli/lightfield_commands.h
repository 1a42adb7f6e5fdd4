// The subcommands of `lfcvr lightfield`, one cmd_vtk_lightfield_*.cpp each; the parent
// command (cmd_vtk_lightfield.cpp) adds them.
#pragma once

namespace CLI {
class App;
}

namespace lfcvr::lightfield_cmd {

void add_build(CLI::App& lf_cmd);
void add_info(CLI::App& lf_cmd);
void add_render(CLI::App& lf_cmd);
void add_curve(CLI::App& lf_cmd);
void add_fit(CLI::App& lf_cmd);

}  // namespace lfcvr::lightfield_cmd
