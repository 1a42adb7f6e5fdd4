// The reader across the layouts and codecs libtiff writes: every sample type, 1 or 3 samples
// per pixel, chunky or planar, strips or tiles, both byte orders, and each lossless codec
// (with predictors), checked voxel for voxel against the written data; JPEG (YCbCr) within
// its loss; a decompression bomb refused by the memory limit, and read when allowed.
#include <tiffio.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/io/scratch_dir.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

struct Layout {
  VoxelType type = VoxelType::UInt16;
  int samples = 1;
  bool planar = false;
  bool tiled = false;
  bool big_endian = false;
  int compression = COMPRESSION_NONE;
  int predictor = PREDICTOR_NONE;
  bool smooth = false;

  std::string name() const {
    std::string n = std::string(to_string(type)) + "_s" + std::to_string(samples) +
                    (planar ? "_planar" : "") + (tiled ? "_tiled" : "") +
                    (big_endian ? "_be" : "_le") + "_c" + std::to_string(compression) + "_p" +
                    std::to_string(predictor);
    return n;
  }
};

constexpr std::uint32_t kW = 37, kH = 29, kPages = 3;

// Value of sample s at (x, y, page): distinct, covering negative values for signed types.
double source_value(VoxelType t, std::uint32_t x, std::uint32_t y, std::uint32_t z, int s,
                    bool smooth = false) {
  if (smooth)  // for JPEG: low frequencies, which survive its chroma subsampling
    return std::round(128 + 50 * std::sin(0.21 * x + s) * std::cos(0.17 * y + 0.5 * z) + 20 * s);
  const double base = double((x * 7 + y * 13 + z * 29 + s * 31) % 97);
  switch (t) {
    case VoxelType::UInt8:
      return base * 2;
    case VoxelType::Int8:
      return base - 48;
    case VoxelType::UInt16:
      return base * 600 + x;
    case VoxelType::Int16:
      return base * 300 - 14000 + y;
    case VoxelType::UInt32:
      return base * 40000000.0 + x;
    case VoxelType::Int32:
      return base * 20000000.0 - 900000000.0 + y;
    case VoxelType::Float32:
      return (base - 40.5) * 0.125 + x * 1e-3;
  }
  return 0;
}

template <typename T>
void put(std::vector<std::uint8_t>& buf, std::size_t i, double v) {
  const T t = T(v);
  std::memcpy(buf.data() + i * sizeof(T), &t, sizeof(T));
}

void put_value(VoxelType t, std::vector<std::uint8_t>& buf, std::size_t i, double v) {
  switch (t) {
    case VoxelType::UInt8:
      return put<std::uint8_t>(buf, i, v);
    case VoxelType::Int8:
      return put<std::int8_t>(buf, i, v);
    case VoxelType::UInt16:
      return put<std::uint16_t>(buf, i, v);
    case VoxelType::Int16:
      return put<std::int16_t>(buf, i, v);
    case VoxelType::UInt32:
      return put<std::uint32_t>(buf, i, v);
    case VoxelType::Int32:
      return put<std::int32_t>(buf, i, v);
    case VoxelType::Float32:
      return put<float>(buf, i, v);
  }
}

