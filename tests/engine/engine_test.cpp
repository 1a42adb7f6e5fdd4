// The LFCVR loop on an analytic scene: page states, idle-time deadlines, the fallback
// first, cold start, the full-resolution frame at rest, bad input.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "tests/engine/analytic_renderer.h"
#include "vtklfc/core/error.h"
#include "vtklfc/engine/engine.h"

namespace lfc::testing {
namespace {

using engine::Engine;
using engine::EngineSettings;
using engine::ModelClock;

struct Fixture {
  LightField lf = cube_light_field(Parameterization::Spherical, 48, 0.5, 16);
  DiscScene scene = engine_test_scene(lf);
  AnalyticRenderer renderer{lf, scene};
  EngineSettings settings = engine_test_settings(64, 48);
  Fixture(std::uint64_t cache_bytes = 64ull << 20) {
    settings.cache_bytes = cache_bytes;
    settings.upload_budget = Budget::pages(64);
  }
};

ViewParams view_at(double az) {
  ViewParams v;
  v.azimuth_deg = az;
  v.elevation_deg = 25.0;
  v.distance = 3.0;
  v.fov_deg = 40.0;
  return v;
}

// One page of texels per model-clock unit.
ModelClock page_clock(const LightField& lf) {
  return ModelClock(double(lf.page_size()) * lf.page_size(), 0.0);
}

TEST(Engine, ColdStartGivesEveryPixelASource) {
  Fixture f;
  Engine e(f.lf, f.renderer, f.settings);
  const engine::FrameResult& r = e.frame(view_at(30), 0.0);
  EXPECT_GT(r.cache.required, 0u);
  EXPECT_EQ(r.cache.loaded, 0u);  // nothing rendered yet: nothing to load
  EXPECT_EQ(r.cache.not_rendered, r.cache.planned);
  EXPECT_TRUE(r.preview_rendered);
  EXPECT_EQ(r.counts[CompositorSource::None], 0u);
  EXPECT_EQ(r.counts.total(), std::uint64_t(64 * 48));
  EXPECT_GT(r.counts[CompositorSource::Preview], 0u);
  EXPECT_DOUBLE_EQ(r.missing_fraction, 1.0);
  EXPECT_EQ(e.store().missing_count(), f.lf.layout().page_count());
}

TEST(Engine, FallbackIsRenderedBeforeAnyPage) {
  Fixture f;
  Engine e(f.lf, f.renderer, f.settings);
  e.frame(view_at(30), 0.0);
  ModelClock clock = page_clock(f.lf);
  // Far less time than the fallback needs: only fallback images, nearest cameras first.
  const engine::IdleResult r = e.idle(clock, clock.now_ms() + 3.0, false);
  EXPECT_GT(r.fallback_images, 0u);
  EXPECT_LT(r.fallback_images, f.lf.camera_count());
  EXPECT_EQ(r.pages_rendered, 0u);
  EXPECT_FALSE(e.fallback().complete());
  const engine::IdleResult r2 = e.idle(clock, clock.now_ms() + 1e6, false);
  EXPECT_TRUE(e.fallback().complete());
  EXPECT_EQ(r.fallback_images + r2.fallback_images, f.lf.camera_count());
  EXPECT_GT(r2.pages_rendered, 0u);
}

TEST(Engine, PageStatesFollowTheStateDiagram) {
  // A cache of 40 slots: rendered pages beyond it stay stored, not resident.
  Fixture f(40ull * 16 * 16 * 4);
  Engine e(f.lf, f.renderer, f.settings);
  const PageIndex n = f.lf.layout().page_count();
  for (PageIndex p = 0; p < n; ++p) {
    ASSERT_EQ(e.store().state(p), PageState::Missing);
    ASSERT_EQ(e.cache().state(p), CacheState::NotResident);
  }
  // Frames around the stack with idle time between them: more pages are rendered than the
  // cache holds.
  ModelClock clock = page_clock(f.lf);
  engine::IdleResult total;
  for (int i = 0; i < 30; ++i) {
    e.frame(view_at(30 + 6 * i), 0.04 * i);
    const engine::IdleResult r = e.idle(clock, clock.now_ms() + 1e6, false);
    EXPECT_EQ(r.pages_rendered, r.pages_stored + r.pages_empty);
    total += r;
    EXPECT_NO_THROW(e.cache().check_invariants());
  }
  ASSERT_GT(total.pages_loaded, 0u);  // some went straight into the cache
  std::uint64_t resident = 0, stored_not_resident = 0, empty = 0;
  for (PageIndex p = 0; p < n; ++p) {
    const PageState s = e.store().state(p);
    const CacheState c = e.cache().state(p);
    if (s == PageState::Missing) {
      EXPECT_EQ(c, CacheState::NotResident) << p;  // not rendered: reads the fallback
    } else if (s == PageState::Empty) {
      EXPECT_EQ(c, CacheState::Empty) << p;  // rendered, all alpha 0: never a slot
      ++empty;
    } else {
      EXPECT_TRUE(c == CacheState::Resident || c == CacheState::NotResident) << p;
      (c == CacheState::Resident ? resident : stored_not_resident)++;
    }
  }
  EXPECT_EQ(resident, 40u);  // the cache is full
  EXPECT_GT(stored_not_resident, 0u);  // stored, evicted or never loaded
  EXPECT_GT(empty, 0u);
  EXPECT_EQ(empty, e.store().empty_count());

  // Going back: stored pages are loaded again without being rendered again.
  const std::size_t renders_before = f.renderer.rendered_pages.size();
  std::uint32_t reloaded = 0;
  for (int i = 0; i < 10; ++i) reloaded += e.frame(view_at(30 + 6 * i), 2.0 + 0.04 * i).cache.loaded;
  EXPECT_EQ(f.renderer.rendered_pages.size(), renders_before);
  EXPECT_GT(reloaded, 0u);
  EXPECT_NO_THROW(e.cache().check_invariants());
  // Each page was rendered at most once.
  std::vector<PageIndex> pages = f.renderer.rendered_pages;
  std::sort(pages.begin(), pages.end());
  EXPECT_EQ(std::adjacent_find(pages.begin(), pages.end()), pages.end());
}

TEST(Engine, IdleRenderingKeepsItsDeadlineOnTheModelClock) {
  Fixture f;
  Engine e(f.lf, f.renderer, f.settings);
  e.frame(view_at(30), 0.0);
  ModelClock clock = page_clock(f.lf);
  while (!e.fallback().complete()) e.idle(clock, clock.now_ms() + 1.0, false);
  for (int i = 0; i < 5; ++i) {
    const double deadline = clock.now_ms() + 10.0;
    const engine::IdleResult r = e.idle(clock, deadline, false);
    EXPECT_LE(clock.now_ms(), deadline + 1e-9);
    EXPECT_EQ(r.pages_rendered, 10u);  // one unit per page: the time is used, not more
  }
}

// Pages that take real time: the deadline holds on the wall clock within one render.
class SlowRenderer final : public engine::VolumeRenderer {
 public:
  explicit SlowRenderer(AnalyticRenderer& inner) : inner_(inner) {}
  std::string description() const override { return "slow"; }
  ImageRGBA8 render_full(const ViewParams& v, int w, int h) override {
    return inner_.render_full(v, w, h);
  }
  ImageRGBA8 render_preview(const ViewParams& v, int w, int h, double lod) override {
    return inner_.render_preview(v, w, h, lod);
  }
  engine::RenderWork render_pages(const PageIndex* p, std::size_t n, PageStore& s) override {
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::microseconds(500) * n);
    engine::RenderWork w = inner_.render_pages(p, n, s);
    w.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return w;
  }
  engine::RenderWork render_fallback_image(std::uint32_t k, FallbackLightField& fb) override {
    return inner_.render_fallback_image(k, fb);
  }

