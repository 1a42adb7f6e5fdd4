// `lfcvr info STACK`: what a z-stack holds (shape, type, value range, calibration,
// channels/frames, container details), read through lfc_io's z-stack reader. The value
// range streams slices decoded in parallel (a slice of memory per thread, not the volume),
// so it takes about as long as reading the stack.
#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/spacing_option.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfcvr {

namespace {

struct InfoArgs {
  std::string path;
  std::int64_t channel = 0, time = 0;
  std::string sample = "0";
  bool no_range = false;
  bool skip_bad_slices = false;
  std::string spacing;
  double memory_gib = 0.0;
};

std::string bytes_text(double b) {
  char buf[64];
  if (b >= 1073741824.0)
    std::snprintf(buf, sizeof buf, "%.2f GiB", b / 1073741824.0);
  else if (b >= 1048576.0)
    std::snprintf(buf, sizeof buf, "%.2f MiB", b / 1048576.0);
  else if (b >= 1024.0)
    std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024.0);
  else
    std::snprintf(buf, sizeof buf, "%.0f bytes", b);
  return buf;
}

// Minimum and maximum in the voxel type, over lanes the compiler keeps in vector
// registers; NaN never wins a comparison, so it is ignored.
template <typename T>
void range_of(const void* p, std::size_t n, double& lo, double& hi) {
  constexpr std::size_t kLanes = 32 / sizeof(T) > 0 ? 32 / sizeof(T) : 1;
  const T* v = static_cast<const T*>(p);
  const T first_lo = std::numeric_limits<T>::has_infinity ? std::numeric_limits<T>::infinity()
                                                          : std::numeric_limits<T>::max();
  const T first_hi = std::numeric_limits<T>::has_infinity ? -std::numeric_limits<T>::infinity()
                                                          : std::numeric_limits<T>::lowest();
  T l[kLanes], h[kLanes];
  for (std::size_t k = 0; k < kLanes; ++k) {
    l[k] = first_lo;
    h[k] = first_hi;
  }
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) {
      l[k] = v[i + k] < l[k] ? v[i + k] : l[k];
      h[k] = v[i + k] > h[k] ? v[i + k] : h[k];
    }
  for (; i < n; ++i) {
    l[0] = v[i] < l[0] ? v[i] : l[0];
    h[0] = v[i] > h[0] ? v[i] : h[0];
  }
  for (std::size_t k = 0; k < kLanes; ++k) {
    if (h[k] >= l[k]) {  // this lane saw a value
      lo = std::min(lo, double(l[k]));
      hi = std::max(hi, double(h[k]));
    }
  }
}

void range_of(lfc::VoxelType type, const void* p, std::size_t n, double& lo, double& hi) {
  switch (type) {
    case lfc::VoxelType::UInt8:
      return range_of<std::uint8_t>(p, n, lo, hi);
    case lfc::VoxelType::Int8:
      return range_of<std::int8_t>(p, n, lo, hi);
    case lfc::VoxelType::UInt16:
      return range_of<std::uint16_t>(p, n, lo, hi);
    case lfc::VoxelType::Int16:
      return range_of<std::int16_t>(p, n, lo, hi);
    case lfc::VoxelType::UInt32:
      return range_of<std::uint32_t>(p, n, lo, hi);
    case lfc::VoxelType::Int32:
      return range_of<std::int32_t>(p, n, lo, hi);
    case lfc::VoxelType::Float32:
      return range_of<float>(p, n, lo, hi);
  }
}

