// `lfcvr sample --out FILE.tif`: writes the synthetic microscope-like stack of
// vtklfc/io/zstack_sample.h (uint16, ImageJ metadata, micron spacing), slice by slice with
// progress on stderr. The same seed gives the same file whatever the thread count.
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/interrupt.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_sample.h"

namespace lfcvr {

namespace {

struct SampleArgs {
  std::string out;
  std::string size = "256x256x48";
  std::uint64_t seed = 1;
  std::string spacing = "0.1,0.1,0.4";
  unsigned threads = 0;
  bool quiet = false;
};

// "XxYxZ" (also "X,Y,Z") as three positive integers; empty string on success.
std::string parse_size(const std::string& s, std::int64_t out[3]) {
  std::string t = s;
  for (char& c : t)
    if (c == 'x' || c == 'X' || c == ',') c = ' ';
  long long v[3];
  char tail = 0;
  if (std::sscanf(t.c_str(), "%lld %lld %lld %c", &v[0], &v[1], &v[2], &tail) != 3)
    return "expected a size XxYxZ such as 256x256x48, got '" + s + "'";
  for (int i = 0; i < 3; ++i) {
    if (v[i] <= 0 || v[i] > 1000000)
      return "size components must be between 1 and 1000000, got '" + s + "'";
    out[i] = v[i];
  }
  if (out[0] > 65535 || out[1] > 65535) return "x and y must be at most 65535";
  return {};
}

std::string parse_spacing(const std::string& s, double out[3]) {
  std::string t = s;
  for (char& c : t)
    if (c == ',') c = ' ';
  char tail = 0;
  if (std::sscanf(t.c_str(), "%lf %lf %lf %c", &out[0], &out[1], &out[2], &tail) != 3)
    return "expected spacing X,Y,Z in micron such as 0.1,0.1,0.4, got '" + s + "'";
  for (int i = 0; i < 3; ++i)
    if (!(out[i] > 0.0) || !(out[i] < 1e6))
      return "spacing components must be positive and under 1e6 micron, got '" + s + "'";
  return {};
}

void run_sample(const SampleArgs& a) {
  lfc::io::SampleOptions opt;
  std::int64_t size[3];
  double sp[3];
  parse_size(a.size, size);
  parse_spacing(a.spacing, sp);
  opt.nx = size[0];
  opt.ny = size[1];
  opt.nz = size[2];
  opt.spacing = glm::dvec3(sp[0], sp[1], sp[2]);
  opt.seed = a.seed;
  opt.threads = a.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const double gib = double(opt.nx) * double(opt.ny) * double(opt.nz) * 2.0 / 1073741824.0;
  if (!a.quiet)
    std::fprintf(stderr,
                 "sample: %" PRId64 " x %" PRId64 " x %" PRId64 " uint16 (%.2f GiB), seed %" PRIu64
                 ", spacing %g x %g x %g micron\n",
                 opt.nx, opt.ny, opt.nz, gib, opt.seed, sp[0], sp[1], sp[2]);
  double last_print = -1.0;
  InterruptGuard interrupt;  // Ctrl-C: cancelled, no temporary file left
  lfc::io::write_sample_stack(a.out, opt, [&](std::int64_t done, std::int64_t total) {
    if (g_interrupted) {
      if (!a.quiet && last_print >= 0.0) std::fprintf(stderr, "\n");  // end the progress line
      return false;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!a.quiet && (s - last_print > 0.25 || done == total)) {
      last_print = s;
      if (done == 0)
        std::fprintf(stderr, "\rsample: placing the cells (%.1f s)", s);
      else
        std::fprintf(stderr, "\rsample: slice %" PRId64 "/%" PRId64 " (%.1f s)   ", done, total, s);
      if (done == total) std::fprintf(stderr, "\n");
    }
    return true;
  });
  if (!a.quiet) std::fprintf(stderr, "sample: wrote %s\n", a.out.c_str());
}

}  // namespace

void add_sample_command(CLI::App& app) {
  auto args = std::make_shared<SampleArgs>();
  auto* cmd = app.add_subcommand("sample",
                                 "Write a synthetic microscope-like uint16 z-stack (ImageJ TIFF)");
  cmd->add_option("--out,-o", args->out, "output TIFF file")->required();
  cmd->add_option("--size", args->size, "voxels XxYxZ (default 256x256x48)")
      ->check(CLI::Validator(
          [](std::string& s) {
            std::int64_t v[3];
            return parse_size(s, v);
          },
          "XxYxZ"));
  cmd->add_option("--seed", args->seed, "random seed (same seed, same stack)");
  cmd->add_option("--spacing", args->spacing, "voxel spacing X,Y,Z in micron (default 0.1,0.1,0.4)")
      ->check(CLI::Validator(
          [](std::string& s) {
            double v[3];
            return parse_spacing(s, v);
          },
          "X,Y,Z"));
  cmd->add_option("--threads", args->threads,
                  "worker threads (default: all; the output does not depend on it)")
      ->check(CLI::Range(0u, 1024u));
  cmd->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  cmd->callback([args] { run_sample(*args); });
}
LFCVR_COMMAND(add_sample_command);

}  // namespace lfcvr
