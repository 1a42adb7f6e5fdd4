// (internal) StackReader's state, shared by zstack_reader.cpp (decoding, the public API)
// and zstack_reader_probe.cpp (what a file or folder holds: flavour, planes, calibration).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_metadata.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/io/zstack_tiff.h"

namespace lfc::io {

namespace detail {

// A bound on the main IFD chain walked per file: more than any real stack, and small
// enough that a hostile chain is answered in well under a second.
constexpr std::int64_t kMaxPages = std::int64_t(1) << 22;

inline std::uint64_t checked_mul(std::uint64_t a, std::uint64_t b, const std::string& path,
                                 const char* what) {
  std::uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) throw Error(path + ": " + what + " overflows");
  return r;
}

struct PlaneRef {
  std::int64_t file = 0;  // index into Impl::sources
  std::int64_t page = 0;  // IFD index in that file
  bool contiguous = false;
  std::uint64_t offset = 0;  // ImageJ contiguous layout
};

}  // namespace detail

using detail::PageFormat;
using detail::PlaneRef;
using detail::SampleSelect;
using detail::TiffFile;

// Per-thread decoding state: a libtiff handle is never shared between threads.
struct SliceDecoder {
  std::unique_ptr<TiffFile> file;
  std::int64_t open_index = -1;
  std::vector<std::uint8_t> scratch, page;
  std::vector<double> acc;
};

struct StackReader::Impl {
  ReadOptions opt;
  std::uint64_t limit = 0;
  StackInfo info;
  PageFormat format;  // of the first plane: every plane must match it
  std::string format_source;
  std::vector<PlaneRef> planes;  // full-resolution z -> where it is stored
  SampleSelect sel;

  // The files planes point into (PlaneRef::file), and for each the handle that walked its
  // page chain at probe time (null for single-page folder slices): decoders open their own
  // handles and take the chain from it.
  std::vector<std::string> sources;
  std::vector<std::unique_ptr<TiffFile>> chains;
  SliceDecoder main;  // read_slice's
  // libtiff warnings that do not change decoding, with how many pages or slices gave them.
  std::vector<std::pair<std::string, std::int64_t>> warnings;

  std::uint64_t max_alloc() const { return std::min<std::uint64_t>(limit, std::uint64_t(1) << 30); }

  void probe(const std::string& path);
  void probe_file(const std::string& path);
  void probe_folder(const std::string& path);
  void check_folder_slice(const std::string& path, bool first);
  void finish_probe();
  void select_imagej(TiffFile& f, const detail::ImageJMeta& ij);
  void select_ome(TiffFile& f, const detail::OmeMeta& ome);
  std::int64_t add_set_file(const std::string& from, const std::string& name,
                            const std::string& uuid);
  void select_plain(TiffFile& f);
  void check_channel_time();
  void check_pages(TiffFile& f, std::int64_t source);
  void keep_warnings(const std::string& where, const std::vector<std::string>& w);
  void calibrate_uncalibrated_or_override();

  int thread_count() const;
  std::uint64_t working_bytes() const;
  TiffFile& open_file(SliceDecoder& d, std::int64_t index);
  void decode_plane(SliceDecoder& d, std::int64_t z, void* dst);
  void read_slice(SliceDecoder& d, std::int64_t z, void* dst);
  void parallel_slices(const std::function<void(SliceDecoder&, int, std::int64_t)>& body);
};

}  // namespace lfc::io
