#include "vtklfc/core/trace/trace.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/core/trace/trace_json.h"

namespace lfc {

namespace {

namespace fs = std::filesystem;

TraceSpec spec_of(const std::string& kind, int frames = 250) {
  TraceSpec s;
  s.kind = kind;
  s.frames = frames;
  return s;
}

// Per-frame differences of parameter p.
std::vector<double> steps(const Trace& t, int p) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.frames.size(); ++i)
    d.push_back(t.frames[i].view.get(p) - t.frames[i - 1].view.get(p));
  return d;
}

int sign_changes(const std::vector<double>& d) {
  int changes = 0, last = 0;
  for (double v : d) {
    const int s = v > 0 ? 1 : (v < 0 ? -1 : 0);
    if (s != 0 && last != 0 && s != last) ++changes;
    if (s != 0) last = s;
  }
  return changes;
}

void expect_constant(const Trace& t, int p) {
  for (const TraceFrame& f : t.frames)
    ASSERT_EQ(f.view.get(p), t.frames[0].view.get(p)) << t.name << " " << ViewParams::name(p);
}

void expect_same(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.generator, b.generator);
  EXPECT_EQ(a.frame_rate, b.frame_rate);
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    ASSERT_EQ(a.frames[i].time_s, b.frames[i].time_s) << i;
    for (int p = 0; p < ViewParams::kCount; ++p)
      ASSERT_EQ(a.frames[i].view.get(p), b.frames[i].view.get(p)) << i << " " << p;
  }
}

// A small valid trace as JSON text with one frame's field replaced by `bad` (or the whole
// frame list when frame < 0).
std::string trace_text(int frame = -1, const std::string& key = "", const std::string& bad = "") {
  std::string frames;
  for (int i = 0; i < 4; ++i) {
    std::string fields[7][2] = {{"time", std::to_string(i * 0.04)},
                                {"azimuth", std::to_string(30 + i)},
                                {"elevation", "30"},
                                {"distance", "3"},
                                {"fov", "30"},
                                {"focus", "0"},
                                {"aperture", "0"}};
    std::string f = "{";
    for (auto& kv : fields) {
      if (i == frame && kv[0] == key) {
        if (bad == "<missing>") continue;
        kv[1] = bad;
      }
      f += (f.size() > 1 ? ", \"" : "\"") + kv[0] + "\": " + kv[1];
    }
    frames += (i ? ", " : "") + f + "}";
  }
  return "{\"format\": \"lfcvr-trace\", \"version\": 1, \"name\": \"t\", \"frame_rate\": 25, "
         "\"frames\": [" +
         frames + "]}";
}

// Expects trace_from_json(text, "t.json") to throw an error mentioning every part.
void expect_error(const std::string& text, std::initializer_list<const char*> parts) {
  try {
    trace_from_json(text, "t.json");
    ADD_FAILURE() << "expected an error for " << text;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("t.json"), std::string::npos) << what;
    for (const char* p : parts) EXPECT_NE(what.find(p), std::string::npos) << p << " in " << what;
  }
}

fs::path temp_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("lfc_trace_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(Trace, EveryKindIsValidWithFramesAtIOverFps) {
  for (const std::string& kind : trace_kinds()) {
    TraceSpec s = spec_of(kind, 120);
    s.fps = 30.0;
    const Trace t = generate_trace(s);
    EXPECT_EQ(t.name, kind);
    EXPECT_EQ(t.frame_rate, 30.0);
    ASSERT_EQ(t.frames.size(), 120u) << kind;
    for (std::size_t i = 0; i < t.frames.size(); ++i)
      ASSERT_EQ(t.frames[i].time_s, double(i) / 30.0) << kind;
    EXPECT_NE(t.generator.find("--kind " + kind), std::string::npos) << t.generator;
    EXPECT_NE(t.generator.find("--seed 1"), std::string::npos) << t.generator;
    EXPECT_NO_THROW(validate_trace(t));
  }
  EXPECT_EQ(trace_kinds().size(), 11u);
}

