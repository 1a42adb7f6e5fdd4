#include "vtklfc/io/zstack_tiff.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <type_traits>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tiffio.h>

#include "vtklfc/core/error.h"

namespace lfc::io::detail {

namespace {

// Libtiff messages become one printable line of bounded length.
std::string one_line(const char* module, const char* fmt, va_list ap) {
  char buf[600];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  std::string msg;
  if (module && *module) msg = std::string(module) + ": ";
  msg += buf;
  for (char& c : msg)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  if (msg.size() > 300) msg = msg.substr(0, 297) + "...";
  return msg;
}

int capture_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* m = static_cast<TiffMessages*>(user);
  if (m && m->first_error.empty()) m->first_error = one_line(module, fmt, ap);
  return 1;  // handled: libtiff must not pass it on to the global (printing) handler
}

int capture_warning(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* m = static_cast<TiffMessages*>(user);
  if (!m) return 1;
  ++m->warning_count;
  if (m->warnings.size() < TiffMessages::kMaxKept) {
    std::string msg = one_line(module, fmt, ap);
    if (std::find(m->warnings.begin(), m->warnings.end(), msg) == m->warnings.end())
      m->warnings.push_back(std::move(msg));
  }
  return 1;
}

bool contains(const std::string& s, const char* part) {
  return s.find(part) != std::string::npos;
}

TIFFExtendProc previous_tag_extender = nullptr;

// ImageJ's own tags (IJMetadataByteCounts 50838, IJMetadata 50839: overlays, LUTs, ranges)
// are unknown to libtiff, which warns "unknown field" on every ImageJ file that has them.
// Declared, they are read as the ordinary tags they are and the warning means what it says.
void declare_imagej_tags(TIFF* tif) {
  static const TIFFFieldInfo kImageJTags[] = {
      {50838, TIFF_VARIABLE2, TIFF_VARIABLE2, TIFF_LONG, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("IJMetadataByteCounts")},
      {50839, TIFF_VARIABLE2, TIFF_VARIABLE2, TIFF_BYTE, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("IJMetadata")},
  };
  TIFFMergeFieldInfo(tif, kImageJTags, sizeof kImageJTags / sizeof kImageJTags[0]);
  if (previous_tag_extender) previous_tag_extender(tif);
}

// Once per process: messages that reach libtiff's process-wide handlers (code paths
// without a handle) are dropped rather than printed to stderr, and ImageJ's tags declared.
void configure_libtiff() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(nullptr);
    TIFFSetWarningHandler(nullptr);
    TIFFSetErrorHandlerExt(nullptr);
    TIFFSetWarningHandlerExt(nullptr);
    previous_tag_extender = TIFFSetTagExtender(declare_imagej_tags);
  });
}

bool mul_ok(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

std::uint64_t ceil_div(std::uint64_t a, std::uint64_t b) {
  return a / b + (a % b != 0);
}

// Bytes of `count` samples of `bits` each, rounded up to whole bytes (a TIFF row).
bool row_bytes(std::uint64_t count, int bits, std::uint64_t& out) {
  std::uint64_t total_bits = 0;
  if (!mul_ok(count, std::uint64_t(bits), total_bits)) return false;
  out = ceil_div(total_bits, 8);
  return true;
}

}  // namespace

bool warning_changes_decoding(const std::string& w) {
  // Any doubt about where the strips or tiles are: libtiff then pads an array with
  // offset 0 (the header) or estimates byte counts from the image size ("calculating from
  // imagelength"), a guess other readers do not make.
  const bool chunk_array = contains(w, "StripOffsets") || contains(w, "StripByteCounts") ||
                           contains(w, "TileOffsets") || contains(w, "TileByteCounts");
  // A description cut at a NUL byte is not the metadata the file holds (ImageJ and OME
  // counts are read from it).
  const bool cut_description = contains(w, "ImageDescription") && contains(w, "truncated");
  return chunk_array || cut_description || contains(w, "Discarding") ||
         contains(w, "Not enough data") || contains(w, "Premature");
}

std::uint64_t max_decode_ratio(int compression, std::uint64_t row_bytes) {
  switch (compression) {
    case COMPRESSION_NONE:
      return 1;
    case COMPRESSION_PACKBITS:
      return 64;  // a 2-byte run codes at most 128 bytes
    case COMPRESSION_LZW:
      return 3641;  // every code has 9 bits or more and stands for at most 4096 bytes
    case COMPRESSION_ADOBE_DEFLATE:
    case COMPRESSION_DEFLATE:
      return 1032;  // deflate's limit (258-byte matches in about 2 bits)
    case COMPRESSION_JPEG:
    case COMPRESSION_OJPEG:
      return 4096;  // an 8 x 8 block in a few bits, generously
    case COMPRESSION_CCITTRLE:
    case COMPRESSION_CCITTRLEW:
    case COMPRESSION_CCITTFAX3:
    case COMPRESSION_CCITTFAX4:
      return std::max<std::uint64_t>(64, row_bytes * 8);  // an unchanged row in one bit
    default:
      return std::uint64_t(1) << 16;  // zstd, LZMA, ...: run-length blocks reach ~43690
  }
}

void* make_open_options(TiffMessages* sink, std::uint64_t max_single_alloc) {
  configure_libtiff();
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetMaxSingleMemAlloc(
      opts, tmsize_t(std::min<std::uint64_t>(max_single_alloc,
                                             std::uint64_t(std::numeric_limits<tmsize_t>::max()))));
  TIFFOpenOptionsSetErrorHandlerExtR(opts, capture_error, sink);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, capture_warning, sink);
  return opts;
}

void free_open_options(void* options) {
  TIFFOpenOptionsFree(static_cast<TIFFOpenOptions*>(options));
}

std::string human_bytes(std::uint64_t bytes) {
  char buf[64];
  const double b = double(bytes);
  if (bytes >= (std::uint64_t(1) << 30))
    std::snprintf(buf, sizeof buf, "%.1f GiB", b / 1073741824.0);
  else if (bytes >= (std::uint64_t(1) << 20))
    std::snprintf(buf, sizeof buf, "%.1f MiB", b / 1048576.0);
  else if (bytes >= 1024)
    std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024.0);
  else
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
  return buf;
}

