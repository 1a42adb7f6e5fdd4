// `lfcvr info STACK`: what a z-stack holds (shape, type, value range, calibration,
// channels/frames, container details), read through lfc_io's z-stack reader. The value
// range streams slice by slice, so it needs one slice of memory, not the volume.
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfcvr {

namespace {

struct InfoArgs {
  std::string path;
  std::int64_t channel = 0, time = 0;
  std::string sample = "0";
  bool no_range = false;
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

template <typename T>
void range_of(const void* p, std::size_t n, double& lo, double& hi) {
  const T* v = static_cast<const T*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = double(v[i]);
    if (x < lo) lo = x;
    if (x > hi) hi = x;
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
  std::printf("spacing:      %.6g x %.6g x %.6g %s\n", in.spacing.x, in.spacing.y, in.spacing.z,
              in.unit.c_str());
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
  std::vector<std::uint8_t> slice(reader.slice_bytes());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const std::size_t n = std::size_t(in.grid.nx) * std::size_t(in.grid.ny);
  const bool show_progress = in.grid.nz >= 64;
  double last_print = -1.0;
  for (std::int64_t z = 0; z < in.grid.nz; ++z) {
    reader.read_slice(z, slice.data());
    switch (in.type) {
      case lfc::VoxelType::UInt8:
        range_of<std::uint8_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::Int8:
        range_of<std::int8_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::UInt16:
        range_of<std::uint16_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::Int16:
        range_of<std::int16_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::UInt32:
        range_of<std::uint32_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::Int32:
        range_of<std::int32_t>(slice.data(), n, lo, hi);
        break;
      case lfc::VoxelType::Float32:
        range_of<float>(slice.data(), n, lo, hi);
        break;
    }
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (show_progress && (now - last_print > 0.25 || z + 1 == in.grid.nz)) {
      last_print = now;
      std::fprintf(stderr, "\rinfo: reading slice %" PRId64 "/%" PRId64, z + 1, in.grid.nz);
    }
  }
  if (show_progress) std::fprintf(stderr, "\n");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (lo > hi)
    std::printf("value range:  all NaN\n");
  else
    std::printf("value range:  %.10g .. %.10g (read in %.2f s)\n", lo, hi, secs);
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
  cmd->callback([args] { run_info(*args); });
}
LFCVR_COMMAND(add_info_command);

}  // namespace lfcvr
