#include "vtklfc/core/trace/trace_generate.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <map>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {

// splitmix64: tiny, fully specified, so traces are the same on every platform and
// standard library (std::uniform_*_distribution is implementation-defined).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return int(uniform() * n); }
  double sign() { return uniform() < 0.5 ? -1.0 : 1.0; }

 private:
  std::uint64_t state_;
};

// Shortest text that reads back as the same double.
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("trace generator: " + what);
}

// A new orbit direction at least `min_deg` away from `v`'s (seeded, bounded retries).
void jump(ViewParams& v, Rng& rng, double min_deg) {
  const ViewParams from = v;
  for (int attempt = 0; attempt < 100; ++attempt) {
    ViewParams c = from;
    c.azimuth_deg = from.azimuth_deg + rng.sign() * rng.uniform(min_deg, 180.0);
    c.elevation_deg = rng.uniform(-60.0, 60.0);
    if (view_direction_angle_deg(from, c) >= min_deg) {
      v = c;
      return;
    }
  }
  v.azimuth_deg = from.azimuth_deg + 180.0;  // always >= min_deg away (min_deg <= 180)
  v.elevation_deg = -from.elevation_deg;
}

struct Ctx {
  const TraceSpec& spec;
  Rng rng;
  std::vector<ViewParams> views;
  double duration() const { return double(spec.frames - 1) / spec.fps; }
  double t(int i) const { return double(i) / spec.fps; }
};

using Generator = std::function<void(Ctx&)>;

void gen_orbit(Ctx& c) {
  for (int i = 0; i < c.spec.frames; ++i) {
    ViewParams v = c.spec.start;
    v.azimuth_deg += c.spec.speed * c.t(i);
    v.elevation_deg += c.spec.elevation_speed * c.t(i);
    c.views.push_back(v);
  }
}

void gen_accelerate(Ctx& c) {
  const double a = c.spec.speed / c.duration();  // rate 0 -> speed
  for (int i = 0; i < c.spec.frames; ++i) {
    ViewParams v = c.spec.start;
    v.azimuth_deg += 0.5 * a * c.t(i) * c.t(i);
    c.views.push_back(v);
  }
}

void gen_decelerate(Ctx& c) {
  const double a = c.spec.speed / c.duration();  // rate speed -> 0
  for (int i = 0; i < c.spec.frames; ++i) {
    ViewParams v = c.spec.start;
    v.azimuth_deg += c.spec.speed * c.t(i) - 0.5 * a * c.t(i) * c.t(i);
    c.views.push_back(v);
  }
}

void gen_reversal(Ctx& c) {
  // Reverse at a seeded frame in the middle third (at least one step each way).
  const int n = c.spec.frames;
  int k = int(std::lround(c.rng.uniform(1.0 / 3.0, 2.0 / 3.0) * (n - 1)));
  k = std::clamp(k, 1, n - 2);
  for (int i = 0; i < n; ++i) {
    ViewParams v = c.spec.start;
    const double ti = c.t(i), tk = c.t(k);
    v.azimuth_deg += i <= k ? c.spec.speed * ti : c.spec.speed * (2.0 * tk - ti);
    c.views.push_back(v);
  }
}

void gen_zigzag(Ctx& c) {
  const double period = c.spec.zigzag_period;
  const double amplitude = c.spec.speed * period / 4.0;
  for (int i = 0; i < c.spec.frames; ++i) {
    const double u = std::fmod(c.t(i), period) / period;
    const double tri = u < 0.25 ? 4.0 * u : (u < 0.75 ? 2.0 - 4.0 * u : 4.0 * u - 4.0);
    ViewParams v = c.spec.start;
    v.azimuth_deg += amplitude * tri;
    c.views.push_back(v);
  }
}

void gen_jumps(Ctx& c) {
  ViewParams v = c.spec.start;
  int rest_left =
      std::max(1, int(std::lround(c.spec.dwell * c.spec.fps * c.rng.uniform(0.5, 1.5))));
  for (int i = 0; i < c.spec.frames; ++i) {
    if (rest_left == 0) {
      jump(v, c.rng, c.spec.jump_min);
      rest_left =
          std::max(1, int(std::lround(c.spec.dwell * c.spec.fps * c.rng.uniform(0.5, 1.5))));
    }
    c.views.push_back(v);
    --rest_left;
  }
}

