// Runs a program as a child process and reports what a user would see: exit status,
// stdout, stderr, wall time and peak resident memory (from wait4's rusage).
#pragma once

#include <string>
#include <vector>

namespace lfc::test {

struct ChildResult {
  int exit_code = -1;      ///< exit status, or 128 + signal when killed by a signal
  std::string out;         ///< everything written to stdout
  std::string err;         ///< everything written to stderr
  double seconds = 0.0;    ///< wall time
  long max_rss_kib = 0;    ///< peak resident set size
  bool timed_out = false;  ///< killed after the time limit
};

/// Runs argv[0] with argv; kills it after `time_limit_s`.
ChildResult run_child(const std::vector<std::string>& argv, double time_limit_s = 60.0);

}  // namespace lfc::test