// ---------------------------------------------------------------------------------------
// TiffFile

TiffFile::TiffFile(const std::string& path, std::uint64_t max_single_alloc)
    : path_(path), messages_(std::make_unique<Messages>()) {
  configure_libtiff();
  // O_NONBLOCK: opening a FIFO (or device) must not wait for a writer; it is refused below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw Error(path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw Error(path + ": not a regular file");
  }
  file_size_ = std::uint64_t(st.st_size);
  unsigned char magic[4] = {0, 0, 0, 0};
  const bool got = file_size_ >= 8 && ::pread(fd, magic, 4, 0) == 4;
  const bool tiff_magic =
      got &&
      ((magic[0] == 'I' && magic[1] == 'I' && (magic[2] == 42 || magic[2] == 43) &&
        magic[3] == 0) ||
       (magic[0] == 'M' && magic[1] == 'M' && magic[2] == 0 && (magic[3] == 42 || magic[3] == 43)));
  if (!tiff_magic) {
    ::close(fd);
    if (file_size_ < 8)
      throw Error(path + ": not a TIFF file (only " + std::to_string(file_size_) + " bytes)");
    throw Error(path + ": not a TIFF file (no TIFF signature)");
  }
  auto* opts = static_cast<TIFFOpenOptions*>(make_open_options(messages_.get(), max_single_alloc));
  // "m": no memory mapping, so reading a stack costs the volume, not the volume plus a
  // resident mapping of the whole file.
  tif_ = TIFFFdOpenExt(fd, path.c_str(), "rm", opts);
  free_open_options(opts);
  if (!tif_) {
    ::close(fd);  // TIFFFdOpenExt leaves the descriptor open when it fails
    fail("not a readable TIFF");
  }
  offsets_.push_back(TIFFCurrentDirOffset(tif_));
  decodable_.push_back(decodable_bytes(*this));
}

TiffFile::~TiffFile() {
  if (tif_) TIFFClose(tif_);
}

bool TiffFile::bigtiff() const {
  return TIFFIsBigTIFF(tif_) != 0;
}
bool TiffFile::byte_swapped() const {
  return TIFFIsByteSwapped(tif_) != 0;
}
bool TiffFile::big_endian() const {
  return TIFFIsBigEndian(tif_) != 0;
}

std::string TiffFile::first_error() const {
  return messages_->first_error;
}
std::int64_t TiffFile::warning_count() const {
  return messages_->warning_count;
}
std::vector<std::string> TiffFile::take_warnings() {
  std::vector<std::string> w;
  w.swap(messages_->warnings);
  return w;
}
void TiffFile::clear_messages() {
  messages_->first_error.clear();
  messages_->warnings.clear();
}

const std::vector<std::string>& TiffFile::page_warnings(std::int64_t index) const {
  static const std::vector<std::string> none;
  return index >= 0 && std::size_t(index) < page_warnings_.size()
             ? page_warnings_[std::size_t(index)]
             : none;
}

std::uint64_t TiffFile::page_decodable(std::int64_t index) const {
  LFC_CHECK(index >= 0 && std::size_t(index) < decodable_.size());
  return decodable_[std::size_t(index)];
}

void TiffFile::adopt_pages(const TiffFile& other) {
  offsets_ = other.offsets_;
  page_warnings_ = other.page_warnings_;
  decodable_ = other.decodable_;
}

void TiffFile::fail(const std::string& what) const {
  std::string msg = path_ + ": " + what;
  std::string err = messages_->first_error;
  // libtiff often repeats the file name; once is enough.
  for (std::size_t p; !path_.empty() && (p = err.find(path_ + ": ")) != std::string::npos;)
    err.erase(p, path_.size() + 2);
  if (!err.empty()) msg += " (libtiff: " + err + ")";
  throw Error(msg);
}

std::int64_t TiffFile::count_pages(std::int64_t max_pages, std::string& stop_reason) {
  stop_reason.clear();
  damaged_page_.clear();
  if (current_ != 0) go_to_page(0);
  offsets_.resize(1);
  // The first directory was read when the file was opened: its warnings are still held.
  page_warnings_.assign(1, take_warnings());
  decodable_.assign(1, decodable_bytes(*this));
  clear_messages();
  while (true) {
    if (std::int64_t(offsets_.size()) >= max_pages) {
      if (!TIFFLastDirectory(tif_))
        stop_reason = "more than " + std::to_string(max_pages) + " pages: only the first " +
                      std::to_string(max_pages) + " are used";
      break;
    }
    if (TIFFLastDirectory(tif_)) break;
    if (!TIFFReadDirectory(tif_)) {
      stop_reason = first_error();
      // An IFD was found but its tags are broken: a page of the stack is damaged. (A next
      // pointer that leads to no IFD at all, or back to an earlier one, only ends the chain.)
      if (!stop_reason.empty() && stop_reason.find("TIFFFetchDirectory") == std::string::npos)
        damaged_page_ = stop_reason;
      if (stop_reason.empty())
        stop_reason = "the next IFD repeats an earlier one (a loop) or is damaged";
      break;
    }
    offsets_.push_back(TIFFCurrentDirOffset(tif_));
    page_warnings_.push_back(take_warnings());
    decodable_.push_back(decodable_bytes(*this));
  }
  current_ = std::int64_t(offsets_.size()) - 1;
  if (!stop_reason.empty()) current_ = -1;  // the handle's state after a failure is unknown
  clear_messages();
  go_to_page(0);
  return std::int64_t(offsets_.size());
}

void TiffFile::go_to_page(std::int64_t index) {
  LFC_CHECK(index >= 0 && index < pages());
  if (index == current_) return;
  // Stepping forward reads the next directories in turn; libtiff's own seek is used to go
  // back or far ahead.
  if (current_ >= 0 && index > current_ && index - current_ <= 64) {
    while (current_ < index) {
      if (!TIFFReadDirectory(tif_)) {
        current_ = -1;
        fail("cannot read page " + std::to_string(index));
      }
      ++current_;
    }
    return;
  }
  if (!TIFFSetDirectory(tif_, tdir_t(index))) {
    current_ = -1;
    fail("cannot read page " + std::to_string(index));
  }
  current_ = index;
}

