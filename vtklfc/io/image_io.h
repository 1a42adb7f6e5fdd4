// PNG reading and writing for renders, maps and reports. Writes are atomic: the image goes
// to a temporary file beside the target, which is renamed over it once complete.
#pragma once

#include <string>

#include "vtklfc/core/image.h"

namespace lfc::io {

/// Writes RGBA (premultiplied colour is written as is; composite first if needed).
void write_png(const std::string& path, const ImageRGBA8& image);
/// Writes an 8-bit grey image.
void write_png(const std::string& path, const ImageGray8& image);
/// Reads any PNG as 8-bit RGBA (grey, palette and 16-bit are converted). Throws lfc::Error
/// naming the file on failure.
ImageRGBA8 read_png(const std::string& path);

}  // namespace lfc::io