TEST(Trace, JsonRoundTripIsExactAndStable) {
  for (const std::string& kind : trace_kinds()) {
    const Trace t = generate_trace(spec_of(kind));
    const std::string text = trace_to_json(t);
    const Trace back = trace_from_json(text);
    expect_same(t, back);
    EXPECT_EQ(trace_to_json(back), text) << kind;
  }
}

TEST(Trace, GeneratorsAreDeterministicAndSeeded) {
  for (const std::string& kind : trace_kinds()) {
    const std::string a = trace_to_json(generate_trace(spec_of(kind)));
    EXPECT_EQ(a, trace_to_json(generate_trace(spec_of(kind)))) << kind;
  }
  for (const char* kind : {"reversal", "jumps", "session"}) {
    TraceSpec s = spec_of(kind);
    const Trace a = generate_trace(s);
    s.seed = 2;
    const Trace b = generate_trace(s);
    bool differs = false;
    for (std::size_t i = 0; i < a.frames.size() && !differs; ++i)
      differs = a.frames[i].view.azimuth_deg != b.frames[i].view.azimuth_deg ||
                a.frames[i].view.distance != b.frames[i].view.distance;
    EXPECT_TRUE(differs) << kind << " ignores its seed";
  }
}

TEST(Trace, FileRoundTripIsAtomic) {
  const fs::path dir = temp_folder("file");
  const std::string path = (dir / "orbit.json").string();
  const Trace t = generate_trace(spec_of("session"));
  write_trace(path, t);
  expect_same(read_trace(path), t);
  // Only the target exists: no temporary file left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  // A failed write leaves the old file untouched and no temporary file.
  Trace bad = t;
  bad.frames[3].view.fov_deg = NAN;
  EXPECT_THROW(write_trace(path, bad), Error);
  expect_same(read_trace(path), t);
  EXPECT_THROW(write_trace((dir / "missing" / "x.json").string(), t), Error);
  files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(Trace, OrbitHasConstantAzimuthRate) {
  TraceSpec s = spec_of("orbit");
  s.speed = 45.0;
  const Trace t = generate_trace(s);
  for (double d : steps(t, 0)) ASSERT_NEAR(d, 45.0 / 25.0, 1e-9);
  for (int p = 1; p < ViewParams::kCount; ++p) expect_constant(t, p);
  s.elevation_speed = 5.0;
  for (double d : steps(generate_trace(s), 1)) ASSERT_NEAR(d, 5.0 / 25.0, 1e-9);
}

TEST(Trace, AccelerateAndDecelerateChangeTheRateLinearly) {
  const Trace acc = generate_trace(spec_of("accelerate"));
  const Trace dec = generate_trace(spec_of("decelerate"));
  const std::vector<double> da = steps(acc, 0), dd = steps(dec, 0);
  const double duration = 249.0 / 25.0, accel = 30.0 / duration, dt = 1.0 / 25.0;
  for (std::size_t i = 1; i < da.size(); ++i) {
    ASSERT_GT(da[i], da[i - 1]);
    ASSERT_LT(dd[i], dd[i - 1]);
    ASSERT_NEAR(da[i] - da[i - 1], accel * dt * dt, 1e-9);  // constant second difference
    ASSERT_NEAR(dd[i] - dd[i - 1], -accel * dt * dt, 1e-9);
  }
  EXPECT_NEAR(da.front() / dt, 0.0, 0.1);  // starts at rest
  EXPECT_NEAR(da.back() / dt, 30.0, 0.1);  // ends at full speed
  EXPECT_NEAR(dd.front() / dt, 30.0, 0.1);
  EXPECT_NEAR(dd.back() / dt, 0.0, 0.1);
  for (double d : dd) ASSERT_GT(d, 0.0);  // decelerates but never turns back
  for (int p = 1; p < ViewParams::kCount; ++p) expect_constant(acc, p);
}

TEST(Trace, ReversalChangesTheAzimuthVelocitySignOnce) {
  for (std::uint64_t seed : {1u, 2u, 3u, 99u}) {
    TraceSpec s = spec_of("reversal");
    s.seed = seed;
    const Trace t = generate_trace(s);
    const std::vector<double> d = steps(t, 0);
    EXPECT_EQ(sign_changes(d), 1) << seed;
    std::size_t turn = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      ASSERT_NEAR(std::abs(d[i]), 30.0 / 25.0, 1e-9);
      if (i > 0 && d[i] < 0 && d[i - 1] > 0) turn = i;
    }
    EXPECT_GE(turn, d.size() / 3 - 1);  // in the middle third
    EXPECT_LE(turn, 2 * d.size() / 3 + 1);
    EXPECT_EQ(summarize(t).azimuth_reversals, 1);
  }
}