void TiffFile::read_raw(std::uint64_t offset, void* dst, std::size_t bytes) const {
  const int fd = TIFFFileno(tif_);
  auto* out = static_cast<char*>(dst);
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pread(fd, out + done, bytes - done, off_t(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(path_ + ": read failed: " + std::strerror(errno));
    if (n == 0)
      throw Error(path_ + ": file is truncated (ends at byte " + std::to_string(file_size_) +
                  ", plane data runs to " + std::to_string(offset + bytes) + ")");
    done += std::size_t(n);
  }
}

// ---------------------------------------------------------------------------------------
// Page format

const char* compression_name(int c) {
  switch (c) {
    case COMPRESSION_NONE:
      return "none";
    case COMPRESSION_CCITTRLE:
      return "CCITT RLE";
    case COMPRESSION_CCITTFAX3:
      return "CCITT Group 3";
    case COMPRESSION_CCITTFAX4:
      return "CCITT Group 4";
    case COMPRESSION_LZW:
      return "LZW";
    case COMPRESSION_OJPEG:
      return "old-style JPEG";
    case COMPRESSION_JPEG:
      return "JPEG";
    case COMPRESSION_ADOBE_DEFLATE:
    case COMPRESSION_DEFLATE:
      return "deflate";
    case COMPRESSION_PACKBITS:
      return "PackBits";
    case COMPRESSION_NEXT:
      return "NeXT";
    case COMPRESSION_THUNDERSCAN:
      return "ThunderScan";
    case COMPRESSION_PIXARLOG:
      return "PixarLog";
    case COMPRESSION_JBIG:
      return "JBIG";
    case COMPRESSION_SGILOG:
      return "SGILog";
    case COMPRESSION_SGILOG24:
      return "SGILog24";
    case COMPRESSION_LZMA:
      return "LZMA";
    case COMPRESSION_ZSTD:
      return "zstd";
    case COMPRESSION_WEBP:
      return "WebP";
    case COMPRESSION_LERC:
      return "LERC";
    case COMPRESSION_JXL:
      return "JPEG XL";
    default:
      return "unknown";
  }
}

const char* photometric_name(int p) {
  switch (p) {
    case PHOTOMETRIC_MINISWHITE:
      return "min-is-white";
    case PHOTOMETRIC_MINISBLACK:
      return "min-is-black";
    case PHOTOMETRIC_RGB:
      return "RGB";
    case PHOTOMETRIC_PALETTE:
      return "palette";
    case PHOTOMETRIC_MASK:
      return "mask";
    case PHOTOMETRIC_SEPARATED:
      return "separated (CMYK)";
    case PHOTOMETRIC_YCBCR:
      return "YCbCr";
    case PHOTOMETRIC_CIELAB:
      return "CIE L*a*b*";
    case PHOTOMETRIC_ICCLAB:
      return "ICC L*a*b*";
    case PHOTOMETRIC_ITULAB:
      return "ITU L*a*b*";
    case PHOTOMETRIC_LOGL:
      return "LogL";
    case PHOTOMETRIC_LOGLUV:
      return "LogLuv";
    default:
      return "unknown";
  }
}

std::string PageFormat::describe() const {
  const char* f = sample_format == SAMPLEFORMAT_INT      ? "signed"
                  : sample_format == SAMPLEFORMAT_IEEEFP ? "float"
                                                         : "unsigned";
  return std::to_string(width) + " x " + std::to_string(height) + ", " + std::to_string(bits) +
         "-bit " + f + ", " + std::to_string(samples) + (samples == 1 ? " sample" : " samples");
}

std::uint64_t PageFormat::plane_bytes() const {
  std::uint64_t n = 0;
  if (!mul_ok(std::uint64_t(width), std::uint64_t(height), n) ||
      !mul_ok(n, voxel_bytes(out_type), n))
    return std::numeric_limits<std::uint64_t>::max();
  return n;
}

PageFormat read_page_format(const TiffFile& file, std::int64_t page) {
  TIFF* tif = file.tif();
  const std::string where = "page " + std::to_string(page) + ": ";
  PageFormat f;
  std::uint32_t w = 0, h = 0;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w) || !TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h))
    file.fail(where + "has no image size");
  if (w == 0 || h == 0)
    file.fail(where + "has an empty size (" + std::to_string(w) + " x " + std::to_string(h) + ")");
  f.width = w;
  f.height = h;
  std::uint16_t bps = 1, spp = 1, fmt = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  std::uint16_t photometric = 0, compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &fmt);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &photometric))
    photometric = spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  std::uint32_t subfile = 0;
  TIFFGetFieldDefaulted(tif, TIFFTAG_SUBFILETYPE, &subfile);
  std::uint16_t orientation = ORIENTATION_TOPLEFT;
  TIFFGetFieldDefaulted(tif, TIFFTAG_ORIENTATION, &orientation);
  f.orientation = orientation;
  f.bits = bps;
  f.samples = spp;
  f.sample_format = fmt == SAMPLEFORMAT_VOID ? SAMPLEFORMAT_UINT : fmt;
  f.photometric = photometric;
  f.compression = compression;
  f.planar_separate = planar == PLANARCONFIG_SEPARATE && spp > 1;
  f.subfile_type = subfile;

  if (spp == 0 || spp > 256)
    file.fail(where + "unsupported number of samples per pixel (" + std::to_string(spp) + ")");
  if (bps == 0 || bps > 64) file.fail(where + "unsupported BitsPerSample " + std::to_string(bps));
  if (!TIFFIsCODECConfigured(compression))
    file.fail(where + "compression " + std::to_string(compression) + " (" +
              compression_name(compression) + ") cannot be decoded by this libtiff");

  const std::string bits = std::to_string(bps) + "-bit ";
  switch (f.sample_format) {
    case SAMPLEFORMAT_UINT:
      if (bps <= 8)
        f.out_type = VoxelType::UInt8;
      else if (bps <= 16)
        f.out_type = VoxelType::UInt16;
      else if (bps <= 32)
        f.out_type = VoxelType::UInt32;
      else
        file.fail(where + "unsupported sample type: " + bits + "unsigned");
      break;
    case SAMPLEFORMAT_INT:
      if (bps == 8)
        f.out_type = VoxelType::Int8;
      else if (bps == 16)
        f.out_type = VoxelType::Int16;
      else if (bps == 32)
        f.out_type = VoxelType::Int32;
      else
        file.fail(where + "unsupported sample type: " + bits + "signed");
      break;
    case SAMPLEFORMAT_IEEEFP:
      if (bps == 16 || bps == 32 || bps == 64)
        f.out_type = VoxelType::Float32;
      else
        file.fail(where + "unsupported sample type: " + bits + "float");
      break;
    default:
      file.fail(where + "unsupported SampleFormat " + std::to_string(fmt) + " (complex)");
  }

  std::uint32_t depth = 1;
  TIFFGetFieldDefaulted(tif, TIFFTAG_IMAGEDEPTH, &depth);
  if (depth > 1)
    file.fail(where + "3-D pages (ImageDepth " + std::to_string(depth) + ") are not supported");
  f.tiled = TIFFIsTiled(tif) != 0;
  if (f.tiled) {
    std::uint32_t tw = 0, th = 0, td = 1;
    TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tw);
    TIFFGetField(tif, TIFFTAG_TILELENGTH, &th);
    TIFFGetFieldDefaulted(tif, TIFFTAG_TILEDEPTH, &td);
    if (tw == 0 || th == 0) file.fail(where + "tiled but with an empty tile size");
    if (td > 1)
      file.fail(where + "3-D tiles (TileDepth " + std::to_string(td) + ") are not supported");
    // Tiles may pad the image (to a multiple of 16, or a writer's fixed size), but a tile
    // far beyond the image is a damaged tag, not padding.
    auto absurd = [](std::uint64_t tile, std::uint64_t image) {
      return tile > 1024 && tile > 2 * ceil_div(image, 16) * 16;
    };
    if (absurd(tw, w) || absurd(th, h))
      file.fail(where + "tile size " + std::to_string(tw) + " x " + std::to_string(th) +
                " does not fit an image of " + std::to_string(w) + " x " + std::to_string(h));
    f.tile_width = tw;
    f.tile_height = th;
  } else {
    std::uint32_t rps = 0;
    TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &rps);
    f.rows_per_strip = std::min<std::int64_t>(rps == 0 ? f.height : std::int64_t(rps), f.height);
  }

  // Subsampled YCbCr and old-style JPEG are left to libtiff's RGBA interface, which knows
  // their colour conversions; everything else is decoded as stored samples.
  f.rgba_path = photometric == PHOTOMETRIC_YCBCR || compression == COMPRESSION_OJPEG;
  if (f.rgba_path) {
    char emsg[1024] = "";
    if (!TIFFRGBAImageOK(tif, emsg))
      file.fail(where + std::string(photometric_name(photometric)) +
                " image cannot be decoded: " + emsg);
    f.out_type = VoxelType::UInt8;
  }
  if (f.plane_bytes() == std::numeric_limits<std::uint64_t>::max())
    file.fail(where + "image size " + std::to_string(w) + " x " + std::to_string(h) + " overflows");
  return f;
}

