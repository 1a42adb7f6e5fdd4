#include "vtklfc/io/zstack_reader.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>

#include <tiffio.h>

#include "vtklfc/core/error.h"
#include "vtklfc/core/worker_pool.h"
#include "vtklfc/io/zstack_metadata.h"
#include "vtklfc/io/zstack_tiff.h"

namespace lfc::io {

using detail::PageFormat;
using detail::SampleSelect;
using detail::TiffFile;

namespace {

namespace fs = std::filesystem;

// A bound on the main IFD chain walked per file: more than any real stack, and small
// enough that a hostile chain is answered in well under a second.
constexpr std::int64_t kMaxPages = std::int64_t(1) << 22;

std::uint64_t read_meminfo_available() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kb = 0;
  std::string unit;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kb * 1024;
  }
  return 0;
}

std::uint64_t read_cgroup_room() {
  std::ifstream max_in("/sys/fs/cgroup/memory.max"), cur_in("/sys/fs/cgroup/memory.current");
  std::string max_s;
  std::uint64_t cur = 0;
  if (!(max_in >> max_s) || max_s == "max" || !(cur_in >> cur)) return 0;
  char* end = nullptr;
  const unsigned long long max = std::strtoull(max_s.c_str(), &end, 10);
  if (!end || *end) return 0;
  return max > cur ? max - cur : 1;
}

std::uint64_t checked_mul(std::uint64_t a, std::uint64_t b, const std::string& path,
                          const char* what) {
  std::uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) throw Error(path + ": " + what + " overflows");
  return r;
}

std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  return (a + b - 1) / b;
}

std::string fmt_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct PlaneRef {
  std::int64_t file = 0;  // index into Impl::sources
  std::int64_t page = 0;  // IFD index in that file
  bool contiguous = false;
  std::uint64_t offset = 0;  // ImageJ contiguous layout
};

// Spacing and unit in a consistent unit: micron where the unit is a known length.
void set_calibration(StackInfo& info, glm::dvec3 spacing, const std::string& unit_x,
                     const std::string& unit_y, const std::string& unit_z) {
  const auto fx = detail::micron_per_unit(unit_x), fy = detail::micron_per_unit(unit_y),
             fz = detail::micron_per_unit(unit_z);
  if (fx && fy && fz) {
    info.spacing = spacing * glm::dvec3(*fx, *fy, *fz);
    info.unit = "micron";
  } else if (unit_x == unit_y && unit_y == unit_z) {
    info.spacing = spacing;
    info.unit = unit_x.empty() ? "pixel" : unit_x;
  } else {
    info.spacing = glm::dvec3(1.0);
    info.unit = "pixel";
    info.notes.push_back("axis units differ (" + unit_x + ", " + unit_y + ", " + unit_z +
                         ") and cannot be converted: spacing ignored");
  }
  for (int a = 0; a < 3; ++a)
    if (!(info.spacing[a] > 0.0) || !std::isfinite(info.spacing[a])) {
      info.notes.push_back("invalid spacing in the metadata: spacing ignored");
      info.spacing = glm::dvec3(1.0);
      info.unit = "pixel";
      break;
    }
}

double resolution_spacing(TIFF* tif, ttag_t tag) {
  float res = 0.0f;
  if (!TIFFGetField(tif, tag, &res) || !(res > 0.0f) || !std::isfinite(res)) return 1.0;
  return 1.0 / double(res);
}

std::string description_of(TIFF* tif) {
  char* desc = nullptr;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEDESCRIPTION, &desc) || !desc) return {};
  return desc;
}


}  // namespace

std::uint64_t default_memory_limit() {
  std::uint64_t avail = read_meminfo_available();
  const std::uint64_t cg = read_cgroup_room();
  if (cg && (!avail || cg < avail)) avail = cg;
  if (!avail) return std::uint64_t(4) << 30;
  return avail / 5 * 4;
}

const char* to_string(Flavour f) {
  switch (f) {
    case Flavour::Plain:
      return "plain TIFF";
    case Flavour::ImageJ:
      return "ImageJ";
    case Flavour::OME:
      return "OME-TIFF";
  }
  return "?";
}

