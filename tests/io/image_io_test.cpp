#include "vtklfc/io/image_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc::io {

TEST(ImageIo, PngRoundTripsRgba) {
  ImageRGBA8 img(7, 5);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::uint8_t(i * 37);
  const auto path = std::filesystem::temp_directory_path() / "lfc_image_io_test.png";
  write_png(path.string(), img);
  const ImageRGBA8 back = read_png(path.string());
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  EXPECT_EQ(back.pixels, img.pixels);
  std::filesystem::remove(path);
}

TEST(ImageIo, NonPngGivesErrorNamingTheFile) {
  const auto path = std::filesystem::temp_directory_path() / "lfc_not_a_png.png";
  std::ofstream(path) << "hello";
  try {
    read_png(path.string());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
  }
  std::filesystem::remove(path);
}

TEST(ImageIo, WriteIntoMissingFolderFailsCleanly) {
  ImageRGBA8 img(2, 2);
  EXPECT_THROW(write_png("/nonexistent-folder/x.png", img), Error);
}

}  // namespace lfc::io
