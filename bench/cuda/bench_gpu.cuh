// `lfcvr bench gpu`: timings of the CUDA backend on the device it runs on, each next to the
// ceiling it is bounded by, measured in the same run (the floor first). Rows:
// copy ceilings (device-to-device, pinned host-to-device), page uploads through the device
// page cache against plain cudaMemcpyAsync of the same bytes, light-field render at
// 1280 x 720 for three apertures (all pages resident and partly resident) with its bytes
// per frame and the fraction of the memory-traffic floor, the strategy step, SSIM and the
// compositor. Everything is timed with events, warmed up, repeated, median reported.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace lfc::bench {

struct GpuBenchOptions {
  int width = 1280;
  int height = 720;
  int repeats = 0;     ///< timed repetitions per row (median reported); 0: each row's default
  bool quick = false;  ///< smaller buffers and fewer repeats (smoke test)
  /// Page sides P for the upload rows: P * P * 4 bytes, 64 KB .. 1 MB by default.
  std::vector<std::uint32_t> page_sides{128, 256, 512};
  /// Cameras of the synthetic light field of the render rows.
  std::uint32_t cameras = 1024;
  /// Page counts of the strategy-step rows.
  std::vector<std::uint32_t> strategy_pages{10000, 100000, 1000000};
  /// Groups to run after the copy ceilings (empty: all): upload, render, strategy, ssim,
  /// compositor.
  std::vector<std::string> groups;
};

/// One measured quantity.
struct GpuBenchRow {
  std::string group;  ///< "copy", "upload", "render", "strategy", "ssim", "compositor"
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string note;  ///< the ceiling or floor it is compared with, ratios, sizes
};

struct GpuBenchReport {
  std::string device;
  std::vector<GpuBenchRow> rows;
  /// Measured ceilings, GB/s (0 until measured).
  double d2d_gbps = 0.0;        ///< device-to-device copy, bytes read + bytes written per second
  double h2d_gbps = 0.0;        ///< one large pinned host-to-device copy
  double host_copy_gbps = 0.0;  ///< host memcpy, pageable -> pinned, 8 threads

  void add(const std::string& group, const std::string& name, double value, const std::string& unit,
           const std::string& note = "");
  /// Aligned text table.
  void print(std::FILE* out) const;
  /// The rows as JSON (for docs/benchmarks.md and scripts).
  std::string to_json() const;
};

/// Runs every benchmark group; throws lfc::Error without a usable device.
GpuBenchReport run_gpu_bench(const GpuBenchOptions& options);

// The groups, each appending to `report` (run_gpu_bench calls them in this order).
void bench_copy_ceilings(const GpuBenchOptions& options, GpuBenchReport& report);
void bench_page_uploads(const GpuBenchOptions& options, GpuBenchReport& report);
void bench_lf_render(const GpuBenchOptions& options, GpuBenchReport& report);
void bench_strategy_step(const GpuBenchOptions& options, GpuBenchReport& report);
/// Part of the strategy group: the probability step with CPU against GPU page testing.
void bench_strategy_gpu_page_test(const GpuBenchOptions& options, GpuBenchReport& report);
void bench_ssim(const GpuBenchOptions& options, GpuBenchReport& report);
void bench_compositor(const GpuBenchOptions& options, GpuBenchReport& report);

}  // namespace lfc::bench
