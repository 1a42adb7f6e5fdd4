// Microscope z-stack reader on libtiff: one multi-page TIFF (classic or BigTIFF, either
// byte order, striped or tiled, any codec libtiff decodes, chunky or planar, plain, ImageJ
// hyperstack, OME-TIFF or a multi-file OME-TIFF set) or a folder of single-slice TIFFs,
// read as one scalar lfc::Volume for a chosen channel, time point and sample. Slices are
// decoded in parallel straight into the preallocated volume (peak memory about the volume
// plus a slice per thread); nothing is allocated that the file's own bytes could not fill
// (strip and tile byte counts, the file size and the codec's worst-case ratio bound every
// declared size), under a memory limit; progress is reported and reading can be cancelled.
// Every failure is an lfc::Error whose one-line message starts with the file name.
// libtiff's messages are captured per handle, never printed: an error is folded into the
// message, a warning that changes what is decoded (an ignored strip-offset array, data
// discarded while decoding) is an error, every other warning becomes a note.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/core/volume.h"

namespace lfc::io {

/// How one scalar is taken from pages with several samples per pixel (RGB, RGBA, ...).
enum class SampleChoice : std::uint8_t {
  Index,      ///< sample ReadOptions::sample (default 0: the first, e.g. red)
  Luminance,  ///< 0.299 R + 0.587 G + 0.114 B of samples 0..2 (needs 3 or more samples)
};

/// How a reduced load (step > 1) turns k voxels into one.
enum class Reduction : std::uint8_t {
  Subsample,  ///< every k-th voxel (the first of each block)
  Average,    ///< mean of each k x k (x/y) and k (z) block, partial blocks at the edges
};

/// Progress: `done` of `total` output slices; return false to cancel (lfc::Cancelled).
using ProgressFn = std::function<bool(std::int64_t done, std::int64_t total)>;

struct ReadOptions {
  std::int64_t channel = 0;  ///< channel (ImageJ channels, OME SizeC)
  std::int64_t time = 0;     ///< time point / frame
  SampleChoice sample_choice = SampleChoice::Index;
  std::int64_t sample = 0;   ///< sample index for SampleChoice::Index
  std::int64_t step_xy = 1;  ///< reduced load: keep every step_xy-th voxel in x and y
  std::int64_t step_z = 1;   ///< reduced load: keep every step_z-th slice
  Reduction reduction = Reduction::Subsample;
  /// Bytes the reader may allocate (volume + working buffers); 0 = default_memory_limit().
  std::uint64_t memory_limit = 0;
  /// Optional; called after each output slice. With several threads it is called from
  /// the decoding threads, one call at a time, `done` increasing.
  ProgressFn progress;
  /// Voxel spacing in micron replacing the metadata's (--spacing X,Y,Z).
  std::optional<glm::dvec3> spacing;
  /// Folder stacks: leave out members that are not readable slices of the stack (each
  /// named in StackInfo::notes and skipped) instead of refusing the folder.
  bool skip_bad_slices = false;
  /// Threads decoding slices (read_all, for_each_slice); 0 = one per core, at most 8.
  int threads = 0;
};

/// Parses "X,Y,Z" (three positive numbers, micron) for ReadOptions::spacing. Throws
/// lfc::Error("--spacing: ...") when the text is not that.
glm::dvec3 parse_spacing(const std::string& text);

/// 80 % of MemAvailable from /proc/meminfo (4 GiB if it cannot be read).
std::uint64_t default_memory_limit();

enum class Flavour : std::uint8_t { Plain, ImageJ, OME };
const char* to_string(Flavour flavour);

/// What a stack holds, from its metadata (no voxels are read).
struct StackInfo {
  std::string path;                ///< as given
  bool is_folder = false;          ///< a folder of single-slice TIFFs
  /// Folder: the slice files in reading order. Multi-file OME-TIFF: every file of the set
  /// holding a plane that is read (this file first).
  std::vector<std::string> files;
  std::vector<std::string> skipped;  ///< folder members left out (skip_bad_slices)

