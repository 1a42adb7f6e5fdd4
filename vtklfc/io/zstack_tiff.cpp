// The libtiff wrapper: messages captured per file, open options, TiffFile (pages, directory
// walking, raw reads). The page format is in zstack_tiff_format.cpp, decoding in
// zstack_tiff_decode.cpp.
#include "vtklfc/io/zstack_tiff.h"

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>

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

}  // namespace lfc::io::detail
