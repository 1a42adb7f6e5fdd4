// Decoding a page into voxels: sample conversion, strips and tiles, and the checks that a
// page's declared size can be filled from the bytes the file holds before anything is
// allocated.
#include "vtklfc/io/zstack_tiff.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <type_traits>

#include <tiffio.h>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_tiff_bytes.h"

namespace lfc::io::detail {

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
