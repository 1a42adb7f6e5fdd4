// StackReader's probe: what a file or a folder holds (flavour, the planes and where each is
// stored, calibration, notes), checked before any voxel is read.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <sys/stat.h>

#include <tiffio.h>

#include "vtklfc/io/zstack_reader_impl.h"

namespace lfc::io {

namespace {

namespace fs = std::filesystem;

std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  return (a + b - 1) / b;
}

std::string fmt_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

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
  const std::int64_t pages = f.count_pages(detail::kMaxPages, stop);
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
  const bool has_res =
      TIFFGetField(tif, TIFFTAG_XRESOLUTION, &xres) && xres > 0.0f && std::isfinite(xres);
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
    const std::uint64_t total =
        detail::checked_mul(plane, std::uint64_t(images), path, "ImageJ data size");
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
  f->count_pages(detail::kMaxPages, stop);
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

}  // namespace lfc::io