TEST(Trace, ZigZagReversesEveryHalfPeriodAtConstantSpeed) {
  TraceSpec s = spec_of("zigzag", 251);  // 10 s
  s.zigzag_period = 2.0;
  const Trace t = generate_trace(s);
  const std::vector<double> d = steps(t, 0);
  // Turns at 0.5, 1.5, ..., 9.5 s.
  EXPECT_EQ(sign_changes(d), 10);
  const double amplitude = 30.0 * 2.0 / 4.0;
  for (const TraceFrame& f : t.frames)
    ASSERT_LE(std::abs(f.view.azimuth_deg - 30.0), amplitude + 1e-9);
  for (double v : d) ASSERT_LE(std::abs(v), 30.0 / 25.0 + 1e-9);
}

TEST(Trace, JumpsAreDiscontinuousBetweenRests) {
  TraceSpec s = spec_of("jumps", 500);
  s.jump_min = 40.0;
  const Trace t = generate_trace(s);
  int jumps = 0, rests = 0;
  for (std::size_t i = 1; i < t.frames.size(); ++i) {
    const double angle = view_direction_angle_deg(t.frames[i - 1].view, t.frames[i].view);
    if (angle == 0.0) {
      ++rests;
    } else {
      ASSERT_GE(angle, 40.0) << "frame " << i;
      // A jump is followed by a rest: no two consecutive jumps.
      if (i + 1 < t.frames.size()) {
        EXPECT_EQ(view_direction_angle_deg(t.frames[i].view, t.frames[i + 1].view), 0.0);
      }
      ++jumps;
    }
  }
  EXPECT_GE(jumps, 10);  // 20 s at a mean dwell of 0.8 s
  EXPECT_GT(rests, jumps);
  EXPECT_EQ(summarize(t).jumps, jumps);
  expect_constant(t, 2);
}

TEST(Trace, ZoomIsMonotonicInDistance) {
  TraceSpec s = spec_of("zoom-in");
  s.zoom_factor = 2.5;
  const Trace in = generate_trace(s);
  for (double d : steps(in, 2)) ASSERT_LT(d, 0.0);
  EXPECT_NEAR(in.frames.back().view.distance, 3.0 / 2.5, 1e-12);
  s.kind = "zoom-out";
  const Trace out = generate_trace(s);
  for (double d : steps(out, 2)) ASSERT_GT(d, 0.0);
  EXPECT_NEAR(out.frames.back().view.distance, 3.0 * 2.5, 1e-12);
  expect_constant(in, 0);
  expect_constant(out, 1);
}

TEST(Trace, FocusAndApertureSweepsCoverTheirRanges) {
  TraceSpec s = spec_of("focus-sweep");
  s.focus_min = -0.3;
  s.focus_max = 0.7;
  const Trace f = generate_trace(s);
  for (double d : steps(f, 4)) ASSERT_GT(d, 0.0);
  EXPECT_EQ(f.frames.front().view.focus, -0.3);
  EXPECT_NEAR(f.frames.back().view.focus, 0.7, 1e-12);
  expect_constant(f, 0);
  expect_constant(f, 5);
  s.kind = "aperture-sweep";
  s.aperture_min = 0.5;
  s.aperture_max = 4.0;
  const Trace a = generate_trace(s);
  for (double d : steps(a, 5)) ASSERT_GT(d, 0.0);
  EXPECT_EQ(a.frames.front().view.aperture, 0.5);
  EXPECT_NEAR(a.frames.back().view.aperture, 4.0, 1e-12);
  expect_constant(a, 4);
}