void gen_zoom(Ctx& c, double direction) {
  const double log_f = std::log(c.spec.zoom_factor);
  for (int i = 0; i < c.spec.frames; ++i) {
    ViewParams v = c.spec.start;
    v.distance = c.spec.start.distance * std::exp(direction * log_f * c.t(i) / c.duration());
    c.views.push_back(v);
  }
}

void gen_sweep(Ctx& c, int param, double lo, double hi) {
  for (int i = 0; i < c.spec.frames; ++i) {
    ViewParams v = c.spec.start;
    v.set(param, lo + (hi - lo) * double(i) / double(c.spec.frames - 1));
    c.views.push_back(v);
  }
}

// Mixed session: segments in seeded shuffled rounds, so that every segment type appears
// once per round (8 segments of 0.6-1.8 s: a 10 s session is about one round).
void gen_session(Ctx& c) {
  enum Segment { kOrbit, kReverse, kRest, kTilt, kZoom, kFocus, kAperture, kJump, kSegments };
  ViewParams v = c.spec.start;
  double last_rate = c.spec.speed;
  std::vector<int> order;
  while (int(c.views.size()) < c.spec.frames) {
    if (order.empty()) {
      for (int s = 0; s < kSegments; ++s) order.push_back(s);
      for (int s = kSegments - 1; s > 0; --s) std::swap(order[s], order[c.rng.below(s + 1)]);
    }
    const int segment = order.back();
    order.pop_back();
    const int n = std::max(1, int(std::lround(c.rng.uniform(0.6, 1.8) * c.spec.fps)));
    const double dt = 1.0 / c.spec.fps;
    double rate = 0.0, target = 0.0;
    const ViewParams at_start = v;
    switch (segment) {
      case kOrbit:
        rate = last_rate = c.rng.sign() * c.rng.uniform(10.0, 60.0);
        break;
      case kReverse:
        rate = last_rate = -last_rate;
        break;
      case kTilt:
        rate = c.rng.sign() * c.rng.uniform(5.0, 25.0);
        break;
      case kZoom:
        target = std::clamp(v.distance * std::exp(c.rng.uniform(-0.5, 0.5)), 1.3, 6.0);
        break;
      case kFocus:
        target = c.rng.uniform(-0.6, 0.6);
        break;
      case kAperture:
        target = c.rng.uniform(0.0, 4.0);
        break;
      case kJump:
        jump(v, c.rng, c.spec.jump_min);
        break;
      default:
        break;
    }
    for (int k = 0; k < n && int(c.views.size()) < c.spec.frames; ++k) {
      const double f = double(k + 1) / double(n);  // fraction of the segment done
      switch (segment) {
        case kOrbit:
        case kReverse:
          v.azimuth_deg += rate * dt;
          break;
        case kTilt:
          if (std::abs(v.elevation_deg + rate * dt) > 75.0) rate = -rate;  // turn at +-75
          v.elevation_deg += rate * dt;
          break;
        case kZoom:
          v.distance = at_start.distance * std::pow(target / at_start.distance, f);
          break;
        case kFocus:
          v.focus = at_start.focus + (target - at_start.focus) * f;
          break;
        case kAperture:
          v.aperture = at_start.aperture + (target - at_start.aperture) * f;
          break;
        default:
          break;  // rest, and the rest after a jump
      }
      c.views.push_back(v);
    }
  }
}

const std::vector<std::pair<std::string, Generator>>& generators() {
  static const std::vector<std::pair<std::string, Generator>> list = {
      {"orbit", gen_orbit},
      {"accelerate", gen_accelerate},
      {"decelerate", gen_decelerate},
      {"reversal", gen_reversal},
      {"zigzag", gen_zigzag},
      {"jumps", gen_jumps},
      {"zoom-in", [](Ctx& c) { gen_zoom(c, -1.0); }},
      {"zoom-out", [](Ctx& c) { gen_zoom(c, 1.0); }},
      {"focus-sweep", [](Ctx& c) { gen_sweep(c, 4, c.spec.focus_min, c.spec.focus_max); }},
      {"aperture-sweep", [](Ctx& c) { gen_sweep(c, 5, c.spec.aperture_min, c.spec.aperture_max); }},
      {"session", gen_session},
  };
  return list;
}