std::uint64_t stored_plane_bytes(const PageFormat& fmt) {
  std::uint64_t rb = 0, n = 0;
  if (!row_bytes(std::uint64_t(fmt.width) * std::uint64_t(fmt.samples), fmt.bits, rb) ||
      !mul_ok(rb, std::uint64_t(fmt.height), n))
    return std::numeric_limits<std::uint64_t>::max();
  return n;
}

// ---------------------------------------------------------------------------------------
// Sample conversion

namespace {

enum class RawKind { U8, S8, U16, S16, U32, S32, F32, F64, F16, U24, Bits };

RawKind raw_kind(const PageFormat& f) {
  if (f.sample_format == SAMPLEFORMAT_IEEEFP)
    return f.bits == 16 ? RawKind::F16 : f.bits == 32 ? RawKind::F32 : RawKind::F64;
  if (f.sample_format == SAMPLEFORMAT_INT)
    return f.bits == 8 ? RawKind::S8 : f.bits == 16 ? RawKind::S16 : RawKind::S32;
  switch (f.bits) {
    case 8:
      return RawKind::U8;
    case 16:
      return RawKind::U16;
    case 24:
      return RawKind::U24;
    case 32:
      return RawKind::U32;
    default:
      return RawKind::Bits;
  }
}

float half_to_float(std::uint16_t h) {
  const int sign = (h >> 15) & 1, exp = (h >> 10) & 0x1F, mant = h & 0x3FF;
  float v;
  if (exp == 0)
    v = std::ldexp(float(mant), -24);
  else if (exp == 31)
    v = mant ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  else
    v = std::ldexp(float(mant | 0x400), exp - 25);
  return sign ? -v : v;
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// Element e of a decoded row (libtiff has already put whole-byte samples in host order;
// other bit depths stay packed most significant bit first).
double element(const std::uint8_t* row, std::int64_t e, RawKind k, int bits) {
  switch (k) {
    case RawKind::U8:
      return row[e];
    case RawKind::S8:
      return double(std::int8_t(row[e]));
    case RawKind::U16:
      return load<std::uint16_t>(row + 2 * e);
    case RawKind::S16:
      return load<std::int16_t>(row + 2 * e);
    case RawKind::U32:
      return load<std::uint32_t>(row + 4 * e);
    case RawKind::S32:
      return load<std::int32_t>(row + 4 * e);
    case RawKind::F32:
      return load<float>(row + 4 * e);
    case RawKind::F64:
      return load<double>(row + 8 * e);
    case RawKind::F16:
      return half_to_float(load<std::uint16_t>(row + 2 * e));
    case RawKind::U24: {
      const std::uint8_t* p = row + 3 * e;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
      return double((std::uint32_t(p[0]) << 16) | (std::uint32_t(p[1]) << 8) | p[2]);
#else
      return double(std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16));
#endif
    }
    case RawKind::Bits: {
      std::uint64_t bit = std::uint64_t(e) * std::uint64_t(bits);
      std::uint32_t v = 0;
      for (int i = 0; i < bits; ++i, ++bit)
        v = (v << 1) | ((row[bit >> 3] >> (7 - (bit & 7))) & 1u);
      return double(v);
    }
  }
  return 0.0;
}

template <typename Out>
Out to_out(double v) {
  if constexpr (std::is_floating_point_v<Out>) {
    return Out(v);
  } else {
    if (!(v >= double(std::numeric_limits<Out>::lowest())))
      return std::numeric_limits<Out>::lowest();
    if (v >= double(std::numeric_limits<Out>::max())) return std::numeric_limits<Out>::max();
    return Out(std::llround(v));
  }
}

// One row of `count` pixels into dst. `src[i]` is the buffer holding sample i's values for
// planar data, or src[0] the interleaved row for chunky data.
struct RowJob {
  const std::uint8_t* src[3] = {nullptr, nullptr, nullptr};
  bool planar = false;
  int spp = 1;  // samples interleaved in src[0] (chunky)
  RawKind kind = RawKind::U8;
  int bits = 8;
  SampleSelect sel;
};

template <typename Out>
void convert_row_typed(const RowJob& j, std::int64_t count, Out* dst) {
  if (!j.sel.luminance) {
    const std::uint8_t* row = j.src[0];
    const std::int64_t stride = j.planar ? 1 : j.spp;
    const std::int64_t first = j.planar ? 0 : j.sel.index;
    // Fast path: the stored type is the output type.
    constexpr bool is_u8 = std::is_same_v<Out, std::uint8_t>,
                   is_s8 = std::is_same_v<Out, std::int8_t>;
    constexpr bool is_u16 = std::is_same_v<Out, std::uint16_t>,
                   is_s16 = std::is_same_v<Out, std::int16_t>;
    constexpr bool is_u32 = std::is_same_v<Out, std::uint32_t>,
                   is_s32 = std::is_same_v<Out, std::int32_t>;
    constexpr bool is_f32 = std::is_same_v<Out, float>;
    const bool same = (is_u8 && j.kind == RawKind::U8) || (is_s8 && j.kind == RawKind::S8) ||
                      (is_u16 && j.kind == RawKind::U16) || (is_s16 && j.kind == RawKind::S16) ||
                      (is_u32 && j.kind == RawKind::U32) || (is_s32 && j.kind == RawKind::S32) ||
                      (is_f32 && j.kind == RawKind::F32);
    if (same) {
      if (stride == 1) {
        std::memcpy(dst, row, std::size_t(count) * sizeof(Out));
      } else {
        for (std::int64_t x = 0; x < count; ++x)
          dst[x] = load<Out>(row + std::size_t((x * stride + first)) * sizeof(Out));
      }
      return;
    }
    for (std::int64_t x = 0; x < count; ++x)
      dst[x] = to_out<Out>(element(row, x * stride + first, j.kind, j.bits));
    return;
  }
  static const double w[3] = {0.299, 0.587, 0.114};
  for (std::int64_t x = 0; x < count; ++x) {
    double l = 0.0;
    for (int s = 0; s < 3; ++s) {
      const double v = j.planar ? element(j.src[s], x, j.kind, j.bits)
                                : element(j.src[0], x * j.spp + s, j.kind, j.bits);
      l += w[s] * v;
    }
    dst[x] = to_out<Out>(l);
  }
}

void convert_row(const RowJob& j, VoxelType out, std::int64_t count, void* dst) {
  switch (out) {
    case VoxelType::UInt8:
      return convert_row_typed(j, count, static_cast<std::uint8_t*>(dst));
    case VoxelType::Int8:
      return convert_row_typed(j, count, static_cast<std::int8_t*>(dst));
    case VoxelType::UInt16:
      return convert_row_typed(j, count, static_cast<std::uint16_t*>(dst));
    case VoxelType::Int16:
      return convert_row_typed(j, count, static_cast<std::int16_t*>(dst));
    case VoxelType::UInt32:
      return convert_row_typed(j, count, static_cast<std::uint32_t*>(dst));
    case VoxelType::Int32:
      return convert_row_typed(j, count, static_cast<std::int32_t*>(dst));
    case VoxelType::Float32:
      return convert_row_typed(j, count, static_cast<float*>(dst));
  }
}

void check_selection(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel) {
  const int available = fmt.rgba_path ? std::min(fmt.samples, 4) : fmt.samples;
  if (sel.luminance && available < 3)
    file.fail("luminance needs 3 samples per pixel, the stack has " + std::to_string(fmt.samples));
  if (!sel.luminance && (sel.index < 0 || sel.index >= available))
    file.fail("sample " + std::to_string(sel.index) + " does not exist: pixels have " +
              std::to_string(available) + (available == 1 ? " sample" : " samples"));
}

// Planes (sample buffers) a planar page needs for the selection.
int planes_needed(const PageFormat& fmt, const SampleSelect& sel) {
  return fmt.planar_separate ? (sel.luminance ? 3 : 1) : 1;
}
int plane_sample(const SampleSelect& sel, int i) {
  return sel.luminance ? i : sel.index;
}

RowJob make_job(const PageFormat& fmt, const SampleSelect& sel) {
  RowJob j;
  j.planar = fmt.planar_separate;
  j.spp = fmt.planar_separate ? 1 : fmt.samples;
  j.kind = raw_kind(fmt);
  j.bits = fmt.bits;
  j.sel = sel;
  return j;
}

// Where a chunk's bytes lie, cut at the end of the file: what the file can really supply.
std::uint64_t chunk_bytes_in_file(const TiffFile& file, std::uint32_t chunk) {
  const std::uint64_t off = TIFFGetStrileOffset(file.tif(), chunk);
  const std::uint64_t count = TIFFGetStrileByteCount(file.tif(), chunk);
  if (off >= file.file_size()) return 0;
  return std::min(count, file.file_size() - off);
}

// Refuses a chunk that cannot decode to `need` bytes from what the file holds for it, before
// any buffer of that size exists.
void check_chunk_fillable(const TiffFile& file, const PageFormat& fmt, const char* kind,
                          std::uint32_t chunk, std::uint64_t need, std::uint64_t row_bytes) {
  const std::uint64_t off = TIFFGetStrileOffset(file.tif(), chunk);
  if (off < (file.bigtiff() ? 16u : 8u))
    file.fail(std::string(kind) + " " + std::to_string(chunk) + " of page " +
              std::to_string(file.current_page()) + " starts at byte " + std::to_string(off) +
              ", inside the TIFF header (its offset is missing or damaged)");
  const std::uint64_t have = chunk_bytes_in_file(file, chunk);
  const std::uint64_t ratio = max_decode_ratio(fmt.compression, row_bytes);
  std::uint64_t most = 0;
  if (!mul_ok(have, ratio, most)) return;
  if (need <= most) return;
  std::string msg = std::string(kind) + " " + std::to_string(chunk) + " of page " +
                    std::to_string(file.current_page()) + " holds " + std::to_string(have) +
                    " bytes in the file, " + std::to_string(need) + " needed";
  if (ratio > 1)
    msg += " (" + human_bytes(need) + " decoded; " + compression_name(fmt.compression) +
           " decodes at most " + std::to_string(ratio) + " bytes per stored byte)";
  file.fail(msg);
}

// A libtiff warning while decoding means the bytes are not what the file says.
void fail_on_decode_warning(const TiffFile& file, const char* kind, std::uint64_t chunk) {
  const auto& w = file.pending_warnings();
  if (w.empty()) return;
  file.fail(std::string("decoding ") + kind + " " + std::to_string(chunk) + " of page " +
            std::to_string(file.current_page()) + " gave a libtiff warning: " + w.front());
}

// The decoded samples are exactly the output voxels (one sample per pixel, or the chosen
// plane of planar data, in the output type): libtiff can decode straight into the volume.
bool decodes_in_place(const PageFormat& fmt, const SampleSelect& sel) {
  if (sel.luminance || (!fmt.planar_separate && fmt.samples != 1)) return false;
  switch (raw_kind(fmt)) {
    case RawKind::U8:
      return fmt.out_type == VoxelType::UInt8;
    case RawKind::S8:
      return fmt.out_type == VoxelType::Int8;
    case RawKind::U16:
      return fmt.out_type == VoxelType::UInt16;
    case RawKind::S16:
      return fmt.out_type == VoxelType::Int16;
    case RawKind::U32:
      return fmt.out_type == VoxelType::UInt32;
    case RawKind::S32:
      return fmt.out_type == VoxelType::Int32;
    case RawKind::F32:
      return fmt.out_type == VoxelType::Float32;
    default:
      return false;
  }
}

// Samples read raw from a file of the other byte order, put in host order.
void swab_to_host(const TiffFile& file, const PageFormat& fmt, std::uint8_t* raw,
                  std::uint64_t bytes) {
  if (!file.byte_swapped()) return;
  const tmsize_t n = tmsize_t(bytes / std::uint64_t((fmt.bits + 7) / 8));
  switch (fmt.bits) {
    case 16:
      TIFFSwabArrayOfShort(reinterpret_cast<std::uint16_t*>(raw), n);
      break;
    case 24:
      TIFFSwabArrayOfTriples(raw, n);
      break;
    case 32:
      TIFFSwabArrayOfLong(reinterpret_cast<std::uint32_t*>(raw), n);
      break;
    case 64:
      TIFFSwabArrayOfLong8(reinterpret_cast<std::uint64_t*>(raw), n);
      break;
    default:
      break;  // 8-bit and packed samples have no byte order
  }
}

// Uncompressed strips stored back to back hold the plane as one run of bytes (tifffile
// writes strips of a few rows: a 2048 x 2048 page in 1024 strips). Returns where it starts,
// or nullopt when the strips are not contiguous or libtiff would transform the bytes.
std::optional<std::uint64_t> contiguous_plane_start(const TiffFile& file, const PageFormat& fmt,
                                                    std::uint32_t first_strip, std::uint64_t rb,
                                                    std::uint64_t strips) {
  if (fmt.compression != COMPRESSION_NONE) return std::nullopt;
  std::uint16_t fill = FILLORDER_MSB2LSB;
  TIFFGetFieldDefaulted(file.tif(), TIFFTAG_FILLORDER, &fill);
  if (fill != FILLORDER_MSB2LSB) return std::nullopt;
  const std::uint64_t rps = std::uint64_t(fmt.rows_per_strip);
  const std::uint64_t start = TIFFGetStrileOffset(file.tif(), first_strip);
  std::uint64_t expect = start;
  for (std::uint64_t s = 0; s < strips; ++s) {
    const std::uint32_t strip = first_strip + std::uint32_t(s);
    if (TIFFGetStrileOffset(file.tif(), strip) != expect) return std::nullopt;
    expect += std::min<std::uint64_t>(rps, std::uint64_t(fmt.height) - s * rps) * rb;
  }
  if (expect > file.file_size()) return std::nullopt;
  return start;
}

void decode_strips(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel,
                   std::uint8_t* out, std::vector<std::uint8_t>& scratch, std::uint64_t max_bytes) {
  TIFF* tif = file.tif();
  const std::uint64_t ob = voxel_bytes(fmt.out_type);
  std::uint64_t rb = 0;
  const std::uint64_t row_samples =
      std::uint64_t(fmt.width) * (fmt.planar_separate ? 1u : unsigned(fmt.samples));
  if (!row_bytes(row_samples, fmt.bits, rb)) file.fail("row size overflows");
  const std::uint64_t lib_rb = std::uint64_t(TIFFScanlineSize64(tif));
  if (lib_rb != rb)
    file.fail("unexpected row size (" + std::to_string(lib_rb) + " bytes, expected " +
              std::to_string(rb) + ")");
  const std::uint64_t rps = std::uint64_t(fmt.rows_per_strip);
  std::uint64_t strip_bytes = 0;
  if (!mul_ok(rb, rps, strip_bytes)) file.fail("strip size overflows");
  const int np = planes_needed(fmt, sel);
  const std::uint64_t strips_per_plane = ceil_div(std::uint64_t(fmt.height), rps);
  const std::uint64_t strips_needed =
      strips_per_plane * (fmt.planar_separate ? unsigned(fmt.samples) : 1u);
  const std::uint64_t strips = TIFFNumberOfStrips(tif);
  if (strips < strips_needed)
    file.fail("has " + std::to_string(strips) + " strips, " + std::to_string(strips_needed) +
              " expected");
  auto strip_of = [&](std::uint64_t s, int i) {
    return std::uint32_t(
        s + (fmt.planar_separate ? std::uint64_t(plane_sample(sel, i)) * strips_per_plane : 0));
  };
  // Every strip is checked against the file before a buffer is sized for it.
  for (std::uint64_t s = 0; s < strips_per_plane; ++s) {
    const std::uint64_t nrows = std::min<std::uint64_t>(rps, std::uint64_t(fmt.height) - s * rps);
    for (int i = 0; i < np; ++i)
      check_chunk_fillable(file, fmt, "strip", strip_of(s, i), nrows * rb, rb);
  }
  const bool in_place = decodes_in_place(fmt, sel);
  if (in_place && strips_per_plane > 1) {
    if (const auto start = contiguous_plane_start(file, fmt, strip_of(0, 0), rb, strips_per_plane)) {
      const std::uint64_t bytes = rb * std::uint64_t(fmt.height);
      file.read_raw(*start, out, std::size_t(bytes));  // one read instead of one per strip
      swab_to_host(file, fmt, out, bytes);
      return;
    }
  }
  if (!in_place) {
    if (strip_bytes > max_bytes / std::uint64_t(np))
      file.fail("a strip needs " + human_bytes(strip_bytes) + ", over the memory limit of " +
                human_bytes(max_bytes));
    scratch.resize(std::size_t(strip_bytes) * std::size_t(np));
  }
  RowJob job = make_job(fmt, sel);
  for (std::uint64_t s = 0; s < strips_per_plane; ++s) {
    const std::uint64_t row0 = s * rps;
    const std::uint64_t nrows = std::min<std::uint64_t>(rps, std::uint64_t(fmt.height) - row0);
    const std::uint64_t need = nrows * rb;
    for (int i = 0; i < np; ++i) {
      const std::uint32_t strip = strip_of(s, i);
      std::uint8_t* buf = in_place ? out + row0 * rb
                                   : scratch.data() + std::size_t(i) * std::size_t(strip_bytes);
      const tmsize_t got = TIFFReadEncodedStrip(tif, strip, buf, tmsize_t(need));
      if (got < 0 || std::uint64_t(got) < need)
        file.fail("cannot decode strip " + std::to_string(strip) + " of page " +
                  std::to_string(file.current_page()));
      fail_on_decode_warning(file, "strip", strip);
      job.src[i] = buf;
    }
    if (in_place) continue;
    for (std::uint64_t r = 0; r < nrows; ++r) {
      RowJob rj = job;
      for (int i = 0; i < np; ++i) rj.src[i] = job.src[i] + r * rb;
      convert_row(rj, fmt.out_type, fmt.width, out + ((row0 + r) * std::uint64_t(fmt.width)) * ob);
    }
  }
}

void decode_tiles(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel,
                  std::uint8_t* out, std::vector<std::uint8_t>& scratch, std::uint64_t max_bytes) {
  TIFF* tif = file.tif();
  const std::uint64_t ob = voxel_bytes(fmt.out_type);
  const std::uint64_t tw = std::uint64_t(fmt.tile_width), th = std::uint64_t(fmt.tile_height);
  std::uint64_t trb = 0, tile_bytes = 0;
  if (!row_bytes(tw * (fmt.planar_separate ? 1u : unsigned(fmt.samples)), fmt.bits, trb) ||
      !mul_ok(trb, th, tile_bytes))
    file.fail("tile size overflows");
  if (std::uint64_t(TIFFTileRowSize64(tif)) != trb) file.fail("unexpected tile row size");
  const int np = planes_needed(fmt, sel);
  const std::uint64_t across = ceil_div(std::uint64_t(fmt.width), tw);
  const std::uint64_t down = ceil_div(std::uint64_t(fmt.height), th);
  const std::uint64_t needed = across * down * (fmt.planar_separate ? unsigned(fmt.samples) : 1u);
  if (std::uint64_t(TIFFNumberOfTiles(tif)) < needed)
    file.fail("has " + std::to_string(TIFFNumberOfTiles(tif)) + " tiles, " +
              std::to_string(needed) + " expected");
  auto tile_of = [&](std::uint64_t tx, std::uint64_t ty, int i) {
    const std::uint16_t sample = fmt.planar_separate ? std::uint16_t(plane_sample(sel, i)) : 0;
    return TIFFComputeTile(tif, std::uint32_t(tx * tw), std::uint32_t(ty * th), 0, sample);
  };
  // A tile decodes whole, padding included: each must be fillable from the file before a
  // tile buffer exists (a tile length of 553648160 rows is refused here, not allocated).
  for (std::uint64_t ty = 0; ty < down; ++ty)
    for (std::uint64_t tx = 0; tx < across; ++tx)
      for (int i = 0; i < np; ++i)
        check_chunk_fillable(file, fmt, "tile", tile_of(tx, ty, i), tile_bytes, trb);
  if (tile_bytes > max_bytes / std::uint64_t(np))
    file.fail("a tile needs " + human_bytes(tile_bytes) + ", over the memory limit of " +
              human_bytes(max_bytes));
  scratch.resize(std::size_t(tile_bytes) * std::size_t(np));
  RowJob job = make_job(fmt, sel);
  for (std::uint64_t ty = 0; ty < down; ++ty) {
    for (std::uint64_t tx = 0; tx < across; ++tx) {
      for (int i = 0; i < np; ++i) {
        const std::uint32_t tile = tile_of(tx, ty, i);
        std::uint8_t* buf = scratch.data() + std::size_t(i) * std::size_t(tile_bytes);
        const tmsize_t got = TIFFReadEncodedTile(tif, tile, buf, tmsize_t(tile_bytes));
        if (got < 0 || std::uint64_t(got) < tile_bytes)
          file.fail("cannot decode tile " + std::to_string(tile) + " of page " +
                    std::to_string(file.current_page()));
        fail_on_decode_warning(file, "tile", tile);
        job.src[i] = buf;
      }
      const std::uint64_t x0 = tx * tw, y0 = ty * th;
      const std::uint64_t vw = std::min<std::uint64_t>(tw, std::uint64_t(fmt.width) - x0);
      const std::uint64_t vh = std::min<std::uint64_t>(th, std::uint64_t(fmt.height) - y0);
      for (std::uint64_t r = 0; r < vh; ++r) {
        RowJob rj = job;
        for (int i = 0; i < np; ++i) rj.src[i] = job.src[i] + r * trb;
        convert_row(rj, fmt.out_type, std::int64_t(vw),
                    out + ((y0 + r) * std::uint64_t(fmt.width) + x0) * ob);
      }
    }
  }
}

void decode_rgba(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel,
                 std::uint8_t* out, std::uint64_t max_bytes) {
  const std::uint64_t n = std::uint64_t(fmt.width) * std::uint64_t(fmt.height);
  if (n > max_bytes / 4)
    file.fail("decoding this page needs " + human_bytes(n * 4) + ", over the memory limit of " +
              human_bytes(max_bytes));
  const std::uint64_t most = decodable_bytes(file);
  if (stored_plane_bytes(fmt) > most)
    file.fail("page " + std::to_string(file.current_page()) + " declares " +
              human_bytes(stored_plane_bytes(fmt)) + " of samples, its data decodes to at most " +
              human_bytes(most));
  std::vector<std::uint32_t> raster(std::size_t(n), 0u);
  if (!TIFFReadRGBAImageOriented(file.tif(), std::uint32_t(fmt.width), std::uint32_t(fmt.height),
                                 raster.data(), ORIENTATION_TOPLEFT, 1))
    file.fail("cannot decode page " + std::to_string(file.current_page()) + " (" +
              compression_name(fmt.compression) + ", " + photometric_name(fmt.photometric) + ")");
  fail_on_decode_warning(file, "page", std::uint64_t(file.current_page()));
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint32_t p = raster[std::size_t(i)];
    const std::uint8_t rgba[4] = {std::uint8_t(TIFFGetR(p)), std::uint8_t(TIFFGetG(p)),
                                  std::uint8_t(TIFFGetB(p)), std::uint8_t(TIFFGetA(p))};
    out[i] = sel.luminance
                 ? to_out<std::uint8_t>(0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2])
                 : rgba[sel.index];
  }
}

}  // namespace

