#include "app/viewer/frame_overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

namespace lfcvr::viewer {

namespace {

void put(lfc::ImageRGBA8& img, int x, int y, const std::uint8_t* rgb) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* p = img.at(x, y);
  p[0] = rgb[0];
  p[1] = rgb[1];
  p[2] = rgb[2];
  p[3] = 255;
}

// A line `thickness` pixels wide (a square brush along a DDA walk).
void line(lfc::ImageRGBA8& img, double x0, double y0, double x1, double y1, int thickness,
          const std::uint8_t* rgb) {
  const double len = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  const int steps = std::max(1, int(std::ceil(len)));
  const int r0 = -(thickness / 2), r1 = r0 + thickness;
  for (int s = 0; s <= steps; ++s) {
    const double t = double(s) / steps;
    const int x = int(std::lround(x0 + t * (x1 - x0))), y = int(std::lround(y0 + t * (y1 - y0)));
    for (int dy = r0; dy < r1; ++dy)
      for (int dx = r0; dx < r1; ++dx) put(img, x + dx, y + dy, rgb);
  }
}

}  // namespace

lfc::ImageRGBA8 over_black(const lfc::ImageRGBA8& premultiplied) {
  lfc::ImageRGBA8 out = premultiplied;
  for (std::size_t i = 3; i < out.pixels.size(); i += 4) out.pixels[i] = 255;
  return out;
}

double round_length(double length) {
  if (!(length > 0.0) || !std::isfinite(length)) return 0.0;
  const double p = std::pow(10.0, std::floor(std::log10(length)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= length) return m * p;
  return p;
}

std::string draw_overlay(lfc::ImageRGBA8& image, const lfc::ViewParams& view,
                         const lfc::Box& bounds, const OverlayOptions& options) {
  if (image.empty()) return {};
  const lfc::PinholeCamera cam = lfc::make_pinhole(view, bounds, image.width, image.height);
  const int side = std::max(2, std::min(image.width, image.height) / 12);
  const int thick = std::max(1, image.height / 300);
  if (options.axes) {
    // The world axes as directions on the screen: right and up components of each.
    const double ox = 1.6 * side, oy = image.height - 1.6 * side;
    const std::uint8_t colours[3][3] = {{230, 60, 60}, {60, 210, 60}, {80, 120, 255}};
    for (int a = 0; a < 3; ++a) {
      glm::vec3 axis(0.f);
      axis[a] = 1.f;
      const double sx = glm::dot(axis, cam.right), sy = glm::dot(axis, cam.up);
      line(image, ox, oy, ox + side * sx, oy - side * sy, thick + 1, colours[a]);
    }
  }
  std::string label;
  if (options.scale_bar) {
    // Pixels per world unit at the depth of the volume centre.
    const glm::dvec3 c = bounds.center();
    const double depth = glm::dot(glm::dvec3(c) - glm::dvec3(cam.eye), glm::dvec3(cam.forward));
    if (depth > 0.0) {
      const double px_per_unit = image.height / (2.0 * depth * double(cam.tan_half_fov_y));
      const double len = round_length(0.2 * image.width / px_per_unit);
      const double px = len * px_per_unit;
      if (px >= 4.0) {
        const std::uint8_t white[3] = {240, 240, 240};
        const double x1 = image.width - side, y = image.height - side;
        line(image, x1 - px, y, x1, y, thick + 2, white);
        char buf[64];
        std::snprintf(buf, sizeof buf, "%g %s", len, options.unit.c_str());
        label = buf;
      }
    }
  }
  return label;
}

}  // namespace lfcvr::viewer
