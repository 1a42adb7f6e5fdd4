// Images in host memory: interleaved channels, row 0 at the top, tightly packed.
// RGBA images of volume and light-field renderings hold premultiplied colour.
#pragma once

#include <cstdint>
#include <vector>

namespace lfc {

template <typename T, int Channels>
struct Image {
  static constexpr int kChannels = Channels;
  int width = 0;
  int height = 0;
  std::vector<T> pixels;  ///< width * height * Channels values

  Image() = default;
  Image(int w, int h, T fill = T(0))
      : width(w), height(h), pixels(std::size_t(w) * std::size_t(h) * Channels, fill) {}

  bool empty() const { return width == 0 || height == 0; }
  T* at(int x, int y) { return &pixels[(std::size_t(y) * width + x) * Channels]; }
  const T* at(int x, int y) const { return &pixels[(std::size_t(y) * width + x) * Channels]; }
};

using ImageRGBA8 = Image<std::uint8_t, 4>;  ///< premultiplied RGBA, 8 bits per channel
using ImageGray8 = Image<std::uint8_t, 1>;
using ImageF = Image<float, 1>;       ///< luminance, SSIM maps, missing-contribution maps
using ImageRGBAF = Image<float, 4>;   ///< premultiplied RGBA accumulation

}  // namespace lfc
