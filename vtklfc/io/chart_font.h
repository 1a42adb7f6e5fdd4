// A 5 x 7 bitmap font for ASCII 32-126 (designed for lfcvr; one row of descender below),
// drawn at integer scales into RGBA8 images. Charts and reports use it so that they need
// neither VTK, X, nor a font library. Bytes outside 32-126 are drawn as a hollow box, one
// per UTF-8 character.
#pragma once

#include <cstdint>
#include <string>

#include "vtklfc/core/image.h"

namespace lfc::io {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb8& o) const { return !(*this == o); }
};

constexpr int kGlyphWidth = 5;    ///< pixels at scale 1
constexpr int kGlyphHeight = 7;   ///< cap height, pixels at scale 1
constexpr int kGlyphAdvance = 6;  ///< glyph plus one column of space
constexpr int kGlyphRows = 8;     ///< cap height plus one descender row
constexpr int kLineHeight = 10;   ///< baseline to baseline

/// Row bits of the glyph for `c` (bit 4 = leftmost column), rows top to bottom; null for
/// characters outside 32-126.
const std::uint8_t* glyph_rows(char c);

/// Width in pixels of `text` at `scale` (no trailing space column).
int text_width(const std::string& text, int scale);
/// Height in pixels of one line at `scale`, descender included.
inline int text_height(int scale) {
  return kGlyphRows * scale;
}

/// Draws `text` with its top-left corner at (x, y), clipped to the image. With `vertical`,
/// the text is turned 90 degrees counter-clockwise (reading upwards) and (x, y) is the
/// top-left corner of its rotated box.
void draw_text(ImageRGBA8& image, int x, int y, const std::string& text, Rgb8 color, int scale,
               bool vertical = false);

}  // namespace lfc::io
