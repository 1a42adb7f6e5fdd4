// A TIFF page's format (read_page_format) and the names of its codes.
#include "vtklfc/io/zstack_tiff.h"

#include <algorithm>
#include <limits>

#include <tiffio.h>

#include "vtklfc/io/zstack_tiff_bytes.h"

namespace lfc::io::detail {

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

}  // namespace lfc::io::detail
