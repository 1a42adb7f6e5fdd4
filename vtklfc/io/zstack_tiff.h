// libtiff layer of the z-stack reader (internal): a read handle whose libtiff messages are
// captured instead of printed, the sample layout of one page, and decoding of one page's
// chosen sample (or luminance) into a typed scalar plane. Every size product is
// overflow-checked and every libtiff failure becomes an lfc::Error naming the file.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/core/volume.h"

struct tiff;  // libtiff's TIFF

namespace lfc::io::detail {

/// Messages libtiff reported on one handle. Warnings are kept (distinct texts, at most
/// kMaxKept) because some change what is decoded and must become errors, and every one
/// reaches the user as a note.
struct TiffMessages {
  static constexpr std::size_t kMaxKept = 32;
  std::string first_error;
  std::vector<std::string> warnings;  ///< distinct texts in the order first seen
  std::int64_t warning_count = 0;     ///< all warnings, repeats included
};

/// True for libtiff warnings after which libtiff decodes something other than what the
/// file says: a strip or tile position/size array it ignored, padded (it reads offset 0,
/// the header, as pixels) or replaced by an estimate from the image size, data it
/// discarded while decoding.
bool warning_changes_decoding(const std::string& warning);

/// Worst-case ratio of decoded to stored bytes for a compression scheme (1 for none): a
/// strip or tile of `stored` bytes cannot decode to more than stored * ratio, so larger
/// declared sizes are refused before anything is allocated. `row_bytes` matters for the
/// fax codecs, which code a whole unchanged row in one bit.
std::uint64_t max_decode_ratio(int compression, std::uint64_t row_bytes);

/// Options for TIFFOpenExt/TIFFFdOpenExt that send the handle's errors and warnings to
/// `sink` and bound libtiff's single allocations. Free with TIFFOpenOptionsFree.
void* make_open_options(TiffMessages* sink, std::uint64_t max_single_alloc);
void free_open_options(void* options);

/// A libtiff handle opened for reading. Errors and warnings libtiff reports on this handle
/// go to a per-handle buffer; lfc::Error messages include the first error.
class TiffFile {
 public:
  /// Opens `path`. Throws lfc::Error "<path>: <why>" (missing, permission, not a TIFF,
  /// libtiff refused the header or first directory).
  TiffFile(const std::string& path, std::uint64_t max_single_alloc);
  ~TiffFile();
  TiffFile(const TiffFile&) = delete;
  TiffFile& operator=(const TiffFile&) = delete;

  ::tiff* tif() const { return tif_; }
  const std::string& path() const { return path_; }
  std::uint64_t file_size() const { return file_size_; }
  bool bigtiff() const;
  bool byte_swapped() const;
  bool big_endian() const;

  /// First libtiff error since the last clear_messages(), as one line ("" if none).
  std::string first_error() const;
  std::int64_t warning_count() const;
  /// Warnings kept since the last take_warnings() (distinct texts); clears them.
  std::vector<std::string> take_warnings();
  /// Warnings kept since the last take_warnings() or clear_messages().
  const std::vector<std::string>& pending_warnings() const { return messages_->warnings; }
  void clear_messages();
  /// Throws lfc::Error("<path>: <what>[: <libtiff error>]").
  [[noreturn]] void fail(const std::string& what) const;

  /// Walks the main IFD chain from the first directory, at most `max_pages` pages, and
  /// remembers where each page starts. Returns the count; `stop_reason` tells why the chain
  /// ended early (libtiff error, loop, limit) or stays empty when it ended normally.
  /// Warnings libtiff gave while reading each page's directory are kept per page
  /// (page_warnings).
  std::int64_t count_pages(std::int64_t max_pages, std::string& stop_reason);
  /// After count_pages: libtiff's error when the chain ended at an IFD whose tags are
  /// broken (a damaged page, not a missing one); empty otherwise.
  const std::string& damaged_page() const { return damaged_page_; }
  std::int64_t pages() const { return std::int64_t(offsets_.size()); }
  /// Warnings libtiff gave reading page `index`'s directory during count_pages.
  const std::vector<std::string>& page_warnings(std::int64_t index) const;
  /// Upper bound on what page `index`'s strips or tiles can decode to (decodable_bytes),
  /// recorded during count_pages; for page 0 also without it.
  std::uint64_t page_decodable(std::int64_t index) const;
  /// Takes the page chain of `other` (the same file opened earlier) instead of walking it.
  void adopt_pages(const TiffFile& other);
  /// Makes page `index` (0-based, < pages()) the current directory.
  void go_to_page(std::int64_t index);
  std::int64_t current_page() const { return current_; }

