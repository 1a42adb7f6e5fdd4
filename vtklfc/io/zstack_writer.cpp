#include "vtklfc/io/zstack_writer.h"

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

#include <unistd.h>

#include <tiffio.h>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_metadata.h"
#include "vtklfc/io/zstack_tiff.h"

namespace lfc::io {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> temp_counter{0};

std::string real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// ImageJ's own name for micron keeps files readable by old ImageJ versions.
std::string imagej_unit(const std::string& unit) {
  const auto f = detail::micron_per_unit(unit);
  if (f && *f == 1.0) return "micron";
  std::string out;
  for (unsigned char c : unit) {
    if (c < 0x80 && c >= 0x20 && c != '\n' && c != '=') out += char(c);
  }
  return out;
}

}  // namespace

struct ZStackWriter::Impl {
  std::string path, temp;
  std::int64_t nx = 0, ny = 0, nz = 0;
  VoxelType type = VoxelType::UInt16;
  WriteOptions opt;
  detail::TiffMessages messages;
  TIFF* tif = nullptr;
  bool big = false;
  std::int64_t written = 0;
  std::string desc;
  std::int64_t rows_per_strip = 1;

  [[noreturn]] void fail(const std::string& what) {
    std::string msg = path + ": " + what;
    if (!messages.first_error.empty()) msg += " (libtiff: " + messages.first_error + ")";
    throw Error(msg);
  }

  void abandon() {
    if (tif) {
      TIFFClose(tif);
      tif = nullptr;
    }
    if (!temp.empty()) std::remove(temp.c_str());
    temp.clear();
  }
};

ZStackWriter::ZStackWriter(const std::string& path, std::int64_t nx, std::int64_t ny,
                           std::int64_t nz, VoxelType type, const WriteOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.nx = nx;
  m.ny = ny;
  m.nz = nz;
  m.type = type;
  m.opt = options;
  if (nx <= 0 || ny <= 0 || nz <= 0 || nx > 0xFFFFFFFFll || ny > 0xFFFFFFFFll)
    throw Error(path + ": cannot write a stack of " + std::to_string(nx) + " x " +
                std::to_string(ny) + " x " + std::to_string(nz) + " voxels");
  if (type != VoxelType::UInt8 && type != VoxelType::UInt16 && type != VoxelType::Float32)
    throw Error(path + ": the stack writer writes uint8, uint16 or float32, not " +
                to_string(type));
  if (options.tile_size < 0 || options.tile_size % 16 != 0)
    throw Error(path + ": tile size must be a multiple of 16");

  const std::uint64_t vb = voxel_bytes(type);
  std::uint64_t slice = 0, data = 0;
  if (__builtin_mul_overflow(std::uint64_t(nx) * std::uint64_t(ny), vb, &slice) ||
      __builtin_mul_overflow(slice, std::uint64_t(nz), &data))
    throw Error(path + ": stack size overflows");
  // Strips of about 256 KiB: small enough to stream, few enough to keep the IFDs short.
  const std::uint64_t row = std::uint64_t(nx) * vb;
  m.rows_per_strip = std::int64_t(
      std::max<std::uint64_t>(1, std::min<std::uint64_t>(std::uint64_t(ny), (256u << 10) / row)));
  const std::uint64_t chunks =
      options.tile_size > 0 ? std::uint64_t((nx + options.tile_size - 1) / options.tile_size) *
                                  std::uint64_t((ny + options.tile_size - 1) / options.tile_size)
                            : std::uint64_t((ny + m.rows_per_strip - 1) / m.rows_per_strip);
  // Upper bound of the classic-TIFF size: data (compression only shrinks it... nearly:
  // deflate's worst case adds 0.1 %), IFDs, strip tables and the description.
  const std::uint64_t per_page = 16 * 12 + 16 + chunks * 8 + 64;
  const std::uint64_t estimate = 8 + data + data / 512 + std::uint64_t(nz) * per_page + 4096;
  m.big = estimate > options.bigtiff_threshold;
  // Refuse at once what the file system cannot hold, rather than fail when it is full,
  // hours of writing later. Uncompressed only: a compressed stack's size is unknown.
  if (options.compression == TiffCompression::None) {
    std::error_code ec;
    const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : ".";
    const fs::space_info room = fs::space(dir, ec);
    const std::uint64_t needed = data + std::uint64_t(nz) * per_page;
    if (!ec && needed > room.available)
      throw Error(path + ": the stack needs " + detail::human_bytes(needed) +
                  ", and the file system holding it has " + detail::human_bytes(room.available) +
                  " free");
  }

  // ImageJ description (what ImageJ itself writes for a plain z-stack).
  std::string d = "ImageJ=1.11a\nimages=" + std::to_string(nz) + "\n";
  if (nz > 1) d += "slices=" + std::to_string(nz) + "\n";
  const std::string unit = imagej_unit(options.unit);
  const bool calibrated = !unit.empty() && unit != "pixel";
  if (calibrated) d += "unit=" + unit + "\n";
  if (nz > 1) d += "spacing=" + real(options.spacing.z) + "\n";
  d += "loop=false\n";
  if (options.display_range)
    d += "min=" + real(options.display_min) + "\nmax=" + real(options.display_max) + "\n";
  m.desc = d;

  for (int a = 0; a < 3; ++a)
    if (!(options.spacing[a] > 0.0) || !std::isfinite(options.spacing[a]))
      throw Error(path + ": spacing must be positive and finite");

  m.temp =
      path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(temp_counter.fetch_add(1));
  std::string mode = "w";
  if (m.big) mode += "8";
  mode += options.big_endian ? "b" : "l";
  void* opts = detail::make_open_options(&m.messages, std::uint64_t(1) << 31);
  errno = 0;
  m.tif = TIFFOpenExt(m.temp.c_str(), mode.c_str(), static_cast<TIFFOpenOptions*>(opts));
  detail::free_open_options(opts);
  if (!m.tif) {
    const int saved = errno;
    std::string why = saved ? std::strerror(saved) : m.messages.first_error;
    std::remove(m.temp.c_str());
    m.temp.clear();
    throw Error(path + ": cannot create file: " + why);
  }
}