void decode_page(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel, void* dst,
                 std::vector<std::uint8_t>& scratch, std::uint64_t max_bytes) {
  check_selection(file, fmt, sel);
  auto* out = static_cast<std::uint8_t*>(dst);
  if (fmt.rgba_path)
    decode_rgba(file, fmt, sel, out, max_bytes);
  else if (fmt.tiled)
    decode_tiles(file, fmt, sel, out, scratch, max_bytes);
  else
    decode_strips(file, fmt, sel, out, scratch, max_bytes);
}

void decode_contiguous_plane(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel,
                             std::uint64_t offset, void* dst, std::vector<std::uint8_t>& scratch) {
  check_selection(file, fmt, sel);
  const std::uint64_t bytes = stored_plane_bytes(fmt);
  std::uint64_t rb = 0;
  row_bytes(std::uint64_t(fmt.width) * unsigned(fmt.samples), fmt.bits, rb);
  // Samples stored as the output voxels are read straight into the destination.
  const bool in_place = decodes_in_place(fmt, sel);
  std::uint8_t* raw = static_cast<std::uint8_t*>(dst);
  if (!in_place) {
    scratch.resize(std::size_t(bytes));
    raw = scratch.data();
  }
  file.read_raw(offset, raw, std::size_t(bytes));
  swab_to_host(file, fmt, raw, bytes);
  if (in_place) return;
  RowJob job = make_job(fmt, sel);
  auto* out = static_cast<std::uint8_t*>(dst);
  const std::uint64_t ob = voxel_bytes(fmt.out_type);
  for (std::int64_t y = 0; y < fmt.height; ++y) {
    job.src[0] = scratch.data() + std::uint64_t(y) * rb;
    convert_row(job, fmt.out_type, fmt.width,
                out + std::uint64_t(y) * std::uint64_t(fmt.width) * ob);
  }
}

