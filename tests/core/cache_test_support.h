// Test-only helpers of the cache tests: a small ring light field whose page test is
// trivial to reason about, and simple navigation traces (until the trace generators of
// core/trace are used).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/cache/view_page_query.h"
#include "vtklfc/core/trace/trace.h"

namespace lfc::test {

/// K cameras on a ring, camera k at azimuth -180 + k * 360 / K; each image is tiles x tiles
/// pages. A view reads the cameras within floor(aperture) spacings of the camera nearest
/// its azimuth; in each, a band of tile columns whose width grows with fov (tiles * fov /
/// 60) and whose position moves with focus. Elevation and distance are ignored.
class RingLightField : public ViewPageQuery, public PageSource {
 public:
  RingLightField(std::uint32_t cameras, std::uint32_t tiles, std::uint32_t page_size = 4,
                 bool with_empty_pages = false)
      : cameras_(cameras),
        tiles_(tiles),
        empties_(with_empty_pages),
        layout_(std::vector<std::uint32_t>(cameras, tiles * page_size),
                std::vector<std::uint32_t>(cameras, tiles * page_size), page_size) {}

  const PageLayout& layout() const override { return layout_; }
  std::uint32_t pages_per_camera() const { return tiles_ * tiles_; }
  double spacing_deg() const { return 360.0 / cameras_; }
  /// Camera whose azimuth is nearest to az.
  std::uint32_t camera_at(double az) const {
    const double s = (az + 180.0) / spacing_deg();
    long k = std::lround(s) % long(cameras_);
    if (k < 0) k += cameras_;
    return std::uint32_t(k);
  }
  double camera_azimuth(std::uint32_t k) const { return -180.0 + k * spacing_deg(); }

  void pages_for_view(const ViewParams& v, std::vector<PageIndex>& out) const override {
    out.clear();
    const long c = long(camera_at(v.azimuth_deg));
    const long half = long(std::floor(std::max(0.0, v.aperture)));
    std::vector<bool> used(cameras_, false);
    for (long d = -half; d <= half; ++d)
      used[std::size_t(((c + d) % long(cameras_) + cameras_) % cameras_)] = true;
    long w = std::lround(tiles_ * v.fov_deg / 60.0);
    w = std::max(1L, std::min(long(tiles_), w));
    long start = std::lround(v.focus * tiles_) + (long(tiles_) - w) / 2;
    start = std::max(0L, std::min(long(tiles_) - w, start));
    for (std::uint32_t k = 0; k < cameras_; ++k) {
      if (!used[k]) continue;
      const PageIndex first = layout_.camera(k).first_page;
      for (std::uint32_t ty = 0; ty < tiles_; ++ty)
        for (long tx = start; tx < start + w; ++tx)
          out.push_back(first + ty * tiles_ + PageIndex(tx));
    }
  }
  bool page_is_empty(PageIndex p) const override { return empties_ && p % 7 == 3; }
  void read_page(PageIndex p, std::uint8_t* dst) const override {
    const std::size_t n = std::size_t(layout_.page_size()) * layout_.page_size() * 4u;
    for (std::size_t i = 0; i < n; ++i)
      dst[i] = page_is_empty(p) ? 0 : std::uint8_t(p * 31u + i * 7u + 1u);
  }

 private:
  std::uint32_t cameras_, tiles_;
  bool empties_;
  PageLayout layout_;
};

/// Constant-speed orbit in azimuth (degrees per frame), other parameters at their defaults.
inline Trace orbit_trace(int frames, double deg_per_frame, double rate = 25.0, double start = 0.0) {
  Trace t;
  t.name = "orbit";
  t.frame_rate = rate;
  for (int i = 0; i < frames; ++i) {
    TraceFrame f;
    f.time_s = i / rate;
    f.view.azimuth_deg = std::remainder(start + i * deg_per_frame, 360.0);
    t.frames.push_back(f);
  }
  return t;
}

/// Orbit that reverses direction every `period` frames.
inline Trace reversal_trace(int frames, double deg_per_frame, int period, double rate = 25.0) {
  Trace t;
  t.name = "reversal";
  t.frame_rate = rate;
  double az = 0.0, dir = 1.0;
  for (int i = 0; i < frames; ++i) {
    if (i > 0 && i % period == 0) dir = -dir;
    if (i > 0) az += dir * deg_per_frame;
    TraceFrame f;
    f.time_s = i / rate;
    f.view.azimuth_deg = std::remainder(az, 360.0);
    t.frames.push_back(f);
  }
  return t;
}

/// Orbit with a jump of `jump_deg` every `period` frames.
inline Trace jump_trace(int frames, double deg_per_frame, int period, double jump_deg,
                        double rate = 25.0) {
  Trace t = orbit_trace(frames, deg_per_frame, rate);
  t.name = "jumps";
  for (int i = 0; i < frames; ++i)
    t.frames[std::size_t(i)].view.azimuth_deg =
        std::remainder(i * deg_per_frame + (i / period) * jump_deg, 360.0);
  return t;
}

}  // namespace lfc::test