fs::path write_with_libtiff(const Layout& L) {
  const fs::path dir = testing::scratch_dir("lfc_zstack_codec");
  fs::create_directories(dir);
  const fs::path path = dir / (L.name() + ".tif");
  TIFF* tif = TIFFOpen(path.c_str(), L.big_endian ? "wb" : "wl");
  EXPECT_NE(tif, nullptr);
  const int bits = int(voxel_bytes(L.type) * 8);
  const int fmt =
      L.type == VoxelType::Float32 ? SAMPLEFORMAT_IEEEFP
      : (L.type == VoxelType::Int8 || L.type == VoxelType::Int16 || L.type == VoxelType::Int32)
          ? SAMPLEFORMAT_INT
          : SAMPLEFORMAT_UINT;
  const bool jpeg = L.compression == COMPRESSION_JPEG;
  for (std::uint32_t z = 0; z < kPages; ++z) {
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, kW);
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, kH);
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, bits);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, L.samples);
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, fmt);
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, L.planar ? PLANARCONFIG_SEPARATE : PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_COMPRESSION, L.compression);
    if (L.predictor != PREDICTOR_NONE) TIFFSetField(tif, TIFFTAG_PREDICTOR, L.predictor);
    if (jpeg) {
      TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_YCBCR);
      TIFFSetField(tif, TIFFTAG_JPEGCOLORMODE, JPEGCOLORMODE_RGB);
      TIFFSetField(tif, TIFFTAG_JPEGQUALITY, 95);
    } else {
      TIFFSetField(tif, TIFFTAG_PHOTOMETRIC,
                   L.samples >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
    }
    const int planes = L.planar ? L.samples : 1, per = L.planar ? 1 : L.samples;
    const std::size_t vb = voxel_bytes(L.type);
    if (L.tiled) {
      TIFFSetField(tif, TIFFTAG_TILEWIDTH, 16);
      TIFFSetField(tif, TIFFTAG_TILELENGTH, 16);
      std::vector<std::uint8_t> tile(16 * 16 * std::size_t(per) * vb);
      for (int p = 0; p < planes; ++p)
        for (std::uint32_t ty = 0; ty < kH; ty += 16)
          for (std::uint32_t tx = 0; tx < kW; tx += 16) {
            std::fill(tile.begin(), tile.end(), std::uint8_t(0));
            for (std::uint32_t y = 0; y < 16; ++y)
              for (std::uint32_t x = 0; x < 16; ++x)
                for (int s = 0; s < per; ++s) {
                  const std::uint32_t gx = std::min(kW - 1, tx + x), gy = std::min(kH - 1, ty + y);
                  put_value(L.type, tile, (y * 16 + x) * std::size_t(per) + std::size_t(s),
                            source_value(L.type, gx, gy, z, L.planar ? p : s, L.smooth));
                }
            EXPECT_GE(TIFFWriteTile(tif, tile.data(), tx, ty, 0, std::uint16_t(p)), 0);
          }
    } else {
      TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, jpeg ? 16 : 5);
      std::vector<std::uint8_t> row(kW * std::size_t(per) * vb);
      for (int p = 0; p < planes; ++p)
        for (std::uint32_t y = 0; y < kH; ++y) {
          for (std::uint32_t x = 0; x < kW; ++x)
            for (int s = 0; s < per; ++s)
              put_value(L.type, row, x * std::size_t(per) + std::size_t(s),
                        source_value(L.type, x, y, z, L.planar ? p : s, L.smooth));
          EXPECT_GE(TIFFWriteScanline(tif, row.data(), y, std::uint16_t(p)), 0);
        }
    }
    EXPECT_TRUE(TIFFWriteDirectory(tif));
  }
  TIFFClose(tif);
  return path;
}

void check_layout(const Layout& L) {
  SCOPED_TRACE(L.name());
  const fs::path path = write_with_libtiff(L);
  const StackInfo info = probe_stack(path.string());
  EXPECT_EQ(info.nx, kW);
  EXPECT_EQ(info.ny, kH);
  EXPECT_EQ(info.nz, kPages);
  EXPECT_EQ(info.type, L.type);
  EXPECT_EQ(info.samples_per_pixel, L.samples);
  EXPECT_EQ(info.tiled, L.tiled);
  EXPECT_EQ(info.planar_separate, L.planar && L.samples > 1);
  EXPECT_EQ(info.big_endian, L.big_endian);
  const bool lossy = L.compression == COMPRESSION_JPEG;
  std::vector<int> selections;
  for (int s = 0; s < L.samples; ++s) selections.push_back(s);
  if (L.samples >= 3) selections.push_back(-1);  // luminance
  for (int sel : selections) {
    ReadOptions o;
    if (sel < 0)
      o.sample_choice = SampleChoice::Luminance;
    else
      o.sample = sel;
    const VolumePtr v = read_stack(path.string(), o);
    ASSERT_EQ(v->type(), L.type);
    double worst = 0.0, sum = 0.0;
    for (std::uint32_t z = 0; z < kPages; ++z)
      for (std::uint32_t y = 0; y < kH; ++y)
        for (std::uint32_t x = 0; x < kW; ++x) {
          double want;
          if (sel >= 0) {
            want = source_value(L.type, x, y, z, sel, L.smooth);
          } else {
            want = 0.299 * source_value(L.type, x, y, z, 0, L.smooth) +
                   0.587 * source_value(L.type, x, y, z, 1, L.smooth) +
                   0.114 * source_value(L.type, x, y, z, 2, L.smooth);
            if (L.type != VoxelType::Float32) want = std::round(want);
          }
          if (L.type == VoxelType::Float32) want = double(float(want));
          const double got = v->value(x, y, z);
          worst = std::max(worst, std::abs(got - want));
          sum += std::abs(got - want);
          if (!lossy && sel >= 0) {
            ASSERT_EQ(got, want) << "x" << x << " y" << y << " z" << z << " sample " << sel;
          }
        }
    if (lossy) {
      EXPECT_LT(sum / double(kW * kH * kPages), 3.0)
          << "JPEG mean error too large for sample " << sel;
      EXPECT_LT(worst, 24.0) << "JPEG error too large for sample " << sel;
    } else if (sel < 0) {
      // Luminance of float data is computed in double then stored as float.
      EXPECT_LE(worst, L.type == VoxelType::Float32 ? 1e-3 : 0.0) << "luminance";
    }
  }
  fs::remove(path);
}