void run_info(const InfoArgs& a) {
  lfc::io::ReadOptions opt;
  opt.channel = a.channel;
  opt.time = a.time;
  if (a.sample == "luminance") {
    opt.sample_choice = lfc::io::SampleChoice::Luminance;
  } else {
    opt.sample = std::stoll(a.sample);
  }
  if (a.memory_gib > 0) opt.memory_limit = std::uint64_t(a.memory_gib * 1073741824.0);
  apply_spacing(a.spacing, opt);
  opt.skip_bad_slices = a.skip_bad_slices;
  lfc::io::StackReader reader(a.path, opt);
  const lfc::io::StackInfo& in = reader.info();

  std::string flavour = lfc::io::to_string(in.flavour);
  if (in.flavour == lfc::io::Flavour::ImageJ && (in.channels > 1 || in.frames > 1))
    flavour += " hyperstack";
  if (in.imagej_contiguous) flavour += " (contiguous planes after one IFD)";
  std::printf("file:         %s%s\n", in.path.c_str(), in.is_folder ? " (folder of slices)" : "");
  if (in.is_folder)
    std::printf("slices:       %zu files, %s ... %s\n", in.files.size(), in.files.front().c_str(),
                in.files.back().c_str());
  std::printf("format:       %s, %s, %s\n", flavour.c_str(),
              in.bigtiff ? "BigTIFF" : "classic TIFF",
              in.big_endian ? "big-endian" : "little-endian");
  std::printf("shape:        %" PRId64 " x %" PRId64 " x %" PRId64 " (x, y, z)\n", in.nx, in.ny,
              in.nz);
  std::printf("channels:     %" PRId64 "\nframes:       %" PRId64 "\n", in.channels, in.frames);
  std::printf("samples:      %" PRId64 " per pixel (%s)\n", in.samples_per_pixel,
              in.photometric.c_str());
  std::printf("pages:        %" PRId64 "%s\n", in.pages,
              in.dimension_order.empty() ? "" : (", order " + in.dimension_order).c_str());
  std::printf("type:         %s (stored as %d-bit %s)\n", lfc::to_string(in.type),
              in.bits_per_sample, in.sample_format.c_str());
  std::printf("spacing:      %.6g x %.6g x %.6g %s%s\n", in.spacing.x, in.spacing.y, in.spacing.z,
              in.unit.c_str(), in.calibrated ? "" : " (uncalibrated)");
  const lfc::Box box = in.grid.bounds();
  std::printf("extent:       %.6g x %.6g x %.6g %s\n", box.size().x + in.grid.spacing.x,
              box.size().y + in.grid.spacing.y, box.size().z + in.grid.spacing.z, in.unit.c_str());
  std::printf("compression:  %s\n", in.compression.c_str());
  if (in.tiled)
    std::printf("layout:       tiled %" PRId64 " x %" PRId64 ", %s\n", in.tile_width,
                in.tile_height, in.planar_separate ? "planar (separate)" : "chunky (contiguous)");
  else
    std::printf("layout:       striped, %" PRId64 " rows per strip, %s\n", in.rows_per_strip,
                in.planar_separate ? "planar (separate)" : "chunky (contiguous)");
  const double vbytes = double(in.grid.nx) * double(in.grid.ny) * double(in.grid.nz) *
                        double(lfc::voxel_bytes(in.type));
  std::printf("reading:      %s -> %" PRId64 " x %" PRId64 " x %" PRId64 ", %s\n",
              in.selection.c_str(), in.grid.nx, in.grid.ny, in.grid.nz, bytes_text(vbytes).c_str());
  for (const auto& n : in.notes) std::printf("note:         %s\n", n.c_str());
  std::fflush(stdout);

  if (a.no_range) return;
  const auto t0 = std::chrono::steady_clock::now();
  const int workers = reader.threads();
  std::vector<double> lo(std::size_t(workers), std::numeric_limits<double>::infinity());
  std::vector<double> hi(std::size_t(workers), -std::numeric_limits<double>::infinity());
  const std::size_t n = std::size_t(in.grid.nx) * std::size_t(in.grid.ny);
  const bool show_progress = in.grid.nz >= 64;
  double last_print = -1.0;
  std::mutex print_mutex;
  std::int64_t done = 0;
  reader.for_each_slice([&](std::int64_t, const void* slice, int w) {
    range_of(in.type, slice, n, lo[std::size_t(w)], hi[std::size_t(w)]);
    if (!show_progress) return;
    std::lock_guard<std::mutex> lock(print_mutex);
    ++done;
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (now - last_print > 0.25 || done == in.grid.nz) {
      last_print = now;
      std::fprintf(stderr, "\rinfo: reading slice %" PRId64 "/%" PRId64, done, in.grid.nz);
    }
  });
  if (show_progress) std::fprintf(stderr, "\n");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double vlo = *std::min_element(lo.begin(), lo.end());
  const double vhi = *std::max_element(hi.begin(), hi.end());
  if (vlo > vhi)
    std::printf("value range:  all NaN\n");
  else
    std::printf("value range:  %.10g .. %.10g (read in %.2f s, %d threads)\n", vlo, vhi, secs,
                workers);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "Describe a TIFF z-stack (file or folder of slices)");
  cmd->add_option("STACK", args->path, "multi-page TIFF, or a folder of single-slice TIFFs")
      ->required();
  cmd->add_option("--channel,-c", args->channel, "channel whose value range is shown")
      ->check(CLI::Range(std::int64_t(0), std::int64_t(1) << 40));
  cmd->add_option("--time,-t", args->time, "time point (frame)")
      ->check(CLI::Range(std::int64_t(0), std::int64_t(1) << 40));
  cmd->add_option("--sample", args->sample,
                  "sample of multi-sample (RGB) pixels: an index or 'luminance'")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == "luminance") return {};
            if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
              return "expected a sample index (0, 1, ...) or 'luminance', got '" + s + "'";
            return {};
          },
          "INDEX|luminance"));
  cmd->add_option("--memory-limit", args->memory_gib,
                  "memory limit in GiB (default: 80% of available)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-range", args->no_range, "skip reading the voxels for the value range");
  add_spacing_option(cmd, args->spacing);
  cmd->add_flag("--skip-bad-slices", args->skip_bad_slices,
                "folder stacks: leave out unreadable slices (each is named) instead of failing");
  cmd->callback([args] { run_info(*args); });
}
LFCVR_COMMAND(add_info_command);

}  // namespace lfcvr