 private:
  AnalyticRenderer& inner_;
};

TEST(Engine, IdleRenderingKeepsItsDeadlineOnTheWallClock) {
  Fixture f;
  SlowRenderer slow(f.renderer);
  Engine e(f.lf, slow, f.settings);
  e.frame(view_at(30), 0.0);
  engine::WallClock clock;
  e.idle(clock, clock.now_ms() + 1e5, false);  // fallback + a first measured rate
  e.frame(view_at(60), 0.04);
  double worst_overrun = 0.0;
  std::uint64_t rendered = 0;
  for (int i = 0; i < 5; ++i) {
    const double deadline = clock.now_ms() + 20.0;
    rendered += e.idle(clock, deadline, false).pages_rendered;
    worst_overrun = std::max(worst_overrun, clock.now_ms() - deadline);
  }
  EXPECT_GT(rendered, 0u);
  // A run is capped from the measured rate (0.5 ms a page): the overrun stays far below the
  // 32 ms an uncapped run of 64 pages would take.
  EXPECT_LT(worst_overrun, 15.0);
}

TEST(Engine, PauseShowsTheFullFrameAndMakesTheViewResident) {
  Fixture f;
  Engine e(f.lf, f.renderer, f.settings);
  const ViewParams v = view_at(30);
  e.frame(v, 0.0);
  ModelClock clock = page_clock(f.lf);
  const engine::IdleResult r = e.idle(clock, clock.now_ms() + 5000.0, true);
  EXPECT_TRUE(r.full_frame_rendered);
  EXPECT_TRUE(e.fallback().complete());
  const engine::FrameResult& rest = e.frame(v, 2.0);
  EXPECT_TRUE(rest.full_volume_used);
  EXPECT_EQ(rest.cache.missing, 0u);  // every page the view reads is resident
  EXPECT_EQ(rest.counts[CompositorSource::FullVolume], std::uint64_t(64 * 48));
  EXPECT_EQ(e.composed().colour.pixels, f.renderer.render_full(v, 64, 48).pixels);
  // Moving on: the frame comes from resident pages, not the preview, near the rest view.
  const engine::FrameResult& moved = e.frame(view_at(30.5), 2.04);
  EXPECT_FALSE(moved.full_volume_used);
  EXPECT_LT(moved.missing_fraction, 0.05);
  EXPECT_GT(moved.source_fraction(CompositorSource::FullLightField), 0.9);
}

TEST(Engine, RestingFrameInBandsIsTheFullFrameAndKeepsTheDeadline) {
  Fixture f;
  EngineSettings s = f.settings;
  s.full_frame_in_bands = true;
  Engine e(f.lf, f.renderer, s);
  const ViewParams v = view_at(30);
  e.frame(v, 0.0);
  // A model clock where the 64 x 48 frame takes 48 ms (64 texels a ms: a row a ms): a
  // 10 ms slice renders a band of about 10 rows, never the whole frame.
  ModelClock clock(64.0, 0.0);
  std::uint64_t slices = 0;
  bool done = false;
  while (!done && slices < 100) {
    const double deadline = clock.now_ms() + 10.0;
    const engine::IdleResult r = e.idle(clock, deadline, true);
    ++slices;
    done = r.full_frame_rendered;
    if (!done) {
      EXPECT_FALSE(e.full_frame_valid_for(v));
    }
    // At most one band of the fewest rows (2) past the deadline.
    EXPECT_LE(clock.now_ms() - deadline, 2.0 + 1e-9);
  }
  ASSERT_TRUE(done);
  EXPECT_GE(slices, 4u);
  const engine::FrameResult& rest = e.frame(v, 2.0);
  EXPECT_TRUE(rest.full_volume_used);
  EXPECT_EQ(e.composed().colour.pixels, f.renderer.render_full(v, 64, 48).pixels);
  // A view change mid-frame starts the bands over for the new view.
  const ViewParams w = view_at(40);
  e.frame(w, 2.04);
  e.idle(clock, clock.now_ms() + 10.0, true);
  EXPECT_FALSE(e.full_frame_valid_for(w));
  e.frame(view_at(50), 2.08);
  for (int i = 0; i < 100 && !e.full_frame_valid_for(view_at(50)); ++i)
    e.idle(clock, clock.now_ms() + 10.0, true);
  ASSERT_TRUE(e.full_frame_valid_for(view_at(50)));
  e.frame(view_at(50), 3.0);
  EXPECT_EQ(e.composed().colour.pixels, f.renderer.render_full(view_at(50), 64, 48).pixels);
}

TEST(Engine, PagesAndFallbackImagesInBandsKeepTheDeadlineAndAreTheWholeRenders) {
  Fixture f;
  f.renderer.bands = true;
  EngineSettings s = f.settings;
  s.pages_in_bands = true;
  Engine e(f.lf, f.renderer, s);
  e.frame(view_at(30), 0.0);
  // 4 texels a model ms and 1 ms a render: a 16 x 16 page takes 65 ms, a fallback image
  // more than a 10 ms slice too, so both render in bands across slices.
  const std::uint32_t P = f.lf.layout().page_size();
  ModelClock clock(4.0, 1.0);
  const double worst_band_ms = 1.0 + 4.0 * P / 4.0;  // the fewest rows (4) of a page
  double worst_overrun = 0.0;
  int slices = 0;
  while ((!e.fallback().complete() || e.stats().pages_rendered < 12) && slices < 4000) {
    const double deadline = clock.now_ms() + 10.0;
    e.idle(clock, deadline, false);
    worst_overrun = std::max(worst_overrun, clock.now_ms() - deadline);
    ++slices;
  }
  ASSERT_TRUE(e.fallback().complete());
  ASSERT_GE(e.stats().pages_rendered, 12u);
  EXPECT_LE(worst_overrun, worst_band_ms + 1e-9);
  EXPECT_GT(f.renderer.page_bands, 2 * int(e.stats().pages_rendered));  // several bands a page
  EXPECT_GT(f.renderer.fallback_bands, int(f.lf.camera_count()));
  EXPECT_EQ(f.renderer.fallback_images, 0);  // no image fits a slice whole
  // Every page and fallback image is what one whole render gives.
  PageStore whole(f.lf.layout());
  FallbackLightField whole_fb(f.lf);
  AnalyticRenderer reference(f.lf, f.scene);
  std::uint32_t compared = 0;
  for (PageIndex p = 0; p < f.lf.layout().page_count(); ++p) {
    if (e.store().state(p) == PageState::Missing) continue;
    reference.render_pages(&p, 1, whole);
    ASSERT_EQ(e.store().state(p), whole.state(p)) << "page " << p;
    if (whole.state(p) == PageState::Stored) {
      ASSERT_EQ(std::memcmp(e.store().texels(p), whole.texels(p), whole.page_bytes()), 0) << "page " << p;
      ++compared;
    }
  }
  EXPECT_GT(compared, 0u);
  for (std::uint32_t k = 0; k < f.lf.camera_count(); ++k) reference.render_fallback_image(k, whole_fb);
  EXPECT_EQ(e.fallback().data(), whole_fb.data());
}

TEST(Engine, ALongRestRendersPagesOfViewsFartherAround) {
  Fixture f;
  auto rendered_at_rest = [&](int rings) {
    EngineSettings s = f.settings;
    s.rest_rings = rings;
    Engine e(f.lf, f.renderer, s);
    e.frame(view_at(30), 0.0);
    ModelClock clock = page_clock(f.lf);
    std::uint64_t pages = 0;
    for (int i = 0; i < 200; ++i) pages += e.idle(clock, clock.now_ms() + 50.0, true).pages_rendered;
    return std::make_pair(pages, e.store().missing_count());
  };
  const auto [ranked_only, left_ranked] = rendered_at_rest(0);
  const auto [widened, left_widened] = rendered_at_rest(30);
  EXPECT_GT(ranked_only, 0u);
  EXPECT_GT(widened, ranked_only);  // the rest went on rendering
  EXPECT_LT(left_widened, left_ranked);
  // Moving on to a view 20 degrees away: its pages are already rendered.
  EngineSettings s = f.settings;
  Engine e(f.lf, f.renderer, s);
  e.frame(view_at(30), 0.0);
  ModelClock clock = page_clock(f.lf);
  for (int i = 0; i < 200; ++i) e.idle(clock, clock.now_ms() + 50.0, true);
  const engine::FrameResult& moved = e.frame(view_at(50), 10.0);
  EXPECT_EQ(moved.cache.not_rendered, 0u);
}

// Depth layers come with the fallback images (the box's depth ranges are on the cameras
// from the start), and once every page is resident a view whose focal plane misses the
// scene's surface is registered by them: nearer the full frame than focal-plane sampling.
TEST(Engine, DepthLayersComeWithTheFallbackAndRegisterOffFocusViews) {
  Fixture f;
  f.renderer.depth = true;
  f.settings.preview = engine::PreviewMode::Never;
  ViewParams v = view_at(33);
  v.focus = 0.45;  // the focal plane in front of the disc
  double error[2] = {0, 0};
  for (int with_depth = 0; with_depth < 2; ++with_depth) {
    EngineSettings s = f.settings;
    s.depth_factor = with_depth ? 4u : 0u;
    Engine e(f.lf, f.renderer, s);
    EXPECT_EQ(e.depth_layers(), with_depth == 1);
    for (std::uint32_t k = 0; k < f.lf.camera_count(); ++k)
      EXPECT_EQ(e.light_field().camera(k).has_depth(), with_depth == 1);
    ModelClock clock = page_clock(f.lf);
    e.frame(v, 0.0);
    const int depth_before = f.renderer.depth_images;
    // Everything: the fallback with its layers, then every page of the view.
    for (int i = 0; i < 400 && (!e.fallback_complete() || e.store().missing_count() > 0); ++i)
      e.idle(clock, clock.now_ms() + 1e6, false);
    ASSERT_TRUE(e.fallback_complete());
    EXPECT_EQ(f.renderer.depth_images - depth_before,
              with_depth ? int(f.lf.camera_count()) : 0);
    const engine::FrameResult& r = e.frame(v, 1.0, false);
    EXPECT_EQ(r.missing_fraction, 0.0);
    const ImageRGBA8 full = f.renderer.render_full(v, 64, 48);
    double sum = 0;
    for (std::size_t i = 0; i < full.pixels.size(); ++i)
      sum += std::abs(int(full.pixels[i]) - int(e.composed().colour.pixels[i]));
    error[with_depth] = sum / double(full.pixels.size());
  }
  std::printf("mean abs error against the full frame: focal plane %.3f, depth layers %.3f\n",
              error[0], error[1]);
  EXPECT_LT(error[1], 0.5 * error[0]);
}

// Two translucent textured discs, one behind the other (planes z = centre.z -/+ gap / 2):
// what one depth per texel cannot register, and depth slabs can.
struct TwoDiscScene : Scene {
  DiscScene discs[2];
  double alpha = 0.6;
  TwoDiscScene(const LightField& lf, double gap) {
    for (int i = 0; i < 2; ++i) {
      discs[i] = engine_test_scene(lf);
      discs[i].centre.z += (i == 0 ? -0.5 : 0.5) * gap;
      discs[i].period = i == 0 ? 5.0 : 3.5;
    }
  }
  // The discs the ray crosses inside [near, far) of depth along n, nearest first.
  int crossings(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& n, double near,
                double far, double t[2], int which[2]) const {
    int m = 0;
    for (int i = 0; i < 2; ++i) {
      double ti;
      if (!discs[i].hit(o, d, ti)) continue;
      const double depth = ti * glm::dot(d, n);
      if (depth < near || depth >= far) continue;
      t[m] = ti;
      which[m++] = i;
    }
    if (m == 2 && t[1] < t[0]) {
      std::swap(t[0], t[1]);
      std::swap(which[0], which[1]);
    }
    return m;
  }
  glm::dvec4 trace_within(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& n,
                          double near, double far) const override {
    double t[2];
    int which[2];
    const int m = crossings(o, d, n, near, far, t, which);
    glm::dvec4 c(0.0);
    for (int i = 0; i < m; ++i)  // front to back, premultiplied
      c += (1.0 - c.a) * alpha * discs[which[i]].colour_at(o + t[i] * d);
    return c;
  }
  glm::dvec4 trace(const glm::dvec3& o, const glm::dvec3& d) const override {
    return trace_within(o, d, d, -1e300, 1e300);
  }
  // Half the opacity is reached at the first disc (alpha 0.6).
  bool hit_within(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& n, double near,
                  double far, double& t) const override {
    double ts[2];
    int which[2];
    if (crossings(o, d, n, near, far, ts, which) == 0) return false;
    t = ts[0];
    return true;
  }
  bool hit(const glm::dvec3& o, const glm::dvec3& d, double& t) const override {
    return hit_within(o, d, d, -1e300, 1e300, t);
  }
};

// Depth slabs in the engine: each camera imaged as two slabs (pages, fallback images and
// depth layers of their own), the frame composites each candidate's slabs. On two
// translucent discs seen between cameras, one depth per texel registers only the front
// disc; two slabs register both. Measured as the error above what one opaque disc (one
// surface, which one depth registers) leaves: the texture's resampling.
TEST(Engine, DepthSlabsRegisterTwoTranslucentLayersBetweenCameras) {
  const LightField whole = cube_light_field(Parameterization::Spherical, 48, 0.5, 16);
  EngineSettings s = engine_test_settings(64, 48);
  s.preview = engine::PreviewMode::Never;
  s.cache_bytes = 64ull << 20;
  s.upload_budget = Budget::pages(4096);
  // Mean absolute error (byte levels) of the composed frames of three views against the
  // full frames, with every page and layer rendered.
  auto error_of = [&](const LightField& lf, const Scene& scene) {
    AnalyticRenderer renderer(lf, scene);
    renderer.depth = true;
    Engine e(lf, renderer, s);
    EXPECT_EQ(e.light_field().slab_count(), lf.slab_count());
    EXPECT_TRUE(e.depth_layers());
    ModelClock clock = page_clock(lf);
    double sum = 0.0;
    int frames = 0;
    for (const double az : {17.0, 41.0, 74.0}) {
      const ViewParams v = view_at(az);
      e.frame(v, frames * 1.0);
      for (int i = 0; i < 400 && (!e.fallback_complete() || e.store().missing_count() > 0); ++i)
        e.idle(clock, clock.now_ms() + 1e6, false);
      EXPECT_TRUE(e.fallback_complete());
      EXPECT_EQ(renderer.fallback_images, int(lf.image_count()));
      EXPECT_EQ(renderer.depth_images, int(lf.image_count()));
      const engine::FrameResult& r = e.frame(v, frames * 1.0 + 0.5, false);
      EXPECT_EQ(r.missing_fraction, 0.0);
      EXPECT_EQ(r.counts[CompositorSource::FullLightField], std::uint64_t(64 * 48));
      const ImageRGBA8 full = renderer.render_full(v, 64, 48);
      for (std::size_t i = 0; i < full.pixels.size(); ++i)
        sum += std::abs(int(full.pixels[i]) - int(e.composed().colour.pixels[i]));
      ++frames;
    }
    return sum / double(frames * 64 * 48 * 4);
  };
  TwoDiscScene one_disc(whole, 0.0);  // the two discs in one plane: one opaque surface
  one_disc.alpha = 1.0;
  const TwoDiscScene two_discs(whole, 8.0);
  const double floor = error_of(whole, one_disc);
  const double one_depth = error_of(whole, two_discs);
  const double slabs = error_of(whole.with_slabs(2), two_discs);
  std::printf("mean abs error against the full frame: one opaque disc %.3f; two translucent "
              "discs: one depth %.3f, two slabs %.3f\n",
              floor, one_depth, slabs);
  EXPECT_GT(one_depth - floor, 0.2);
  EXPECT_LT(slabs - floor, 0.3 * (one_depth - floor));
}

// A viewer's engine takes the layers from a background thread at idle calls; the frames
// are the same as with layers rendered on the idle clock once all are in.
TEST(Engine, DepthLayersFromABackgroundThreadArriveAtIdleCalls) {
  Fixture f;
  f.renderer.depth = true;
  f.settings.preview = engine::PreviewMode::Never;
  ViewParams v = view_at(33);
  v.focus = 0.45;
  std::vector<std::uint8_t> colour[2];
  for (int background = 0; background < 2; ++background) {
    EngineSettings s = f.settings;
    s.depth_in_background = background == 1;
    Engine e(f.lf, f.renderer, s);
    ModelClock clock = page_clock(f.lf);
    e.frame(v, 0.0);
    const int before = f.renderer.depth_images;
    std::uint64_t taken = 0;
    for (int i = 0; i < 4000 && (!e.fallback_complete() || e.store().missing_count() > 0); ++i) {
      taken += e.idle(clock, clock.now_ms() + 1e6, false).depth_images;
      if (background) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_TRUE(e.fallback_complete());
    EXPECT_EQ(taken, f.lf.camera_count());
    // In the background the layers come from the source, not render_depth_image.
    EXPECT_EQ(f.renderer.depth_images - before, background ? 0 : int(f.lf.camera_count()));
    e.frame(v, 1.0, false);
    colour[background] = e.composed().colour.pixels;
  }
  EXPECT_EQ(colour[0], colour[1]);
}

TEST(Engine, RefusesWhatItCannotServe) {
  Fixture f;
  {
    EngineSettings s = f.settings;
    s.width = 0;
    EXPECT_THROW(Engine(f.lf, f.renderer, s), Error);
  }
  Engine e(f.lf, f.renderer, f.settings);
  ViewParams inside = view_at(30);
  inside.distance = 0.2;
  EXPECT_THROW(e.frame(inside, 0.0), Error);
  ViewParams nan = view_at(30);
  nan.azimuth_deg = std::nan("");
  EXPECT_THROW(e.frame(nan, 0.0), Error);
  e.frame(view_at(30), 1.0);
  EXPECT_THROW(e.frame(view_at(31), 1.0), Error);  // the clock must advance
  EXPECT_THROW(e.frame(view_at(31), 0.5), Error);
  EXPECT_NO_THROW(e.frame(view_at(31), 1.04));
  EngineSettings bad = f.settings;
  bad.backend = "opencl";
  EXPECT_THROW(Engine(f.lf, f.renderer, bad), Error);
}

}  // namespace
}  // namespace lfc::testing
