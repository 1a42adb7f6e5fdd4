// `lfcvr bench gpu`: benchmarks of the CUDA backend (bench/cuda/bench_gpu.cuh) with the ceilings
// they are bounded by, measured in the same run. Needs a CUDA device; builds without VTK.
#include <string>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "bench/cuda/bench_gpu.cuh"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"

namespace lfcvr {

void add_bench_gpu_command(CLI::App& app) {
  struct Args {
    lfc::bench::GpuBenchOptions options;
    std::string json;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = bench_group(app)->add_subcommand(
      "gpu", "CUDA backend: LF render, page uploads, strategy step, SSIM, with their ceilings");
  cmd->add_option("--width", args->options.width, "Frame width")->check(CLI::Range(16, 16384));
  cmd->add_option("--height", args->options.height, "Frame height")->check(CLI::Range(16, 16384));
  cmd->add_option("--repeats", args->options.repeats, "Timed repetitions per row (median)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option(
         "--groups", args->options.groups,
         "Only these groups after the copy ceilings: upload render strategy ssim compositor")
      ->delimiter(',')
      ->check(CLI::IsMember({"upload", "render", "strategy", "ssim", "compositor"}));
  cmd->add_flag("--quick", args->options.quick, "Small buffers, few repeats (smoke test)");
  cmd->add_option("--json", args->json, "Also write the rows as JSON to this file");
  cmd->callback([args] {
    const lfc::bench::GpuBenchReport report = lfc::bench::run_gpu_bench(args->options);
    report.print(stdout);
    if (!args->json.empty()) lfc::write_text_file(args->json, report.to_json());
  });
}
LFCVR_COMMAND(add_bench_gpu_command);

}  // namespace lfcvr