ZStackWriter::~ZStackWriter() {
  if (impl_) impl_->abandon();
}

bool ZStackWriter::bigtiff() const {
  return impl_->big;
}
std::int64_t ZStackWriter::slices_written() const {
  return impl_->written;
}
std::string ZStackWriter::description() const {
  return impl_->desc;
}

void ZStackWriter::write_slice(const void* voxels) {
  Impl& m = *impl_;
  if (!m.tif) throw Error(m.path + ": the writer is closed");
  if (m.written >= m.nz)
    throw Error(m.path + ": more slices than the " + std::to_string(m.nz) + " declared");
  TIFF* tif = m.tif;
  const std::uint16_t bits = std::uint16_t(voxel_bytes(m.type) * 8);
  TIFFSetField(tif, TIFFTAG_SUBFILETYPE, 0);
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, std::uint32_t(m.nx));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, std::uint32_t(m.ny));
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, std::uint16_t(1));
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT,
               m.type == VoxelType::Float32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  int comp = COMPRESSION_NONE;
  switch (m.opt.compression) {
    case TiffCompression::None:
      comp = COMPRESSION_NONE;
      break;
    case TiffCompression::Deflate:
      comp = COMPRESSION_ADOBE_DEFLATE;
      break;
    case TiffCompression::LZW:
      comp = COMPRESSION_LZW;
      break;
    case TiffCompression::PackBits:
      comp = COMPRESSION_PACKBITS;
      break;
  }
  TIFFSetField(tif, TIFFTAG_COMPRESSION, comp);
  if (comp == COMPRESSION_ADOBE_DEFLATE || comp == COMPRESSION_LZW)
    TIFFSetField(tif, TIFFTAG_PREDICTOR,
                 m.type == VoxelType::Float32 ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL);
  TIFFSetField(tif, TIFFTAG_XRESOLUTION, float(1.0 / m.opt.spacing.x));
  TIFFSetField(tif, TIFFTAG_YRESOLUTION, float(1.0 / m.opt.spacing.y));
  TIFFSetField(tif, TIFFTAG_RESOLUTIONUNIT, RESUNIT_NONE);
  TIFFSetField(tif, TIFFTAG_SOFTWARE, "lfcvr");
  if (m.written == 0) TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, m.desc.c_str());

  const std::size_t vb = voxel_bytes(m.type);
  const auto* src = static_cast<const std::uint8_t*>(voxels);
  if (m.opt.tile_size > 0) {
    const std::uint32_t t = std::uint32_t(m.opt.tile_size);
    TIFFSetField(tif, TIFFTAG_TILEWIDTH, t);
    TIFFSetField(tif, TIFFTAG_TILELENGTH, t);
    std::vector<std::uint8_t> tile(std::size_t(t) * t * vb);
    for (std::int64_t y0 = 0; y0 < m.ny; y0 += t) {
      for (std::int64_t x0 = 0; x0 < m.nx; x0 += t) {
        std::fill(tile.begin(), tile.end(), std::uint8_t(0));
        const std::int64_t vw = std::min<std::int64_t>(t, m.nx - x0),
                           vh = std::min<std::int64_t>(t, m.ny - y0);
        for (std::int64_t r = 0; r < vh; ++r)
          std::memcpy(tile.data() + std::size_t(r) * t * vb,
                      src + (std::size_t(y0 + r) * std::size_t(m.nx) + std::size_t(x0)) * vb,
                      std::size_t(vw) * vb);
        const std::uint32_t idx = TIFFComputeTile(tif, std::uint32_t(x0), std::uint32_t(y0), 0, 0);
        if (TIFFWriteEncodedTile(tif, idx, tile.data(), tmsize_t(tile.size())) < 0)
          m.fail("write failed");
      }
    }
  } else {
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, std::uint32_t(m.rows_per_strip));
    const std::size_t row = std::size_t(m.nx) * vb;
    std::uint32_t strip = 0;
    for (std::int64_t y0 = 0; y0 < m.ny; y0 += m.rows_per_strip, ++strip) {
      const std::int64_t rows = std::min(m.rows_per_strip, m.ny - y0);
      // libtiff may modify the buffer in place when encoding (predictor): give it a copy.
      std::vector<std::uint8_t> buf(src + std::size_t(y0) * row,
                                    src + std::size_t(y0 + rows) * row);
      if (TIFFWriteEncodedStrip(tif, strip, buf.data(), tmsize_t(buf.size())) < 0)
        m.fail("write failed");
    }
  }
  if (!TIFFWriteDirectory(tif)) m.fail("write failed");
  ++m.written;
}