TEST(Trace, SessionMixesEveryKindOfMotion) {
  const Trace t = generate_trace(spec_of("session", 750));  // 30 s: about three rounds
  const TraceSummary s = summarize(t);
  EXPECT_GT(s.rest_frames, 0);
  EXPECT_GE(s.jumps, 1);
  EXPECT_GE(s.azimuth_reversals, 1);
  for (int p : {0, 1, 2, 4, 5}) EXPECT_GT(s.max[p], s.min[p]) << ViewParams::name(p);
  EXPECT_EQ(s.max[3], s.min[3]);  // fov stays
  for (const TraceFrame& f : t.frames) {
    ASSERT_LE(std::abs(f.view.elevation_deg), 75.0 + 1e-9);
    ASSERT_GE(f.view.distance, 1.3 - 1e-9);
    ASSERT_LE(f.view.distance, 6.0 + 1e-9);
  }
}

TEST(Trace, StartViewAndApertureAreKept) {
  TraceSpec s = spec_of("orbit");
  s.start.aperture = 2.0;
  s.start.elevation_deg = -10.0;
  s.start.fov_deg = 45.0;
  const Trace t = generate_trace(s);
  for (const TraceFrame& f : t.frames) {
    ASSERT_EQ(f.view.aperture, 2.0);
    ASSERT_EQ(f.view.elevation_deg, -10.0);
    ASSERT_EQ(f.view.fov_deg, 45.0);
  }
  EXPECT_NE(t.generator.find("--aperture 2"), std::string::npos) << t.generator;
}

TEST(Trace, BadGeneratorParametersAreRejected) {
  try {
    generate_trace(spec_of("spiral"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spiral"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("zigzag"), std::string::npos);  // lists the kinds
  }
  EXPECT_THROW(generate_trace(spec_of("orbit", 1)), Error);
  EXPECT_THROW(generate_trace(spec_of("reversal", 2)), Error);
  EXPECT_THROW(generate_trace(spec_of("orbit", 2000000)), Error);
  auto with = [](auto change) {
    TraceSpec s = spec_of("orbit");
    change(s);
    return s;
  };
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.fps = 0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.fps = NAN; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.speed = INFINITY; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.zoom_factor = 1.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.focus_min = 1.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.aperture_min = -1.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.jump_min = 0.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.start.fov_deg = 180.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.start.distance = 0.0; })), Error);
  EXPECT_THROW(generate_trace(with([](TraceSpec& s) { s.start.aperture = -0.5; })), Error);
}

TEST(Trace, InvalidTracesGiveErrorsNamingFileAndFrame) {
  ASSERT_NO_THROW(trace_from_json(trace_text(), "t.json"));
  expect_error("{\"frames\": [", {"not valid JSON"});
  expect_error("", {"not valid JSON"});
  expect_error("[1, 2]", {"object"});
  expect_error("{\"frame_rate\": 25}", {"missing \"frames\""});
  expect_error("{\"frame_rate\": 25, \"frames\": {}}", {"not an array"});
  expect_error("{\"frame_rate\": 25, \"frames\": []}", {"no frames"});
  expect_error("{\"frames\": []}", {"frame_rate"});
  expect_error("{\"frame_rate\": 0, \"frames\": [{}]}", {"frame rate"});
  expect_error("{\"format\": \"png\", \"frame_rate\": 25, \"frames\": []}", {"format"});
  expect_error("{\"version\": 7, \"frame_rate\": 25, \"frames\": []}", {"version 7"});
  expect_error("{\"frame_rate\": 25, \"frames\": [3]}", {"frame 0", "not a JSON object"});
  expect_error(trace_text(2, "distance", "<missing>"), {"frame 2", "missing \"distance\""});
  expect_error(trace_text(1, "time", "<missing>"), {"frame 1", "missing \"time\""});
  expect_error(trace_text(3, "fov", "\"wide\""), {"frame 3", "\"fov\" is not a number"});
  expect_error(trace_text(2, "time", "0.04"), {"frame 2", "not after frame 1"});
  expect_error(trace_text(3, "time", "0.01"), {"frame 3", "not after frame 2"});
  expect_error(trace_text(0, "time", "-1"), {"frame 0", "time"});
  expect_error(trace_text(1, "azimuth", "NaN"), {"not valid JSON"});  // JSON has no NaN
  expect_error(trace_text(1, "azimuth", "1e999"), {"not valid JSON", "overflow"});
  expect_error(trace_text(2, "fov", "0"), {"frame 2", "fov 0", "(0, 180)"});
  expect_error(trace_text(2, "fov", "180"), {"frame 2", "fov 180"});
  expect_error(trace_text(1, "fov", "-5"), {"frame 1", "fov -5"});
  expect_error(trace_text(3, "distance", "0"), {"frame 3", "distance 0"});
  expect_error(trace_text(3, "distance", "-2"), {"frame 3", "distance -2"});
  expect_error(trace_text(1, "aperture", "-0.25"), {"frame 1", "aperture -0.25"});
}