  /// Reads `bytes` at `offset` straight from the file (ImageJ contiguous planes).
  void read_raw(std::uint64_t offset, void* dst, std::size_t bytes) const;

  using Messages = TiffMessages;

 private:
  std::string path_;
  ::tiff* tif_ = nullptr;
  std::unique_ptr<Messages> messages_;
  std::uint64_t file_size_ = 0;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::vector<std::string>> page_warnings_;
  std::vector<std::uint64_t> decodable_;
  std::string damaged_page_;
  std::int64_t current_ = 0;
};

/// Upper bound on the bytes the current directory's strips or tiles can decode to: each
/// chunk's byte count, cut at the end of the file, times the codec's worst-case ratio
/// (saturating). A page declaring more pixels than this cannot be filled by the file.
std::uint64_t decodable_bytes(const TiffFile& file);

/// Sample layout of one page, and how it decodes.
struct PageFormat {
  std::int64_t width = 0, height = 0;
  int bits = 0;           ///< BitsPerSample
  int samples = 1;        ///< SamplesPerPixel
  int sample_format = 1;  ///< 1 unsigned, 2 signed, 3 float (libtiff SAMPLEFORMAT_*)
  int photometric = 1;
  int compression = 1;
  bool planar_separate = false;
  bool tiled = false;
  std::int64_t tile_width = 0, tile_height = 0;
  std::int64_t rows_per_strip = 0;
  std::uint32_t subfile_type = 0;
  int orientation = 1;     ///< TIFF Orientation (1: top-left; others are not applied)
  bool rgba_path = false;  ///< decoded through libtiff's RGBA interface (YCbCr, OJPEG)
  VoxelType out_type = VoxelType::UInt8;

  /// Same sample layout (size, bits, samples, format): pages of one stack must agree.
  bool same_samples(const PageFormat& o) const {
    return width == o.width && height == o.height && bits == o.bits && samples == o.samples &&
           sample_format == o.sample_format;
  }
  /// "256 x 256, 16-bit unsigned, 1 sample"
  std::string describe() const;
  /// Bytes of one decoded plane of out_type.
  std::uint64_t plane_bytes() const;
};

/// Reads the current directory's layout. Throws lfc::Error for layouts the reader does not
/// support (naming the page).
PageFormat read_page_format(const TiffFile& file, std::int64_t page);

const char* compression_name(int compression);
const char* photometric_name(int photometric);

/// Which scalar to take from each pixel.
struct SampleSelect {
  bool luminance = false;
  int index = 0;
};

/// Decodes the current page's selected sample into dst (width * height voxels of
/// fmt.out_type). `scratch` is reused between calls. `max_bytes` bounds the scratch buffers.
void decode_page(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel, void* dst,
                 std::vector<std::uint8_t>& scratch, std::uint64_t max_bytes);

/// Decodes an uncompressed chunky plane stored at `offset` (ImageJ's contiguous layout).
void decode_contiguous_plane(const TiffFile& file, const PageFormat& fmt, const SampleSelect& sel,
                             std::uint64_t offset, void* dst, std::vector<std::uint8_t>& scratch);

/// Bytes of one stored (undecoded) uncompressed chunky plane.
std::uint64_t stored_plane_bytes(const PageFormat& fmt);

/// Refuses (lfc::Error naming the file and page) a page whose strips or tiles cannot hold
/// `fmt`'s pixels: the declared size is beyond what the file's bytes decode to.
void check_page_fillable(const TiffFile& file, std::int64_t page, const PageFormat& fmt);

/// "1.5 GiB", "300 MiB", "12 KiB", "17 bytes".
std::string human_bytes(std::uint64_t bytes);

}  // namespace lfc::io::detail