namespace {

template <typename T>
void subsample(const T* src, std::int64_t nx, std::int64_t ny, std::int64_t step, T* dst) {
  const std::int64_t ox = (nx + step - 1) / step, oy = (ny + step - 1) / step;
  for (std::int64_t y = 0; y < oy; ++y)
    for (std::int64_t x = 0; x < ox; ++x) dst[y * ox + x] = src[(y * step) * nx + x * step];
}

template <typename T>
void accumulate(const T* src, std::int64_t nx, std::int64_t ny, std::int64_t step, double* acc) {
  const std::int64_t ox = (nx + step - 1) / step;
  for (std::int64_t y = 0; y < ny; ++y) {
    double* row = acc + (y / step) * ox;
    const T* s = src + y * nx;
    for (std::int64_t x = 0; x < nx; ++x) row[x / step] += double(s[x]);
  }
}

template <typename T>
void store_average(const double* acc, std::int64_t nx, std::int64_t ny, std::int64_t step,
                   std::int64_t nzb, T* dst) {
  const std::int64_t ox = (nx + step - 1) / step, oy = (ny + step - 1) / step;
  for (std::int64_t y = 0; y < oy; ++y) {
    const std::int64_t by = std::min(step, ny - y * step);
    for (std::int64_t x = 0; x < ox; ++x) {
      const std::int64_t bx = std::min(step, nx - x * step);
      const double v = acc[y * ox + x] / double(bx * by * nzb);
      if constexpr (std::is_floating_point_v<T>)
        dst[y * ox + x] = T(v);
      else
        dst[y * ox + x] = T(std::llround(v));  // the mean lies within T's range
    }
  }
}

template <typename F>
void dispatch(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::UInt8:
      return f(std::uint8_t{});
    case VoxelType::Int8:
      return f(std::int8_t{});
    case VoxelType::UInt16:
      return f(std::uint16_t{});
    case VoxelType::Int16:
      return f(std::int16_t{});
    case VoxelType::UInt32:
      return f(std::uint32_t{});
    case VoxelType::Int32:
      return f(std::int32_t{});
    case VoxelType::Float32:
      return f(float{});
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------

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

void StackReader::Impl::probe(const std::string& path) {
  info.path = path;
  if (opt.step_xy < 1 || opt.step_z < 1)
    throw Error(path + ": reduced-load steps must be at least 1 (got " +
                std::to_string(opt.step_xy) + ", " + std::to_string(opt.step_z) + ")");
  if (opt.channel < 0 || opt.time < 0 || opt.sample < 0)
    throw Error(path + ": channel, time and sample must not be negative");
  if (opt.spacing)
    for (int a = 0; a < 3; ++a)
      if (!((*opt.spacing)[a] > 0.0) || !std::isfinite((*opt.spacing)[a]))
        throw Error(path + ": the spacing given must be three positive numbers");
  limit = opt.memory_limit ? opt.memory_limit : default_memory_limit();
  sel.luminance = opt.sample_choice == SampleChoice::Luminance;
  sel.index = int(std::min<std::int64_t>(opt.sample, 1 << 20));

  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(path + ": cannot open: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    probe_folder(path);
  else
    probe_file(path);
  finish_probe();
}

void StackReader::Impl::keep_warnings(const std::string& where, const std::vector<std::string>& w) {
  for (const std::string& msg : w) {
    if (detail::warning_changes_decoding(msg))
      throw Error(where + ": libtiff: " + msg +
                  " (what would be read is not what the file holds; refused)");
    auto it = std::find_if(warnings.begin(), warnings.end(),
                           [&](const auto& kv) { return kv.first == msg; });
    if (it == warnings.end())
      warnings.emplace_back(msg, 1);
    else
      ++it->second;
  }
}

// Every page a plane is read from: no decode-changing warning, and data in the file for
// its declared size. Pages that are not read only contribute their warnings as notes.
void StackReader::Impl::check_pages(TiffFile& f, std::int64_t source) {
  std::vector<char> used(std::size_t(f.pages()), 0);
  for (const PlaneRef& p : planes)  // ImageJ's contiguous planes are located from page 0
    if (p.file == source && p.page < f.pages()) used[std::size_t(p.contiguous ? 0 : p.page)] = 1;
  for (std::int64_t page = 0; page < f.pages(); ++page) {
    const std::string where = f.path() + ": page " + std::to_string(page);
    if (!used[std::size_t(page)]) {
      for (const std::string& w : f.page_warnings(page))
        if (!detail::warning_changes_decoding(w)) keep_warnings(where, {w});
      continue;
    }
    // The size first: a page declaring gigabytes over a few bytes is told as such.
    detail::check_page_fillable(f, page, format);
    keep_warnings(where, f.page_warnings(page));
  }
}

void StackReader::Impl::probe_file(const std::string& path) {
  sources = {path};
  chains.push_back(std::make_unique<TiffFile>(path, max_alloc()));
  TiffFile& f = *chains[0];
  std::string stop;
  const std::int64_t pages = f.count_pages(kMaxPages, stop);
  // A damaged page would silently shorten the stack: z must not shrink without a word.
  if (!f.damaged_page().empty())
    throw Error(path + ": page " + std::to_string(pages) +
                " is damaged, so it and any pages after it cannot be read (libtiff: " +
                f.damaged_page() + ")");
  if (!stop.empty())
    info.notes.push_back("the page chain ends early after " + std::to_string(pages) +
                         " pages: " + stop);
  info.chain_complete = stop.empty();
  info.pages = pages;
  info.bigtiff = f.bigtiff();
  info.big_endian = f.big_endian();
  format = detail::read_page_format(f, 0);
  format_source = "page 0";

  const std::string desc = description_of(f.tif());
  std::optional<detail::OmeMeta> ome;
  if (desc.find("<OME") != std::string::npos || desc.find(":OME") != std::string::npos) {
    try {
      ome = detail::parse_ome_xml(desc);
    } catch (const Error& e) {
      throw Error(path + ": " + e.what());
    }
  }
  if (ome) {
    select_ome(f, *ome);
  } else if (auto ij = detail::parse_imagej_description(desc)) {
    select_imagej(f, *ij);
  } else {
    select_plain(f);
  }
  for (std::size_t s = 0; s < chains.size(); ++s) check_pages(*chains[s], std::int64_t(s));
}

void StackReader::Impl::select_plain(TiffFile& f) {
  info.flavour = Flavour::Plain;
  std::int64_t skipped = 0;
  planes.push_back({0, 0, false, 0});
  for (std::int64_t p = 1; p < info.pages; ++p) {
    f.go_to_page(p);
    const PageFormat pf = detail::read_page_format(f, p);
    if (pf.subfile_type & FILETYPE_REDUCEDIMAGE) {
      ++skipped;
      continue;
    }
    if (!pf.same_samples(format))
      throw Error(f.path() + ": page " + std::to_string(p) + " is " + pf.describe() +
                  ", page 0 is " + format.describe() + " (pages of a stack must agree)");
    planes.push_back({0, p, false, 0});
  }
  if (skipped)
    info.notes.push_back(std::to_string(skipped) + " reduced-resolution page(s) skipped");
  f.go_to_page(0);
  info.nz = std::int64_t(planes.size());
  float xres = 0.0f;
  std::uint16_t resunit = RESUNIT_INCH;
  if (TIFFGetField(f.tif(), TIFFTAG_XRESOLUTION, &xres)) {
    TIFFGetFieldDefaulted(f.tif(), TIFFTAG_RESOLUTIONUNIT, &resunit);
    info.notes.push_back("resolution tag (" + fmt_real(xres) + " per " +
                         (resunit == RESUNIT_CENTIMETER ? "cm"
                          : resunit == RESUNIT_INCH     ? "inch"
                                                        : "unit") +
                         ") ignored: a plain TIFF has no z spacing");
  }
}

// ImageJ's x/y calibration is 1/XResolution in the unit= of its description. Without a
// unit there, the ResolutionUnit tag names it; without resolution tags the stack is
// uncalibrated (1 pixel per voxel, as Fiji shows it), never "1 inch".
static void calibrate_imagej(StackInfo& info, TIFF* tif, const detail::ImageJMeta& ij,
                             const char* what) {
  float xres = 0.0f;
  const bool has_res = TIFFGetField(tif, TIFFTAG_XRESOLUTION, &xres) && xres > 0.0f &&
                       std::isfinite(xres);
  std::string unit = ij.unit;
  if (unit.empty() || unit == "pixel" || unit == "pixels") {
    std::uint16_t resunit = RESUNIT_NONE;
    TIFFGetField(tif, TIFFTAG_RESOLUTIONUNIT, &resunit);
    unit = !has_res                        ? "pixel"
           : resunit == RESUNIT_INCH       ? "inch"
           : resunit == RESUNIT_CENTIMETER ? "cm"
                                           : "pixel";
  }
  glm::dvec3 sp(resolution_spacing(tif, TIFFTAG_XRESOLUTION),
                resolution_spacing(tif, TIFFTAG_YRESOLUTION), ij.spacing > 0 ? ij.spacing : 1.0);
  if (ij.spacing <= 0 && info.nz > 1 && unit != "pixel")
    info.notes.push_back(std::string("no z spacing in ") + what + ": 1 " + unit +
                         " assumed (ImageJ's default)");
  set_calibration(info, sp, unit, unit, unit);
}

void StackReader::Impl::select_imagej(TiffFile& f, const detail::ImageJMeta& ij) {
  info.flavour = Flavour::ImageJ;
  const std::string& path = f.path();
  const std::int64_t images = ij.images > 0 ? ij.images : info.pages;
  // ImageJ writes exactly its images as pages: more pages means damaged metadata, and
  // reading fewer planes than the file holds would shrink z without a word.
  if (images < info.pages)
    throw Error(path + ": ImageJ declares " + std::to_string(images) +
                (images == 1 ? " image" : " images") + " but the file has " +
                std::to_string(info.pages) + " pages (damaged metadata)");
  std::int64_t c = std::max<std::int64_t>(1, ij.channels), z = std::max<std::int64_t>(1, ij.slices),
               t = std::max<std::int64_t>(1, ij.frames);
  // Counts come from text: every product is checked (each count is below 2^40).
  std::uint64_t ct = 0, czt = 0;
  const bool ct_ok = !__builtin_mul_overflow(std::uint64_t(c), std::uint64_t(t), &ct);
  if (ij.slices == 0 && ct_ok && std::uint64_t(images) % ct == 0) z = images / std::int64_t(ct);
  if (!ct_ok || __builtin_mul_overflow(ct, std::uint64_t(z), &czt) ||
      czt != std::uint64_t(images)) {
    info.notes.push_back("ImageJ channels x slices x frames (" + std::to_string(c) + " x " +
                         std::to_string(z) + " x " + std::to_string(t) +
                         ") differ from images=" + std::to_string(images) + ": read as " +
                         std::to_string(images) + " slices");
    c = 1;
    t = 1;
    z = images;
  }
  info.channels = c;
  info.frames = t;
  info.nz = z;
  check_channel_time();

  if (images <= info.pages) {
    for (std::int64_t k = 0; k < z; ++k)
      planes.push_back({0, opt.channel + c * (k + z * opt.time), false, 0});
  } else {
    // ImageJ's files over 4 GB: one IFD, then all planes back to back, uncompressed. Any
    // other shortfall of pages is a truncated or damaged file.
    if (info.pages > 1 || !info.chain_complete)
      throw Error(path + ": ImageJ declares " + std::to_string(images) +
                  " images but the file has " + std::to_string(info.pages) +
                  (info.pages == 1 ? " page" : " pages") +
                  " (truncated, or its page chain is broken)");
    if (format.compression != COMPRESSION_NONE || format.tiled || format.planar_separate)
      throw Error(path + ": ImageJ declares " + std::to_string(images) +
                  " images but the file has " + std::to_string(info.pages) +
                  " pages, and the first page is not stored "
                  "contiguously uncompressed (cannot locate the other planes)");
    f.go_to_page(0);
    std::uint64_t* offsets = nullptr;
    std::uint64_t* counts = nullptr;
    const std::uint32_t nstrips = TIFFNumberOfStrips(f.tif());
    if (!TIFFGetField(f.tif(), TIFFTAG_STRIPOFFSETS, &offsets) ||
        !TIFFGetField(f.tif(), TIFFTAG_STRIPBYTECOUNTS, &counts) || !offsets || !counts ||
        nstrips == 0)
      f.fail("ImageJ contiguous stack without strip offsets");
    std::uint64_t expect = offsets[0];
    for (std::uint32_t s = 0; s < nstrips; ++s) {
      if (offsets[s] != expect)
        throw Error(path + ": ImageJ declares " + std::to_string(images) + " images in " +
                    std::to_string(info.pages) + " pages, but page 0's strips are not contiguous");
      expect += counts[s];
    }
    const std::uint64_t plane = detail::stored_plane_bytes(format);
    const std::uint64_t total = checked_mul(plane, std::uint64_t(images), path, "ImageJ data size");
    if (offsets[0] > f.file_size() || total > f.file_size() - offsets[0])
      throw Error(path + ": file is truncated: ImageJ declares " + std::to_string(images) +
                  " images of " + std::to_string(plane) + " bytes from offset " +
                  std::to_string(offsets[0]) + " (" + detail::human_bytes(offsets[0] + total) +
                  "), the file has " + detail::human_bytes(f.file_size()));
    info.imagej_contiguous = true;
    for (std::int64_t k = 0; k < z; ++k) {
      const std::uint64_t idx = std::uint64_t(opt.channel + c * (k + z * opt.time));
      planes.push_back({0, 0, true, offsets[0] + idx * plane});
    }
  }
  calibrate_imagej(info, f.tif(), ij, "the ImageJ metadata");
}

// A file of a multi-file OME-TIFF set, found beside `from` by its FileName and checked to
// carry the UUID the set names. Returns its index in sources.
std::int64_t StackReader::Impl::add_set_file(const std::string& from, const std::string& name,
                                             const std::string& uuid) {
  const std::string what = "a multi-file OME-TIFF set: planes are stored in " +
                           (name.empty() ? std::string("another file") : name) +
                           (uuid.empty() ? "" : " (" + uuid + ")");
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
    throw Error(from + ": " + what + ", whose name the metadata does not give");
  const std::string path = (fs::path(from).parent_path() / name).string();
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (sources[i] == path) return std::int64_t(i);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(from + ": " + what + ", which is not beside this file (" + path + ")");
  auto f = std::make_unique<TiffFile>(path, max_alloc());
  std::string stop;
  f->count_pages(kMaxPages, stop);
  if (!uuid.empty()) {
    std::optional<detail::OmeMeta> other;
    try {
      other = detail::parse_ome_xml(description_of(f->tif()));
    } catch (const Error&) {
    }
    const std::string theirs = other ? other->root_uuid : "";
    if (theirs != uuid)
      throw Error(path + ": is not the file of the set " + from + " names (its UUID is " +
                  (theirs.empty() ? std::string("absent") : theirs) + ", " + uuid + " expected)");
  }
  sources.push_back(path);
  chains.push_back(std::move(f));
  return std::int64_t(sources.size()) - 1;
}

void StackReader::Impl::select_ome(TiffFile& f, const detail::OmeMeta& ome) {
  info.flavour = Flavour::OME;
  const std::string path = f.path();
  info.dimension_order = ome.dimension_order;
  if (ome.size_x != format.width || ome.size_y != format.height)
    throw Error(path + ": OME-XML says " + std::to_string(ome.size_x) + " x " +
                std::to_string(ome.size_y) + " pixels, page 0 is " + std::to_string(format.width) +
                " x " + std::to_string(format.height));
  std::int64_t cpages = ome.size_c;
  if (format.samples > 1 && ome.size_c % format.samples == 0) cpages = ome.size_c / format.samples;
  if (ome.image_count > 1)
    info.notes.push_back("OME-XML describes " + std::to_string(ome.image_count) +
                         " images (series): reading the first");
  detail::OmePlaneMap map;
  try {
    map = detail::build_ome_plane_map(ome, cpages, fs::path(path).filename().string());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  info.channels = cpages;
  info.frames = ome.size_t;
  info.nz = ome.size_z;
  // One image whose planes are fewer than the file's pages: damaged metadata (a file of
  // several series, or of a multi-file set, has pages of other images).
  const std::int64_t declared = map.size_z * map.size_c * map.size_t;
  if (ome.image_count <= 1 && map.other_file.empty() && declared < info.pages)
    throw Error(path + ": OME-XML declares " + std::to_string(declared) +
                (declared == 1 ? " plane" : " planes") + " but the file has " +
                std::to_string(info.pages) + " pages (damaged metadata)");
  check_channel_time();
  for (std::int64_t k = 0; k < info.nz; ++k) {
    const std::size_t i = map.index(k, opt.channel, opt.time);
    const std::int64_t ifd = map.ifd[i];
    if (ifd < 0)
      throw Error(path + ": OME-XML gives no IFD for plane z=" + std::to_string(k) +
                  " c=" + std::to_string(opt.channel) + " t=" + std::to_string(opt.time));
    const std::int64_t source =
        map.in_other_file(i) ? add_set_file(path, map.other_file[i], map.other_uuid[i]) : 0;
    const TiffFile& holder = *chains[std::size_t(source)];
    if (ifd >= holder.pages())
      throw Error(holder.path() + ": OME-XML puts plane z=" + std::to_string(k) + " in IFD " +
                  std::to_string(ifd) + ", but the file has " + std::to_string(holder.pages()) +
                  " pages");
    planes.push_back({source, ifd, false, 0});
  }
  if (sources.size() > 1) {
    info.files = sources;
    info.notes.push_back("multi-file OME-TIFF set: planes read from " +
                         std::to_string(sources.size()) + " files beside " +
                         fs::path(path).filename().string());
  }
  static const char* expected[] = {"uint8", "int8", "uint16", "int16", "uint32", "int32", "float"};
  const char* mine = to_string(format.out_type);
  if (!ome.type.empty() && ome.type != mine &&
      !(ome.type == expected[6] && format.out_type == VoxelType::Float32) && format.bits >= 8)
    info.notes.push_back("OME-XML Type=" + ome.type + " but the pages hold " + mine);
  const bool has_xy = ome.physical_x > 0 && ome.physical_y > 0;
  if (has_xy || ome.physical_z > 0) {
    glm::dvec3 sp(ome.physical_x > 0 ? ome.physical_x : 1.0,
                  ome.physical_y > 0 ? ome.physical_y : 1.0,
                  ome.physical_z > 0 ? ome.physical_z : 1.0);
    if (ome.physical_z <= 0 && info.nz > 1)
      info.notes.push_back("no PhysicalSizeZ: 1 " + ome.unit_z + " assumed");
    set_calibration(info, sp, ome.unit_x, ome.unit_y, ome.unit_z);
  }
}

void StackReader::Impl::check_channel_time() {
  if (opt.channel >= info.channels)
    throw Error(info.path + ": channel " + std::to_string(opt.channel) +
                " does not exist (the stack has " + std::to_string(info.channels) +
                (info.channels == 1 ? " channel)" : " channels)"));
  if (opt.time >= info.frames)
    throw Error(info.path + ": time point " + std::to_string(opt.time) +
                " does not exist (the stack has " + std::to_string(info.frames) +
                (info.frames == 1 ? " frame)" : " frames)"));
}

// A folder's slices are its files named like TIFFs; anything else there is not a slice.
static bool has_tiff_extension(const std::string& name) {
  const auto dot = name.rfind('.');
  if (dot == std::string::npos) return false;
  std::string ext = name.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == "tif" || ext == "tiff" || ext == "btf" || ext == "tf8" || ext == "tf2";
}

// One member of a folder: a readable single-image TIFF of the first member's format whose
// data the file holds. Throws lfc::Error naming the member.
void StackReader::Impl::check_folder_slice(const std::string& path, bool first) {
  TiffFile f(path, max_alloc());
  std::vector<std::string> w = f.take_warnings();
  if (!TIFFLastDirectory(f.tif())) {
    // A folder slice is one image: a second full-resolution page would be silently lost.
    std::string stop;
    const std::int64_t n = f.count_pages(64, stop);
    w = f.page_warnings(0);
    std::int64_t full = 0;
    for (std::int64_t p = 0; p < n; ++p) {
      f.go_to_page(p);
      std::uint32_t sub = 0;
      TIFFGetFieldDefaulted(f.tif(), TIFFTAG_SUBFILETYPE, &sub);
      if (!(sub & FILETYPE_REDUCEDIMAGE)) ++full;
    }
    if (full > 1)
      throw Error(path + ": has " + std::to_string(full) +
                  " pages; a folder stack needs single-slice TIFFs");
    f.go_to_page(0);
  }
  const PageFormat pf = detail::read_page_format(f, 0);
  if (first) {
    format = pf;
    format_source = path;
    info.bigtiff = f.bigtiff();
    info.big_endian = f.big_endian();
    const std::string desc = description_of(f.tif());
    if (auto ij = detail::parse_imagej_description(desc)) {
      info.flavour = Flavour::ImageJ;
      calibrate_imagej(info, f.tif(), *ij, "the slices' ImageJ metadata");
    } else {
      info.flavour = Flavour::Plain;
    }
  } else if (!pf.same_samples(format) || pf.out_type != format.out_type) {
    throw Error(path + ": slice is " + pf.describe() + ", expected " + format.describe() +
                " as in " + format_source);
  }
  detail::check_page_fillable(f, 0, format);
  keep_warnings(path, w);  // a decode-changing warning refuses the slice
}

void StackReader::Impl::probe_folder(const std::string& path) {
  info.is_folder = true;
  std::error_code ec;
  fs::directory_iterator it(path, ec);
  if (ec) throw Error(path + ": cannot list the folder: " + ec.message());
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) throw Error(path + ": cannot list the folder: " + ec.message());
    const fs::path p = it->path();
    const std::string name = p.filename().string();
    if (name.empty() || name[0] == '.' || !has_tiff_extension(name)) continue;
    std::error_code ec2;
    if (fs::is_directory(p, ec2)) continue;
    names.push_back(name);
  }
  if (names.empty()) throw Error(path + ": the folder holds no TIFF files (*.tif, *.tiff)");
  std::sort(names.begin(), names.end(), detail::natural_less);
  for (const auto& n : names) {
    const std::string file = (fs::path(path) / n).string();
    try {
      check_folder_slice(file, info.files.empty());
    } catch (const Error& e) {
      if (!opt.skip_bad_slices) throw;
      info.skipped.push_back(file);
      if (info.skipped.size() <= 10)
        info.notes.push_back(std::string("skipped bad slice ") + e.what());
      continue;
    }
    info.files.push_back(file);
  }
  if (info.skipped.size() > 10)
    info.notes.push_back("skipped " + std::to_string(info.skipped.size() - 10) +
                         " more bad slices");
  if (!info.skipped.empty())
    info.notes.push_back(std::to_string(info.skipped.size()) + " of " +
                         std::to_string(names.size()) +
                         " slices skipped as unreadable: z counts only the others");
  if (info.files.empty()) throw Error(path + ": the folder holds no readable TIFF slice");
  sources = info.files;
  chains.resize(sources.size());
  info.pages = std::int64_t(info.files.size());
  info.nz = info.pages;
  check_channel_time();
  for (std::int64_t i = 0; i < info.nz; ++i) planes.push_back({i, 0, false, 0});
}

void StackReader::Impl::calibrate_uncalibrated_or_override() {
  info.calibrated = info.unit != "pixel" || info.spacing != glm::dvec3(1.0);
  if (opt.spacing) {
    char was[160];
    std::snprintf(was, sizeof was, "%.6g x %.6g x %.6g %s", info.spacing.x, info.spacing.y,
                  info.spacing.z, info.unit.c_str());
    info.notes.push_back(std::string("spacing set by the caller; the file's is ") +
                         (info.calibrated ? was : "uncalibrated"));
    info.spacing = *opt.spacing;
    info.unit = "micron";
    info.calibrated = true;
  } else if (!info.calibrated) {
    info.notes.push_back(
        "uncalibrated: no resolution tags and no ImageJ or OME spacing, so 1 unit per voxel "
        "(give the spacing with --spacing X,Y,Z)");
  }
}

void StackReader::Impl::finish_probe() {
  const PageFormat& f = format;
  for (const auto& [msg, count] : warnings) {
    info.notes.push_back("libtiff warning: " + msg +
                         (count > 1 ? " (" + std::to_string(count) + " pages)" : ""));
  }
  calibrate_uncalibrated_or_override();
  info.nx = f.width;
  info.ny = f.height;
  info.samples_per_pixel = f.samples;
  info.bits_per_sample = f.bits;
  info.sample_format = f.sample_format == SAMPLEFORMAT_INT      ? "signed"
                       : f.sample_format == SAMPLEFORMAT_IEEEFP ? "float"
                                                                : "unsigned";
  info.type = f.out_type;
  info.compression = detail::compression_name(f.compression);
  info.photometric = detail::photometric_name(f.photometric);
  info.tiled = f.tiled;
  info.tile_width = f.tile_width;
  info.tile_height = f.tile_height;
  info.rows_per_strip = f.rows_per_strip;
  info.planar_separate = f.planar_separate;
  if (info.nz == 1 && (info.channels > 1 || info.frames > 1))
    // A z-stack saved with its planes labelled channels or time points (a common slip in
    // ImageJ's hyperstack dialog) would otherwise open as one flat image without a word.
    info.notes.push_back("one z-slice with " + std::to_string(info.channels) + " channel(s) and " +
                         std::to_string(info.frames) +
                         " time point(s): a flat volume; if those planes are z-slices, the "
                         "file's metadata labels them wrongly (re-save them as slices)");
  if (f.photometric == PHOTOMETRIC_MINISWHITE)
    info.notes.push_back("min-is-white: values are read as stored (not inverted)");
  if (f.orientation != ORIENTATION_TOPLEFT && !f.rgba_path)
    info.notes.push_back("Orientation tag " + std::to_string(f.orientation) +
                         " not applied: pixels are in stored order (row 0 first)");
  if (f.photometric == PHOTOMETRIC_PALETTE)
    info.notes.push_back("palette image: voxels are the palette indices");
  if (f.bits != 8 && f.bits != 16 && f.bits != 32)
    info.notes.push_back(std::to_string(f.bits) + "-bit samples expanded to " +
                         to_string(f.out_type));
  if (f.rgba_path) {
    info.notes.push_back("decoded to 8-bit RGB through libtiff's RGBA interface");
    info.photometric += " (read as RGB)";
  }

  // Selection and reduced grid.
  std::string sample;
  if (f.samples > 1 || sel.luminance) {
    const int avail = f.rgba_path ? std::min(f.samples, 4) : f.samples;
    if (sel.luminance) {
      if (avail < 3)
        throw Error(info.path + ": luminance needs 3 samples per pixel, the stack has " +
                    std::to_string(f.samples));
      sample = ", luminance of samples 0-2 (" + info.photometric + ")";
    } else {
      if (sel.index >= avail)
        throw Error(info.path + ": sample " + std::to_string(sel.index) +
                    " does not exist: pixels have " + std::to_string(avail) +
                    (avail == 1 ? " sample" : " samples"));
      sample = ", sample " + std::to_string(sel.index) + " of " + std::to_string(f.samples) + " (" +
               info.photometric + ")";
      if (opt.sample == 0)
        info.notes.push_back("pixels have " + std::to_string(f.samples) +
                             " samples: reading sample 0 (choose another sample or luminance)");
    }
  }
  info.selection = "channel " + std::to_string(opt.channel) + " of " +
                   std::to_string(info.channels) + ", time " + std::to_string(opt.time) + " of " +
                   std::to_string(info.frames) + sample;
  info.grid.nx = ceil_div(info.nx, opt.step_xy);
  info.grid.ny = ceil_div(info.ny, opt.step_xy);
  info.grid.nz = ceil_div(info.nz, opt.step_z);
  info.grid.spacing =
      info.spacing * glm::dvec3(double(opt.step_xy), double(opt.step_xy), double(opt.step_z));
  info.grid.unit = info.unit;
  if (opt.step_xy > 1 || opt.step_z > 1)
    info.selection +=
        std::string(", reduced ") +
        (opt.reduction == Reduction::Average ? "by block average" : "by subsampling") + " (step " +
        std::to_string(opt.step_xy) + " in x/y, " + std::to_string(opt.step_z) + " in z)";
  const std::uint64_t slice_need = std::max(f.plane_bytes(), detail::stored_plane_bytes(f));
  if (slice_need > limit)
    throw Error(info.path + ": one slice needs " + detail::human_bytes(slice_need) +
                ", over the memory limit of " + detail::human_bytes(limit));
}

TiffFile& StackReader::Impl::open_file(SliceDecoder& d, std::int64_t index) {
  if (index == d.open_index && d.file) return *d.file;
  d.file.reset();
  d.open_index = -1;
  auto f = std::make_unique<TiffFile>(sources[std::size_t(index)], max_alloc());
  if (const auto& chain = chains[std::size_t(index)]) f->adopt_pages(*chain);
  d.file = std::move(f);
  d.open_index = index;
  return *d.file;
}

void StackReader::Impl::decode_plane(SliceDecoder& d, std::int64_t z, void* dst) {
  const PlaneRef& p = planes[std::size_t(z)];
  TiffFile& f = open_file(d, p.file);
  if (p.contiguous) {
    detail::decode_contiguous_plane(f, format, sel, p.offset, dst, d.scratch);
    return;
  }
  f.go_to_page(p.page);
  f.clear_messages();
  const PageFormat pf = detail::read_page_format(f, p.page);
  if (!pf.same_samples(format) || pf.out_type != format.out_type) {
    if (info.is_folder)
      throw Error(f.path() + ": slice is " + pf.describe() + ", expected " + format.describe() +
                  " as in " + format_source);
    throw Error(f.path() + ": page " + std::to_string(p.page) + " is " + pf.describe() +
                ", expected " + format.describe() + " as " + format_source);
  }
  detail::decode_page(f, pf, sel, dst, d.scratch, limit);
}

void StackReader::Impl::read_slice(SliceDecoder& d, std::int64_t z, void* dst) {
  LFC_CHECK_MSG(z >= 0 && z < info.grid.nz, "slice " << z << " outside 0.." << info.grid.nz - 1);
  const std::int64_t nx = info.nx, ny = info.ny, kxy = opt.step_xy, kz = opt.step_z;
  const bool average = opt.reduction == Reduction::Average && (kxy > 1 || kz > 1);
  if (!average) {
    const std::int64_t src = z * kz;
    if (kxy == 1) {
      decode_plane(d, src, dst);
      return;
    }
    d.page.resize(std::size_t(format.plane_bytes()));
    decode_plane(d, src, d.page.data());
    dispatch(format.out_type, [&](auto tag) {
      using T = decltype(tag);
      subsample(reinterpret_cast<const T*>(d.page.data()), nx, ny, kxy, static_cast<T*>(dst));
    });
    return;
  }
  d.acc.assign(std::size_t(info.grid.nx * info.grid.ny), 0.0);
  d.page.resize(std::size_t(format.plane_bytes()));
  const std::int64_t z0 = z * kz, z1 = std::min(info.nz, z0 + kz);
  for (std::int64_t s = z0; s < z1; ++s) {
    decode_plane(d, s, d.page.data());
    dispatch(format.out_type, [&](auto tag) {
      using T = decltype(tag);
      accumulate(reinterpret_cast<const T*>(d.page.data()), nx, ny, kxy, d.acc.data());
    });
  }
  dispatch(format.out_type, [&](auto tag) {
    using T = decltype(tag);
    store_average(d.acc.data(), nx, ny, kxy, z1 - z0, static_cast<T*>(dst));
  });
}

// Working memory of one decoder: strip/tile buffers (at most a stored plane), a decoded
// plane for reduced loads, and the averaging accumulator.
std::uint64_t StackReader::Impl::working_bytes() const {
  const bool reduced = opt.step_xy > 1 || opt.step_z > 1;
  std::uint64_t work =
      std::min<std::uint64_t>(detail::stored_plane_bytes(format), std::uint64_t(1) << 34);
  if (reduced) work += format.plane_bytes();
  if (reduced && opt.reduction == Reduction::Average)
    work += std::uint64_t(info.grid.nx) * std::uint64_t(info.grid.ny) * sizeof(double);
  return work;
}

int StackReader::Impl::thread_count() const {
  int t = opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency());
  t = std::clamp(t, 1, opt.threads > 0 ? 64 : 8);
  // Slices are the unit of work; each thread costs its working buffers.
  t = int(std::min<std::int64_t>(t, std::max<std::int64_t>(1, info.grid.nz)));
  const std::uint64_t per = std::max<std::uint64_t>(1, working_bytes());
  return std::max(1, int(std::min<std::uint64_t>(std::uint64_t(t), limit / 4 / per)));
}

// body(decoder, worker, z) for every output slice: worker w takes a contiguous run of z
// (libtiff steps forward through a page chain cheaply, and seeks back slowly), each with
// its own handle. Progress is counted here; the first failure stops the other workers.
void StackReader::Impl::parallel_slices(
    const std::function<void(SliceDecoder&, int, std::int64_t)>& body) {
  const std::int64_t nz = info.grid.nz;
  const int threads = thread_count();
  std::mutex progress_mutex;
  std::int64_t done = 0;
  std::atomic<bool> stop{false}, cancelled{false};
  auto report = [&] {
    if (!opt.progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    if (!opt.progress(++done, nz)) {
      cancelled = true;
      stop = true;
    }
  };
  if (threads == 1) {
    for (std::int64_t z = 0; z < nz && !stop; ++z) {
      body(main, 0, z);
      report();
    }
  } else {
    WorkerPool pool(threads);
    pool.run(std::size_t(threads), [&](std::size_t w) {
      SliceDecoder d;
      const std::int64_t z0 = nz * std::int64_t(w) / threads,
                         z1 = nz * std::int64_t(w + 1) / threads;
      try {
        for (std::int64_t z = z0; z < z1 && !stop; ++z) {
          body(d, int(w), z);
          report();
        }
      } catch (...) {
        stop = true;
        throw;
      }
    });
  }
  if (cancelled) throw Cancelled();
}

// ---------------------------------------------------------------------------------------

glm::dvec3 parse_spacing(const std::string& text) {
  glm::dvec3 out(0.0);
  std::size_t pos = 0;
  for (int a = 0; a < 3; ++a) {
    const std::size_t end = a < 2 ? text.find(',', pos) : text.size();
    if (end == std::string::npos) break;
    const std::string part = text.substr(pos, end - pos);
    char* stop = nullptr;
    errno = 0;
    const double v = part.empty() ? 0.0 : std::strtod(part.c_str(), &stop);
    if (part.empty() || errno == ERANGE || stop != part.c_str() + part.size() || !(v > 0.0) ||
        !std::isfinite(v))
      throw Error("--spacing: expected three positive numbers X,Y,Z in micron (such as "
                  "0.1,0.1,0.4), got '" + text.substr(0, 80) + "'");
    out[a] = v;
    pos = end + 1;
  }
  if (!(out.z > 0.0))
    throw Error("--spacing: expected three positive numbers X,Y,Z in micron (such as "
                "0.1,0.1,0.4), got '" + text.substr(0, 80) + "'");
  return out;
}

StackReader::StackReader(const std::string& path, const ReadOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->opt = options;
  impl_->probe(path);
}

StackReader::~StackReader() = default;

const StackInfo& StackReader::info() const {
  return impl_->info;
}

std::size_t StackReader::slice_bytes() const {
  return std::size_t(grid().nx) * std::size_t(grid().ny) * voxel_bytes(type());
}

int StackReader::threads() const {
  return impl_->thread_count();
}

void StackReader::read_slice(std::int64_t z, void* dst) {
  impl_->read_slice(impl_->main, z, dst);
}

void StackReader::for_each_slice(
    const std::function<void(std::int64_t z, const void* slice, int worker)>& fn) {
  const std::size_t workers = std::size_t(threads());
  std::vector<std::vector<std::uint8_t>> buffers(workers);
  impl_->parallel_slices([&](SliceDecoder& d, int w, std::int64_t z) {
    auto& buf = buffers[std::size_t(w)];
    buf.resize(slice_bytes());
    impl_->read_slice(d, z, buf.data());
    fn(z, buf.data(), w);
  });
}

VolumePtr StackReader::read_all() {
  const StackInfo& in = impl_->info;
  const std::string& path = in.path;
  const std::uint64_t vb = checked_mul(
      checked_mul(
          checked_mul(std::uint64_t(in.grid.nx), std::uint64_t(in.grid.ny), path, "volume size"),
          std::uint64_t(in.grid.nz), path, "volume size"),
      voxel_bytes(in.type), path, "volume size");
  const std::uint64_t work = impl_->working_bytes() * std::uint64_t(threads());
  if (vb > impl_->limit || work > impl_->limit - vb)
    throw Error(path + ": reading needs " + detail::human_bytes(vb + work) + " (volume " +
                detail::human_bytes(vb) + " + working buffers), over the memory limit of " +
                detail::human_bytes(impl_->limit) + "; read a reduced stack or raise the limit");
  auto vol = std::make_shared<Volume>(in.grid, in.type);
  impl_->parallel_slices(
      [&](SliceDecoder& d, int, std::int64_t z) { impl_->read_slice(d, z, vol->slice(z)); });
  // Buffers are not needed once the volume is complete.
  impl_->main = SliceDecoder{};
  return vol;
}

StackInfo probe_stack(const std::string& path, const ReadOptions& options) {
  StackReader reader(path, options);
  return reader.info();
}

VolumePtr read_stack(const std::string& path, const ReadOptions& options, StackInfo* info) {
  StackReader reader(path, options);
  VolumePtr volume = reader.read_all();
  if (info) *info = reader.info();
  return volume;
}

}  // namespace lfc::io