void ZStackWriter::commit() {
  Impl& m = *impl_;
  if (!m.tif) throw Error(m.path + ": the writer is closed");
  if (m.written != m.nz)
    throw Error(m.path + ": " + std::to_string(m.written) + " of " + std::to_string(m.nz) +
                " slices written");
  const bool flushed = TIFFFlush(m.tif) != 0;
  const bool synced = flushed && ::fsync(TIFFFileno(m.tif)) == 0;
  TIFFClose(m.tif);
  m.tif = nullptr;
  if (!flushed || !synced) {
    std::remove(m.temp.c_str());
    m.temp.clear();
    m.fail("write failed");
  }
  if (std::rename(m.temp.c_str(), m.path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(m.temp.c_str());
    m.temp.clear();
    throw Error(m.path + ": cannot rename into place: " + why);
  }
  m.temp.clear();
}

void write_stack(const std::string& path, const Volume& volume, WriteOptions options) {
  const VolumeGrid& g = volume.grid();
  if (options.unit == "pixel") {
    options.unit = g.unit;
    options.spacing = g.spacing;
  }
  ZStackWriter w(path, g.nx, g.ny, g.nz, volume.type(), options);
  for (std::int64_t z = 0; z < g.nz; ++z) w.write_slice(volume.slice(z));
  w.commit();
}

}  // namespace lfc::io
