#include "vtklfc/io/image_io.h"

#include <csetjmp>
#include <cstdio>
#include <memory>

#include <png.h>

#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"

namespace lfc::io {

namespace {

struct PngMessage {
  std::string text;
};

void png_error_fn(png_structp png, png_const_charp message) {
  auto* out = static_cast<PngMessage*>(png_get_error_ptr(png));
  if (out) out->text = message ? message : "unknown libpng error";
  png_longjmp(png, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

void write_png_rows(const std::string& path, int width, int height, int color_type, int channels,
                    const std::uint8_t* pixels) {
  if (width <= 0 || height <= 0) throw Error(path + ": cannot write an empty image");
  AtomicFile file(path);
  PngMessage message;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &message, png_error_fn, png_warning_fn);
  if (!png) throw Error(path + ": libpng could not start");
  png_infop info = png_create_info_struct(png);
  // Everything libpng touches after setjmp is either volatile or created before it.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error(path + ": cannot write PNG: " + message.text);
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, color_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, pixels + std::size_t(y) * std::size_t(width) * std::size_t(channels));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  file.commit();
}

}  // namespace

void write_png(const std::string& path, const ImageRGBA8& image) {
  write_png_rows(path, image.width, image.height, PNG_COLOR_TYPE_RGBA, 4, image.pixels.data());
}

void write_png(const std::string& path, const ImageGray8& image) {
  write_png_rows(path, image.width, image.height, PNG_COLOR_TYPE_GRAY, 1, image.pixels.data());
}

ImageRGBA8 read_png(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                       &std::fclose);
  if (!file) throw Error(path + ": cannot open file");
  png_byte signature[8];
  if (std::fread(signature, 1, 8, file.get()) != 8 || png_sig_cmp(signature, 0, 8) != 0)
    throw Error(path + ": not a PNG file");
  PngMessage message;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &message, png_error_fn, png_warning_fn);
  if (!png) throw Error(path + ": libpng could not start");
  png_infop info = png_create_info_struct(png);
  ImageRGBA8 image;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(path + ": cannot read PNG: " + message.text);
  }
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_set_user_limits(png, 1u << 16, 1u << 16);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  const int width = int(png_get_image_width(png, info));
  const int height = int(png_get_image_height(png, info));
  image = ImageRGBA8(width, height);
  for (int y = 0; y < height; ++y) png_read_row(png, image.at(0, y), nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

}  // namespace lfc::io
