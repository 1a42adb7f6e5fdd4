#include "vtklfc/core/trace/trace.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

void validate_trace(const Trace& trace, const std::string& source) {
  if (!std::isfinite(trace.frame_rate) || !(trace.frame_rate > 0.0))
    throw Error(source + ": frame rate must be positive and finite, got " + num(trace.frame_rate));
  if (trace.frames.empty()) throw Error(source + ": trace has no frames");
  if (trace.frames.size() > kMaxTraceFrames)
    throw Error(source + ": " + std::to_string(trace.frames.size()) + " frames, more than the " +
                std::to_string(kMaxTraceFrames) + " a trace may have");
  for (std::size_t i = 0; i < trace.frames.size(); ++i) {
    const TraceFrame& f = trace.frames[i];
    const std::string where = source + ": frame " + std::to_string(i) + ": ";
    if (!std::isfinite(f.time_s) || f.time_s < 0.0)
      throw Error(where + "time must be finite and >= 0, got " + num(f.time_s));
    if (i > 0 && !(f.time_s > trace.frames[i - 1].time_s))
      throw Error(where + "time " + num(f.time_s) + " s is not after frame " +
                  std::to_string(i - 1) + "'s " + num(trace.frames[i - 1].time_s) +
                  " s (times must increase)");
    for (int p = 0; p < ViewParams::kCount; ++p)
      if (!std::isfinite(f.view.get(p)))
        throw Error(where + ViewParams::name(p) + " is not finite (" + num(f.view.get(p)) + ")");
    if (!(f.view.fov_deg > 0.0 && f.view.fov_deg < 180.0))
      throw Error(where + "fov " + num(f.view.fov_deg) + " is outside (0, 180) degrees");
    if (!(f.view.distance > 0.0))
      throw Error(where + "distance " + num(f.view.distance) + " must be positive");
    if (f.view.aperture < 0.0)
      throw Error(where + "aperture " + num(f.view.aperture) + " must not be negative");
  }
}

double view_direction_angle_deg(const ViewParams& a, const ViewParams& b) {
  const glm::dvec3 da = orbit_direction(a.azimuth_deg, a.elevation_deg);
  const glm::dvec3 db = orbit_direction(b.azimuth_deg, b.elevation_deg);
  // atan2 of |cross| and dot is accurate for small and large angles alike.
  return std::atan2(glm::length(glm::cross(da, db)), glm::dot(da, db)) * 180.0 / M_PI;
}

TraceSummary summarize(const Trace& trace) {
  TraceSummary s;
  s.frames = trace.frames.size();
  if (trace.frames.empty()) return s;
  s.duration_s = trace.frames.back().time_s - trace.frames.front().time_s;
  for (int p = 0; p < ViewParams::kCount; ++p)
    s.min[p] = s.max[p] = trace.frames.front().view.get(p);
  int last_sign = 0;
  for (std::size_t i = 1; i < trace.frames.size(); ++i) {
    const TraceFrame& a = trace.frames[i - 1];
    const TraceFrame& b = trace.frames[i];
    const double dt = b.time_s - a.time_s;
    bool same = true;
    for (int p = 0; p < ViewParams::kCount; ++p) {
      const double v = b.view.get(p), d = v - a.view.get(p);
      s.min[p] = std::min(s.min[p], v);
      s.max[p] = std::max(s.max[p], v);
      if (dt > 0.0) s.max_rate[p] = std::max(s.max_rate[p], std::abs(d) / dt);
      if (d != 0.0) same = false;
    }
    if (same) ++s.rest_frames;
    if (view_direction_angle_deg(a.view, b.view) >= 20.0) ++s.jumps;
    const double daz = b.view.azimuth_deg - a.view.azimuth_deg;
    const int sign = daz > 0.0 ? 1 : (daz < 0.0 ? -1 : 0);
    if (sign != 0) {
      if (last_sign != 0 && sign != last_sign) ++s.azimuth_reversals;
      last_sign = sign;
    }
  }
  return s;
}

std::string describe(const Trace& trace) {
  const TraceSummary s = summarize(trace);
  std::ostringstream out;
  out << "name:      " << (trace.name.empty() ? "(unnamed)" : trace.name) << "\n";
  if (!trace.generator.empty()) out << "generator: " << trace.generator << "\n";
  out << "frames:    " << s.frames << " at " << num(trace.frame_rate) << " frames/s, "
      << num(s.duration_s) << " s\n";
  out << "motion:    " << s.azimuth_reversals << " azimuth reversals, " << s.jumps
      << " jumps (>= 20 deg between frames), " << s.rest_frames << " resting frames\n";
  out << "parameter        min          max    max |rate|/s\n";
  for (int p = 0; p < ViewParams::kCount; ++p) {
    char line[128];
    std::snprintf(line, sizeof line, "%-10s %12.5g %12.5g %12.5g\n", ViewParams::name(p), s.min[p],
                  s.max[p], s.max_rate[p]);
    out << line;
  }
  return out.str();
}

}  // namespace lfc