TEST(ZStackCodecs, EverySampleTypeInBothByteOrders) {
  for (VoxelType t : {VoxelType::UInt8, VoxelType::Int8, VoxelType::UInt16, VoxelType::Int16,
                      VoxelType::UInt32, VoxelType::Int32, VoxelType::Float32})
    for (bool be : {false, true})
      for (bool tiled : {false, true}) {
        Layout L;
        L.type = t;
        L.big_endian = be;
        L.tiled = tiled;
        check_layout(L);
      }
}

TEST(ZStackCodecs, ChunkyAndPlanarRgbStripsAndTiles) {
  for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32})
    for (bool planar : {false, true})
      for (bool tiled : {false, true})
        for (bool be : {false, true}) {
          Layout L;
          L.type = t;
          L.samples = 3;
          L.planar = planar;
          L.tiled = tiled;
          L.big_endian = be;
          check_layout(L);
        }
}

TEST(ZStackCodecs, LosslessCodecsWithPredictors) {
  struct C {
    int compression, predictor;
  };
  const C codecs[] = {{COMPRESSION_LZW, PREDICTOR_NONE},
                      {COMPRESSION_LZW, PREDICTOR_HORIZONTAL},
                      {COMPRESSION_ADOBE_DEFLATE, PREDICTOR_HORIZONTAL},
                      {COMPRESSION_PACKBITS, PREDICTOR_NONE},
                      {COMPRESSION_ZSTD, PREDICTOR_HORIZONTAL},
                      {COMPRESSION_LZMA, PREDICTOR_NONE}};
  for (const C& c : codecs) {
    if (!TIFFIsCODECConfigured(std::uint16_t(c.compression))) continue;
    for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16, VoxelType::Float32})
      for (int spp : {1, 3})
        for (bool tiled : {false, true}) {
          Layout L;
          L.type = t;
          L.samples = spp;
          L.tiled = tiled;
          L.compression = c.compression;
          L.predictor = c.predictor;
          if (t == VoxelType::Float32 && c.predictor == PREDICTOR_HORIZONTAL)
            L.predictor = PREDICTOR_FLOATINGPOINT;
          // libtiff 4.5.0 writes the floating-point predictor's byte planes least significant
          // first in big-endian files, where its own reader (like TIFF Technote 3) expects
          // most significant first: that combination is not a valid file to test against.
          L.big_endian = spp == 3 && L.predictor != PREDICTOR_FLOATINGPOINT;
          check_layout(L);
        }
  }
}

TEST(ZStackCodecs, JpegYCbCrDecodesWithinItsLoss) {
  if (!TIFFIsCODECConfigured(COMPRESSION_JPEG)) GTEST_SKIP() << "libtiff without JPEG";
  for (bool tiled : {false, true}) {
    Layout L;
    L.type = VoxelType::UInt8;
    L.samples = 3;
    L.tiled = tiled;
    L.compression = COMPRESSION_JPEG;
    L.smooth = true;
    check_layout(L);
  }
}

TEST(ZStackCodecs, DecompressionBombIsBoundedByTheMemoryLimit) {
  // 8192 x 8192 zeros: 64 MiB of voxels in a file of a few hundred KiB.
  const fs::path path = testing::scratch_dir("lfc_zstack_codec") / "bomb.tif";
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(tif, nullptr);
  const std::uint32_t n = 8192;
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, n);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, n);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 8);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, n);  // one 64 MiB strip
  std::vector<std::uint8_t> zeros(std::size_t(n) * n, 0);
  ASSERT_GE(TIFFWriteEncodedStrip(tif, 0, zeros.data(), tmsize_t(zeros.size())), 0);
  TIFFClose(tif);
  std::printf("[bomb] %llu bytes on disk for %zu bytes of voxels\n",
              static_cast<unsigned long long>(fs::file_size(path)), zeros.size());
  ReadOptions o;
  o.memory_limit = 32u << 20;
  try {
    read_stack(path.string(), o);
    ADD_FAILURE() << "bomb read under a 32 MiB limit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("over the memory limit of 32.0 MiB"), std::string::npos)
        << e.what();
  }
  o.memory_limit = 512u << 20;
  const VolumePtr v = read_stack(path.string(), o);
  EXPECT_EQ(v->value_range().max, 0.0);
  fs::remove(path);
}

}  // namespace
}  // namespace lfc::io