// The `lfcvr trace generate` arguments that reproduce the trace (options the kind uses).
std::string generator_line(const TraceSpec& s) {
  std::string line = "lfcvr trace generate --kind " + s.kind + " --frames " +
                     std::to_string(s.frames) + " --fps " + num(s.fps) + " --seed " +
                     std::to_string(s.seed) + " --azimuth " + num(s.start.azimuth_deg) +
                     " --elevation " + num(s.start.elevation_deg) + " --distance " +
                     num(s.start.distance) + " --fov " + num(s.start.fov_deg) + " --focus " +
                     num(s.start.focus) + " --aperture " + num(s.start.aperture);
  const std::string& k = s.kind;
  if (k == "orbit" || k == "accelerate" || k == "decelerate" || k == "reversal" || k == "zigzag" ||
      k == "session")
    line += " --speed " + num(s.speed);
  if (k == "orbit") line += " --elevation-speed " + num(s.elevation_speed);
  if (k == "zigzag") line += " --zigzag-period " + num(s.zigzag_period);
  if (k == "jumps") line += " --dwell " + num(s.dwell);
  if (k == "jumps" || k == "session") line += " --jump-min " + num(s.jump_min);
  if (k == "zoom-in" || k == "zoom-out") line += " --zoom-factor " + num(s.zoom_factor);
  if (k == "focus-sweep") line += " --focus-range " + num(s.focus_min) + "," + num(s.focus_max);
  if (k == "aperture-sweep")
    line += " --aperture-range " + num(s.aperture_min) + "," + num(s.aperture_max);
  return line;
}

}  // namespace

const std::vector<std::string>& trace_kinds() {
  static const std::vector<std::string> kinds = [] {
    std::vector<std::string> k;
    for (const auto& g : generators()) k.push_back(g.first);
    return k;
  }();
  return kinds;
}

Trace generate_trace(const TraceSpec& spec) {
  const auto& gens = generators();
  const auto it =
      std::find_if(gens.begin(), gens.end(), [&](const auto& g) { return g.first == spec.kind; });
  if (it == gens.end()) {
    std::string known;
    for (const auto& g : gens) known += (known.empty() ? "" : ", ") + g.first;
    throw Error("trace generator: unknown kind '" + spec.kind + "' (known: " + known + ")");
  }
  const int min_frames = (spec.kind == "reversal" || spec.kind == "zigzag") ? 3 : 2;
  require(spec.frames >= min_frames && spec.frames <= 1000000,
          spec.kind + " needs " + std::to_string(min_frames) + " to 1000000 frames, got " +
              std::to_string(spec.frames));
  require(std::isfinite(spec.fps) && spec.fps > 0.0 && spec.fps <= 1000.0,
          "fps must be in (0, 1000], got " + num(spec.fps));
  require(std::isfinite(spec.speed), "speed must be finite");
  require(std::isfinite(spec.elevation_speed), "elevation speed must be finite");
  require(std::isfinite(spec.zigzag_period) && spec.zigzag_period > 0.0,
          "zigzag period must be positive, got " + num(spec.zigzag_period));
  require(std::isfinite(spec.dwell) && spec.dwell > 0.0,
          "dwell must be positive, got " + num(spec.dwell));
  require(spec.jump_min > 0.0 && spec.jump_min <= 180.0,
          "jump-min must be in (0, 180] degrees, got " + num(spec.jump_min));
  require(std::isfinite(spec.zoom_factor) && spec.zoom_factor > 1.0,
          "zoom factor must be > 1, got " + num(spec.zoom_factor));
  require(std::isfinite(spec.focus_min) && std::isfinite(spec.focus_max) &&
              spec.focus_min < spec.focus_max,
          "focus range must be min < max, got " + num(spec.focus_min) + "," + num(spec.focus_max));
  require(std::isfinite(spec.aperture_max) && spec.aperture_min >= 0.0 &&
              spec.aperture_min < spec.aperture_max,
          "aperture range must be 0 <= min < max, got " + num(spec.aperture_min) + "," +
              num(spec.aperture_max));
  {
    Trace start;
    start.frames.push_back({0.0, spec.start});
    validate_trace(start, "trace generator: start view");
  }

  Ctx ctx{spec, Rng(spec.seed), {}};
  ctx.views.reserve(std::size_t(spec.frames));
  it->second(ctx);
  LFC_CHECK(int(ctx.views.size()) == spec.frames);

  Trace trace;
  trace.name = spec.kind;
  trace.frame_rate = spec.fps;
  trace.generator = generator_line(spec);
  trace.frames.reserve(ctx.views.size());
  for (int i = 0; i < spec.frames; ++i) trace.frames.push_back({ctx.t(i), ctx.views[i]});
  validate_trace(trace, "trace generator: " + spec.kind);
  return trace;
}

}  // namespace lfc
