// Running the built `lfcvr` from a command-line test (LFCVR_BINARY, set by the test's
// CMakeLists) through the shell, so arguments are written as on a command line and an
// environment prefix (e.g. "env -u DISPLAY") can be given. Header-only.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace lfc::testing {

struct RunResult {
  int status = -1;     ///< exit code; 128 + signal when killed by one
  std::string output;  ///< stdout and stderr together
};

/// `env lfcvr args 2>&1`, its exit status and output.
inline RunResult run_lfcvr(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + " " + LFCVR_BINARY + " " + args + " 2>&1";
  RunResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  return r;
}

inline bool contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

}  // namespace lfc::testing