TEST(Trace, ValidationCatchesInMemoryNaNAndInf) {
  Trace t = generate_trace(spec_of("orbit", 10));
  t.frames[4].view.focus = NAN;
  try {
    validate_trace(t, "mem");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 4: focus is not finite"), std::string::npos)
        << e.what();
  }
  t.frames[4].view.focus = 0.0;
  t.frames[6].time_s = INFINITY;
  EXPECT_THROW(validate_trace(t), Error);
  EXPECT_THROW(trace_to_json(t), Error);
}

TEST(Trace, ReadingMissingOrUnreadableFilesNamesThem) {
  const fs::path dir = temp_folder("read");
  for (const fs::path& p : {dir / "nothing.json", dir}) {
    try {
      read_trace(p.string());
      FAIL() << p;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
  }
  std::ofstream(dir / "text.json") << "orbit at 30 deg/s";
  try {
    read_trace((dir / "text.json").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("text.json: not valid JSON"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Trace, DescribeSummarisesTheMotion) {
  const Trace t = generate_trace(spec_of("reversal"));
  const std::string d = describe(t);
  EXPECT_NE(d.find("250 at 25 frames/s"), std::string::npos) << d;
  EXPECT_NE(d.find("1 azimuth reversals"), std::string::npos) << d;
  EXPECT_NE(d.find("lfcvr trace generate --kind reversal"), std::string::npos) << d;
  const TraceSummary s = summarize(t);
  EXPECT_NEAR(s.max_rate[0], 30.0, 1e-6);
  EXPECT_NEAR(s.duration_s, 249.0 / 25.0, 1e-12);
  EXPECT_EQ(view_direction_angle_deg(t.frames[0].view, t.frames[0].view), 0.0);
  ViewParams a, b;
  b.azimuth_deg = a.azimuth_deg + 180.0;
  b.elevation_deg = -a.elevation_deg;
  EXPECT_NEAR(view_direction_angle_deg(a, b), 180.0, 1e-9);
}

TEST(Trace, OversizedTracesAreClearErrorsNotBadAlloc) {
  // A 5-million-frame trace ended in bad_alloc; now the size is checked first.
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("lfc_huge_trace_" + std::to_string(::getpid()));
  { std::ofstream(path.string()) << "{"; }
  std::filesystem::resize_file(path, kMaxTraceFileBytes + 1);  // sparse: costs no disk
  try {
    read_trace(path.string());
    FAIL() << "huge trace accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a trace may have"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  Trace t;
  t.frames.resize(kMaxTraceFrames + 1);
  for (std::size_t i = 0; i < t.frames.size(); ++i) t.frames[i].time_s = double(i);
  try {
    validate_trace(t, "long.json");
    FAIL() << "too many frames accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("long.json: 1000001 frames"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace lfc