std::uint64_t decodable_bytes(const TiffFile& file) {
  TIFF* tif = file.tif();
  std::uint16_t compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
  const tmsize_t rb = TIFFIsTiled(tif) ? TIFFTileRowSize64(tif) : TIFFScanlineSize64(tif);
  const std::uint64_t row_bytes = rb > 0 ? std::uint64_t(rb) : 0;
  // TIFFNumberOfStrips counts strips of RowsPerStrip even in tiled files.
  const std::uint32_t chunks = TIFFIsTiled(tif) ? TIFFNumberOfTiles(tif) : TIFFNumberOfStrips(tif);
  std::uint64_t stored = 0;
  for (std::uint32_t c = 0; c < chunks; ++c) {
    stored += chunk_bytes_in_file(file, c);
    if (stored >= file.file_size()) break;  // chunks may overlap; the file is the bound
  }
  stored = std::min(stored, file.file_size());
  std::uint64_t most = 0;
  if (!mul_ok(stored, max_decode_ratio(compression, row_bytes), most))
    return std::numeric_limits<std::uint64_t>::max();
  return most;
}

void check_page_fillable(const TiffFile& file, std::int64_t page, const PageFormat& fmt) {
  const std::uint64_t need = stored_plane_bytes(fmt);
  const std::uint64_t most = file.page_decodable(page);
  if (need <= most) return;
  const std::string codec = fmt.compression == COMPRESSION_NONE
                                ? std::string("uncompressed")
                                : std::string(compression_name(fmt.compression));
  throw Error(file.path() + ": page " + std::to_string(page) + " declares " + fmt.describe() +
              " (" + human_bytes(need) + "), more than its " + codec +
              " data in the file decodes to (at most " + human_bytes(most) +
              "): the declared size is not in the file");
}

}  // namespace lfc::io::detail
