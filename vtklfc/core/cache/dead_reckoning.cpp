#include "vtklfc/core/cache/dead_reckoning.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lfc {

void ViewHistory::push(double time_s, const ViewParams& view) {
  if (frames_.size() == capacity_) frames_.erase(frames_.begin());
  frames_.push_back({time_s, view});
}

void clamp_view(ViewParams& v) {
  v.azimuth_deg = wrap_degrees(v.azimuth_deg);
  v.elevation_deg = std::clamp(v.elevation_deg, -90.0, 90.0);
  v.distance = std::max(v.distance, 0.01);
  v.fov_deg = std::clamp(v.fov_deg, 0.5, 170.0);
  v.aperture = std::max(v.aperture, 0.0);
}

ViewParams offset_param(const ViewParams& view, int i, double delta) {
  ViewParams v = view;
  v.set(i, v.get(i) + delta);
  clamp_view(v);
  return v;
}

bool is_view_jump(const ViewHistory& history, std::size_t newer) {
  const double step =
      view_direction_angle_deg(history.back(newer + 1).view, history.back(newer).view);
  if (step < kJumpMinDeg) return false;
  if (history.size() < newer + 3) return true;  // nothing before it to compare with
  const double before =
      view_direction_angle_deg(history.back(newer + 2).view, history.back(newer + 1).view);
  return step > kJumpStepRatio * before;
}

void estimate_motion(const ViewHistory& history, ParamMotion out[ViewParams::kCount]) {
  for (int i = 0; i < ViewParams::kCount; ++i) out[i] = {};
  if (history.empty()) return;
  const TraceFrame& f0 = history.back(0);
  // Usable frames: strictly decreasing times going back.
  int frames = 1;
  double t[3] = {f0.time_s, 0.0, 0.0};
  if (history.size() >= 2 && history.back(1).time_s < t[0]) {
    t[1] = history.back(1).time_s;
    frames = 2;
    if (history.size() >= 3 && history.back(2).time_s < t[1]) {
      t[2] = history.back(2).time_s;
      frames = 3;
    }
  }
  // The motion starts afresh after a jump: extrapolated across it, the prediction would
  // run on along the jump (after a click to another view, into views nobody asked for).
  for (int k = 0; k + 1 < frames; ++k)
    if (is_view_jump(history, std::size_t(k))) {
      frames = k + 1;
      break;
    }
  for (int i = 0; i < ViewParams::kCount; ++i) {
    double a[3] = {f0.view.get(i), 0.0, 0.0};
    for (int k = 1; k < frames; ++k) {
      const double raw = history.back(std::size_t(k)).view.get(i);
      // Unwrap around the newer neighbour so a path through +-180 stays continuous.
      a[k] = is_periodic_param(i) ? a[k - 1] + wrap_degrees(raw - a[k - 1]) : raw;
    }
    ParamMotion& m = out[i];
    m.value = a[0];
    if (frames == 2) {
      m.velocity = (a[0] - a[1]) / (t[0] - t[1]);
    } else if (frames == 3) {
      // Lagrange quadratic through the three samples, differentiated at s = t - t0 = 0 with
      // nodes 0, -d1, -d2 (0 < d1 < d2).
      const double d1 = t[0] - t[1], d2 = t[0] - t[2], d21 = d2 - d1;
      m.velocity = a[0] * (1.0 / d1 + 1.0 / d2) - a[1] * d2 / (d1 * d21) + a[2] * d1 / (d2 * d21);
      m.acceleration = 2.0 * (a[0] / (d1 * d2) - a[1] / (d1 * d21) + a[2] / (d2 * d21));
    }
    // Frames 1e-300 s apart overflow the differences: no usable motion, not a NaN view.
    if (!std::isfinite(m.velocity)) m.velocity = 0.0;
    if (!std::isfinite(m.acceleration)) m.acceleration = 0.0;
  }
}

namespace {
// Largest change of a parameter a prediction may make, per parameter (azimuth, elevation,
// distance, fov, focus, aperture): a full turn for the azimuth (wrapping a larger one is
// meaningless) and 100 bounding radii or camera spacings for the unbounded ones; elevation
// and fov are clamped into their ranges anyway. A prediction further than this (frame
// times 1e-300 s apart, or a gap of 1e308 s, give velocities of 1e300) says nothing about
// the coming frames, so the parameter is held instead.
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxPredictedChange[ViewParams::kCount] = {360.0, kInf, 100.0, kInf, 100.0, 100.0};

double predict(const ParamMotion& m, double t_s, int i) {
  double change = m.velocity * t_s + 0.5 * m.acceleration * t_s * t_s;
  if (!std::isfinite(change) || std::abs(change) > kMaxPredictedChange[i]) {
    change = m.velocity * t_s;  // the acceleration term alone may be the runaway one
    if (!std::isfinite(change) || std::abs(change) > kMaxPredictedChange[i]) change = 0.0;
  }
  return m.value + change;
}
}  // namespace

ViewParams extrapolate(const ParamMotion motion[ViewParams::kCount], double t_s) {
  ViewParams v;
  for (int i = 0; i < ViewParams::kCount; ++i) v.set(i, predict(motion[i], t_s, i));
  clamp_view(v);
  return v;
}

}  // namespace lfc
