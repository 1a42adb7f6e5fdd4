// `--size WxH` for every command that renders frames, and the viewer: "WxH" read as 64-bit
// integers (absurd sizes are refused rather than overflowing int), each side 1 to the
// largest render, and a CLI11 validator with a smallest side.
#pragma once

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfcvr::vtkcli {

// "WxH" with both sides in 1..max; "" when fine, else the message. Read as 64-bit
// integers, so absurd sizes are refused rather than overflowing int.
inline std::string parse_size(const std::string& s, int& w, int& h,
                              int max = lfc::scene::kMaxRenderSize) {
  long long a = 0, b = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%lld%c%lld%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X'))
    return "expected a size WxH such as 1280x720, got '" + s + "'";
  if (a < 1 || b < 1 || a > max || b > max)
    return "width and height must be 1 to " + std::to_string(max) + ", got '" + s + "'";
  w = int(a);
  h = int(b);
  return {};
}

inline CLI::Validator size_validator(int min_side = 1) {
  return CLI::Validator(
      [min_side](std::string& s) {
        int w = 0, h = 0;
        std::string e = parse_size(s, w, h);
        if (e.empty() && (w < min_side || h < min_side))
          e = "width and height must be at least " + std::to_string(min_side) + ", got '" + s + "'";
        return e;
      },
      "WxH");
}

}  // namespace lfcvr::vtkcli
