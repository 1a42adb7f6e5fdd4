// The headless session: idle budgets, reproducibility on the model clock, pauses.
#include <gtest/gtest.h>

#include "tests/engine/analytic_renderer.h"
#include "vtklfc/core/error.h"
#include "vtklfc/engine/session.h"

namespace lfc::testing {
namespace {

using engine::IdleBudget;

TEST(Session, IdleBudgetParses) {
  EXPECT_EQ(IdleBudget::parse("50%").unit, IdleBudget::Unit::Share);
  EXPECT_DOUBLE_EQ(IdleBudget::parse("50%").amount, 0.5);
  EXPECT_EQ(IdleBudget::parse("8ms").unit, IdleBudget::Unit::Milliseconds);
  EXPECT_DOUBLE_EQ(IdleBudget::parse("32pages").amount, 32.0);
  EXPECT_EQ(IdleBudget::parse(IdleBudget::parse("2.5ms").to_string()).amount, 2.5);
  for (const char* bad : {"", "abc", "-5ms", "150%", "0x10pages", "1e400ms", "ms", "5 pages"})
    EXPECT_THROW(IdleBudget::parse(bad), Error) << bad;
}

struct SessionRun {
  std::vector<std::uint64_t> rendered;
  std::vector<double> ssim;
  engine::SessionSummary summary;
};

SessionRun run_once() {
  const LightField lf = cube_light_field(Parameterization::Spherical, 48, 0.5, 16);
  const DiscScene scene = engine_test_scene(lf);
  AnalyticRenderer renderer(lf, scene);
  engine::EngineSettings s = engine_test_settings(64, 48);
  s.upload_budget = Budget::pages(32);
  engine::Engine e(lf, renderer, s);
  engine::SessionSettings ss;
  ss.idle = IdleBudget::parse("24pages");
  const Trace trace = engine::default_session_trace(60, 25.0, 2.0);
  const engine::SessionResult r = engine::run_session(e, renderer, trace, ss);
  SessionRun out;
  for (const engine::SessionFrame& f : r.frames) {
    out.rendered.push_back(f.idle.pages_rendered);
    out.ssim.push_back(f.ssim);
  }
  out.summary = engine::summarize(r);
  return out;
}

TEST(Session, ModelClockRunsAreIdentical) {
  const SessionRun a = run_once(), b = run_once();
  EXPECT_EQ(a.rendered, b.rendered);
  EXPECT_EQ(a.ssim, b.ssim);
  EXPECT_EQ(a.summary.frames, 160u);
  EXPECT_EQ(a.summary.scored, 160u);
  EXPECT_GT(a.summary.pages_rendered, 0u);
  EXPECT_EQ(a.summary.full_frames, 2u);  // one per rest
  EXPECT_GE(a.summary.first_complete_fallback_s, 0.0);
}

TEST(Session, DefaultTraceHasItsRests) {
  const Trace t = engine::default_session_trace(90, 25.0, 2.0);
  ASSERT_EQ(t.frames.size(), 90u + 2u * 50u);
  int rest_frames = 0;
  for (std::size_t i = 1; i < t.frames.size(); ++i)
    if (same_view(t.frames[i].view, t.frames[i - 1].view)) ++rest_frames;
  EXPECT_EQ(rest_frames, 100);
}

TEST(Session, RestShowsTheFullFrame) {
  const LightField lf = cube_light_field(Parameterization::Spherical, 48, 0.5, 16);
  const DiscScene scene = engine_test_scene(lf);
  AnalyticRenderer renderer(lf, scene);
  engine::EngineSettings s = engine_test_settings(64, 48);
  engine::Engine e(lf, renderer, s);
  engine::SessionSettings ss;
  ss.idle = IdleBudget::parse("24pages");
  const Trace trace = engine::default_session_trace(30, 25.0, 1.0);
  const engine::SessionResult r = engine::run_session(e, renderer, trace, ss);
  int rest_frames_scored = 0;
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    if (!same_view(r.frames[i].frame.view, r.frames[i - 1].frame.view)) continue;
    // The rest's first idle rendered the full frame: it wins every pixel from then on.
    EXPECT_TRUE(r.frames[i].frame.full_volume_used) << i;
    EXPECT_DOUBLE_EQ(r.frames[i].ssim, 1.0) << i;
    ++rest_frames_scored;
  }
  EXPECT_EQ(rest_frames_scored, 2 * 25);
}

}  // namespace
}  // namespace lfc::testing