  // Shape of the whole stack, before channel/time/sample selection and reduction.
  std::int64_t nx = 0, ny = 0, nz = 0;
  std::int64_t channels = 1, frames = 1;
  std::int64_t samples_per_pixel = 1;
  std::int64_t pages = 0;  ///< image pages (IFDs) in the main chain (folder: files)
  bool chain_complete = true;  ///< the main chain ended normally (no loop, no bad pointer)

  // Samples as stored, and the voxel type read_stack produces from them.
  int bits_per_sample = 0;
  std::string sample_format;  ///< "unsigned", "signed", "float"
  VoxelType type = VoxelType::UInt8;

  // Calibration: world units per voxel (converted to micron where the unit is known).
  glm::dvec3 spacing{1.0, 1.0, 1.0};
  std::string unit = "pixel";
  /// False when neither the file nor the caller gave a spacing: 1 unit per voxel, as Fiji.
  bool calibrated = false;

  // Container.
  Flavour flavour = Flavour::Plain;
  bool bigtiff = false;
  bool big_endian = false;
  std::string compression;  ///< "none", "LZW", "deflate", ...
  std::string photometric;  ///< "min-is-black", "RGB", "palette", ...
  bool tiled = false;
  std::int64_t tile_width = 0, tile_height = 0;  ///< when tiled
  std::int64_t rows_per_strip = 0;               ///< when striped
  bool planar_separate = false;                  ///< PlanarConfiguration = separate
  bool imagej_contiguous = false;  ///< ImageJ >4 GB layout: planes stored after one IFD
  std::string dimension_order;     ///< OME DimensionOrder, e.g. "XYZCT"

  // What read_stack returns with the options given to probe_stack.
  VolumeGrid grid;        ///< after reduction (spacing scaled by the steps)
  std::string selection;  ///< e.g. "channel 0, time 0, sample 0 of 3 (RGB)"

  std::vector<std::string> notes;  ///< things worth telling the user (ignored tags, ...)
};

/// Reads the metadata of a stack file or folder. Throws lfc::Error ("<path>: <what>").
StackInfo probe_stack(const std::string& path, const ReadOptions& options = {});

/// Reads one channel / time point / sample of a stack as a volume, slice by slice; `info`,
/// when given, receives what probe_stack would say (its notes included) without probing
/// again. Throws lfc::Error (bad input, over the memory limit) or lfc::Cancelled.
VolumePtr read_stack(const std::string& path, const ReadOptions& options = {},
                     StackInfo* info = nullptr);

/// Streaming access for callers that want slices without holding the volume (statistics,
/// conversion). read_stack is this plus one allocation.
class StackReader {
 public:
  /// Probes `path`; throws as probe_stack.
  StackReader(const std::string& path, const ReadOptions& options = {});
  ~StackReader();
  StackReader(const StackReader&) = delete;
  StackReader& operator=(const StackReader&) = delete;

  const StackInfo& info() const;
  /// Shape and spacing of the output (info().grid).
  const VolumeGrid& grid() const { return info().grid; }
  VoxelType type() const { return info().type; }
  std::size_t slice_bytes() const;

  /// Decodes output slice z (0 <= z < grid().nz) into dst (slice_bytes() bytes).
  /// Slices are fastest read in increasing z.
  void read_slice(std::int64_t z, void* dst);
  /// Allocates the volume (checked against the memory limit) and reads every slice,
  /// decoding in parallel straight into it, calling the progress callback after each one.
  VolumePtr read_all();
  /// Decodes every output slice in parallel and calls fn(z, slice, worker) for each, from
  /// worker `worker` (0 <= worker < threads()); calls of one worker come in increasing z,
  /// calls of different workers concurrently. `slice` is valid during the call only.
  void for_each_slice(const std::function<void(std::int64_t z, const void* slice, int worker)>& fn);
  /// Threads for_each_slice and read_all use (ReadOptions::threads, the slice count and
  /// the memory limit decide).
  int threads() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lfc::io
