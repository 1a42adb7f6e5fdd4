#include "vtklfc/core/lightfield/page_testing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "lf_test_scene.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

namespace lfc {
namespace {

// Under AddressSanitizer (6x slower) a quarter of the random views: memory safety is
// what that run checks; the full counts run in the normal build.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kViewDivisor = 4;
#else
constexpr int kViewDivisor = 1;
#endif

LightField make_lf(Parameterization kind, std::uint32_t n, double texel, std::uint32_t page) {
  return testing::cube_light_field(kind, n, texel, page);
}

struct Tightness {
  double ratio_sum = 0.0, ratio_max = 0.0, tested = 0.0, read = 0.0;
  int views = 0, nonempty = 0;
  void add(std::size_t t, std::size_t r) {
    ++views;
    if (r == 0) return;
    ++nonempty;
    const double q = double(t) / double(r);
    ratio_sum += q;
    ratio_max = std::max(ratio_max, q);
    tested += double(t);
    read += double(r);
  }
  double mean() const { return nonempty ? ratio_sum / nonempty : 0.0; }
  void print(const char* what, std::uint32_t tile) const {
    std::printf(
        "%s T=%u: %d views (%d reading pages): tested/read mean %.3f, max %.1f, pooled %.3f\n",
        what, tile, views, nonempty, mean(), ratio_max, tested / read);
  }
};

enum class Views {
  Any,        ///< everything: tiny viewports at wide fields of view included
  Realistic,  ///< pixel footprint at C within [0.5, 2] texels, as the resolution rule makes it
  Zoom,       ///< zoomed far in and out: distance 1.05-20 bounding radii, fov 5-90 degrees
};

/// Every page ray sampling reads is among the tested pages; collects the tightness.
void check_conservative(const LightField& lf, std::uint32_t tile, int views, std::uint32_t seed,
                        Views kind, bool top_down, Tightness& stats,
                        const DepthView& depth = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  PageTester tester;
  std::vector<PageIndex> tested, read;
  views /= kViewDivisor;
  for (int i = 0; i < views; ++i) {
    ViewParams v = testing::random_view(rng);
    if (top_down) v.elevation_deg = 60.0 + 30.0 * uni(rng);
    int w = 0, h = 0;
    if (kind == Views::Any) {
      w = 8 + int(88 * uni(rng));
      h = 8 + int(88 * uni(rng));
    } else if (kind == Views::Zoom) {
      // Log-uniform, so both ends are as well covered as the middle: the eye just outside
      // the volume (inside U) up to far outside U, telephoto to wide angle.
      v.distance = 1.05 * std::pow(20.0 / 1.05, uni(rng));
      v.fov_deg = 5.0 * std::pow(18.0, uni(rng));
      v.focus = (uni(rng) - 0.3) * 1.5 * std::min(v.distance, 3.0);
      h = 16 + int(80 * uni(rng));
      w = int(h * (1.0 + uni(rng)));
    } else {
      h = 32 + int(64 * uni(rng));
      w = int(h * (1.0 + uni(rng)));
      const double s = 0.5 * std::pow(4.0, uni(rng));
      const double tan_half = s * lf.texel_size() * h / (2.0 * v.distance * lf.bounding_radius());
      v.fov_deg = std::clamp(2.0 * std::atan(tan_half) * 180.0 / 3.14159265358979, 10.0, 90.0);
    }
    const RenderParams p = make_render_params(v, lf, w, h);
    // Ray sampling always runs on T = 16 lists; page testing may use another T.
    TileCandidates render_tiles;
    build_tile_candidates(lf, p, 16, render_tiles);
    pages_read_exact(lf, p, render_tiles, read, depth);
    tester.run(lf, p, tile, tested);
    ASSERT_TRUE(std::is_sorted(tested.begin(), tested.end()));
    ASSERT_TRUE(std::adjacent_find(tested.begin(), tested.end()) == tested.end());
    std::vector<PageIndex> lost;
    std::set_difference(read.begin(), read.end(), tested.begin(), tested.end(),
                        std::back_inserter(lost));
    ASSERT_TRUE(lost.empty()) << lost.size() << " pages read but not tested; view " << i << ": az "
                              << v.azimuth_deg << " el " << v.elevation_deg << " dist "
                              << v.distance << " fov " << v.fov_deg << " focus " << v.focus
                              << " aperture " << v.aperture << " viewport " << w << "x" << h
                              << " first lost page " << lost[0];
    stats.add(tested.size(), read.size());
  }
}

// Tightness: tested/read is about 1 where pixels sample the light field about once per
// texel (the resolution rule); it grows where pixels skip pages (tiny viewports at wide
// fields of view, or a focal plane through the cameras, where one pixel step jumps many
// texels): page testing bounds the continuous footprint of a tile, sampling reads the
// discrete pixel centres. The bound below is for the realistic regime.
TEST(PageTesting, IsConservativeOnRandomSphericalViews) {
  const LightField lf = make_lf(Parameterization::Spherical, 60, 0.9, 8);
  for (const std::uint32_t tile : {16u, 5u, 64u}) {
    Tightness any, real;
    check_conservative(lf, tile, tile == 16 ? 800 : 250, 100 + tile, Views::Any, false, any);
    check_conservative(lf, tile, tile == 16 ? 400 : 150, 300 + tile, Views::Realistic, false, real);
    any.print("spherical, any view", tile);
    real.print("spherical, realistic", tile);
    EXPECT_GT(any.nonempty, any.views / 2);
    EXPECT_GT(real.nonempty, real.views / 2);
    EXPECT_LT(real.mean(), 2.0);
    EXPECT_LT(real.tested / real.read, 1.3);
  }
}

TEST(PageTesting, IsConservativeOnRandomTwoPlaneViews) {
  const LightField lf = make_lf(Parameterization::TwoPlane, 25, 0.7, 8);
  for (const std::uint32_t tile : {16u, 64u}) {
    Tightness any, real;
    check_conservative(lf, tile, tile == 16 ? 600 : 200, 200 + tile, Views::Any, false, any);
    check_conservative(lf, tile, tile == 16 ? 400 : 150, 400 + tile, Views::Realistic, true, real);
    any.print("two-plane, any view", tile);
    real.print("two-plane, top-down (elevation 60-90) realistic", tile);
    EXPECT_GT(any.nonempty, any.views / 4);
    EXPECT_GT(real.nonempty, real.views / 2);
    // T = 64 keeps a few views with the focal plane near U, where single pixel steps
    // cross many pages, far above 2: only the pooled ratio is bounded there.
    if (tile == 16) {
      EXPECT_LT(real.mean(), 2.0);
    }
    EXPECT_LT(real.tested / real.read, 1.4);
  }
}

// The zoom extremes: far outside U (the volume a few pixels wide) and inside U next to
// the volume, at telephoto and wide-angle fields of view.
TEST(PageTesting, IsConservativeOnZoomedViews) {
  const LightField sphere = make_lf(Parameterization::Spherical, 60, 0.9, 8);
  const LightField plane = make_lf(Parameterization::TwoPlane, 25, 0.7, 8);
  for (const std::uint32_t tile : {16u, 64u}) {
    Tightness s, p;
    check_conservative(sphere, tile, tile == 16 ? 500 : 250, 500 + tile, Views::Zoom, false, s);
    check_conservative(plane, tile, tile == 16 ? 300 : 150, 600 + tile, Views::Zoom, true, p);
    s.print("spherical, zoomed", tile);
    p.print("two-plane, top-down zoomed", tile);
    EXPECT_GT(s.nonempty, s.views / 2);
    EXPECT_GT(p.nonempty, p.views / 4);
  }
}

/// Depth layers of noise: every texel a random depth across the box's depth range in the
/// camera (far more varied than any real layer, so samples land anywhere in the slab).
// With the quartile planes: at aperture 0 ray sampling also reads where the ray meets them
// (the spread), and page testing must cover those reads too.
// With depth slabs, slab s of S gets the s-th of S equal parts of that range (each image
// its own depth range, as the slabs' layers have).
DepthField noise_depth(LightField& lf, std::uint32_t factor, std::uint32_t seed) {
  DepthField field(lf, factor, DepthField::kPlanesWithQuartiles);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  const double slabs = double(lf.slab_count());
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    const LFCamera& c = lf.camera(k);
    const double mid = glm::dot(lf.bounds().center() - glm::dvec3(c.centre), glm::dvec3(c.normal));
    const double r = lf.bounding_radius();
    const double s = double(lf.slab_of_image(k).index);
    std::vector<float> d(std::size_t(field.planes()) * field.width(k) * field.height(k));
    for (float& x : d) x = float(mid - r + 2.0 * r * (s + uni(rng)) / slabs);
    field.set_image(k, d.data());
  }
  std::vector<float> near(lf.image_count()), far(lf.image_count());
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) field.range(k, near[k], far[k]);
  lf.set_depth_ranges(near, far);
  return field;
}

// Depth-aware sampling takes a candidate's sample where the ray meets that camera's depth
// layer; page testing covers the slab between its depth range's ends beside the focal
// footprint. Noise layers send samples anywhere in the slab.
TEST(PageTesting, IsConservativeWithDepthLayers) {
  for (const Parameterization kind : {Parameterization::Spherical, Parameterization::TwoPlane}) {
    LightField lf = kind == Parameterization::Spherical ? make_lf(kind, 60, 0.9, 8)
                                                        : make_lf(kind, 25, 0.7, 8);
    const LightField plain = lf;
    const DepthField depth = noise_depth(lf, 2, 7);
    const bool top = kind == Parameterization::TwoPlane;
    for (const std::uint32_t tile : {16u, 64u}) {
      Tightness any, real, zoom, without;
      check_conservative(lf, tile, 200, 900 + tile, Views::Any, top, any, depth.view());
      check_conservative(lf, tile, 150, 950 + tile, Views::Realistic, top, real, depth.view());
      check_conservative(lf, tile, 150, 980 + tile, Views::Zoom, top, zoom, depth.view());
      check_conservative(plain, tile, 150, 950 + tile, Views::Realistic, top, without);
      any.print("depth layers, any view", tile);
      real.print("depth layers, realistic", tile);
      zoom.print("depth layers, zoomed", tile);
      std::printf("  pages tested per realistic view: %.1f with depth layers, %.1f without\n",
                  real.tested / std::max(1, real.views), without.tested / std::max(1, without.views));
      EXPECT_GT(real.nonempty, real.views / 2);
    }
  }
}

// Depth slabs (a multi-plane image): a pixel reads every slab image of each candidate, each
// where the ray meets that slab's own layer. Page testing covers the union of the slabs'
// depth ranges and names each page for every slab; the back slab's range lies beyond the
// front one's, so a footprint from the front slab's range alone would lose pages.
TEST(PageTesting, IsConservativeWithDepthSlabs) {
  for (const std::uint32_t slabs : {2u, 3u}) {
    LightField lf = make_lf(Parameterization::Spherical, 60, 0.9, 8).with_slabs(slabs);
    ASSERT_EQ(lf.camera_count(), 60u);
    ASSERT_EQ(lf.image_count(), 60u * slabs);
    ASSERT_EQ(lf.layout().page_count() % slabs, 0u);
    const DepthField depth = noise_depth(lf, 2, 11 + slabs);
    for (const std::uint32_t tile : {16u, 64u}) {
      Tightness real, zoom;
      check_conservative(lf, tile, 60, 1200 + tile, Views::Realistic, false, real, depth.view());
      check_conservative(lf, tile, 40, 1300 + tile, Views::Zoom, false, zoom, depth.view());
      real.print("depth slabs, realistic", tile);
      EXPECT_GT(real.nonempty, real.views / 2);
    }
    // Every tested page of a slab is the same tile of the same camera in the others.
    ViewParams v;
    v.azimuth_deg = 25.0;
    v.elevation_deg = 15.0;
    v.distance = 3.5;
    v.aperture = 1.5;
    const RenderParams p = make_render_params(v, lf, 64, 48);
    std::vector<PageIndex> tested;
    test_pages(lf, p, 16, tested);
    const PageIndex per_slab = lf.layout().page_count() / slabs;
    ASSERT_FALSE(tested.empty());
    ASSERT_EQ(tested.size() % slabs, 0u);
    const std::size_t n = tested.size() / slabs;
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t s = 1; s < slabs; ++s) {
        ASSERT_EQ(tested[s * n + i], tested[i] + s * per_slab);
        EXPECT_EQ(lf.layout().camera_of(tested[s * n + i]),
                  lf.layout().camera_of(tested[i]) + s * lf.camera_count());
      }
  }
}

TEST(PageTesting, ViewPageQueryAnswersPageTesting) {
  const LightField lf = make_lf(Parameterization::Spherical, 40, 0.8, 16);
  const LightFieldPageQuery query(lf, 64, 48, 32);
  EXPECT_EQ(&query.layout(), &lf.layout());
  const ViewPageQuery& q = query;
  std::mt19937 rng(3);
  std::vector<PageIndex> a, b;
  for (int i = 0; i < 50; ++i) {
    const ViewParams v = testing::random_view(rng);
    q.pages_for_view(v, a);
    test_pages(lf, make_render_params(v, lf, 64, 48), 32, b);
    EXPECT_EQ(a, b);
  }
  // Concurrent callers get the same answers (per-thread scratch).
  ViewParams v;
  v.aperture = 2.0;
  q.pages_for_view(v, a);
  std::vector<PageIndex> c, d;
  std::thread t1([&] { q.pages_for_view(v, c); });
  std::thread t2([&] { q.pages_for_view(v, d); });
  t1.join();
  t2.join();
  EXPECT_EQ(a, c);
  EXPECT_EQ(a, d);
  EXPECT_FALSE(a.empty());
}

TEST(PageTesting, BatchesAnswerAsSingleCallsOnAnyThreadCount) {
  const LightField lf = make_lf(Parameterization::Spherical, 40, 0.8, 16);
  std::mt19937 rng(5);
  std::vector<ViewParams> views;
  for (int i = 0; i < 37; ++i) views.push_back(testing::random_view(rng));
  views.push_back(views.back());  // a repeat
  const LightFieldPageQuery single(lf, 64, 48, 32, 1);
  std::vector<std::vector<PageIndex>> expect(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) single.pages_for_view(views[i], expect[i]);
  for (const int threads : {1, 2, 5}) {
    const LightFieldPageQuery q(lf, 64, 48, 32, threads);
    EXPECT_EQ(q.threads(), threads);
    for (int round = 0; round < 3; ++round) {  // the pool is reused
      std::vector<std::vector<PageIndex>> got(views.size(), std::vector<PageIndex>{7u});
      q.pages_for_views(views.data(), views.size(), got.data());
      EXPECT_EQ(got, expect) << threads << " threads, round " << round;
    }
    // Two batches at once: one gets the pool, the other runs on its own thread.
    std::vector<std::vector<PageIndex>> a(views.size()), b(views.size());
    std::thread t1([&] { q.pages_for_views(views.data(), views.size(), a.data()); });
    std::thread t2([&] { q.pages_for_views(views.data(), views.size(), b.data()); });
    t1.join();
    t2.join();
    EXPECT_EQ(a, expect);
    EXPECT_EQ(b, expect);
    q.pages_for_views(views.data(), 0, nullptr);  // nothing to do
  }
  EXPECT_GE(LightFieldPageQuery(lf, 64, 48).threads(), 1);
  EXPECT_THROW(LightFieldPageQuery(lf, 64, 48, 32, -1), lfc::Error);
}

TEST(PageTesting, CandidateListsHoldTheNearestCameraOfEveryPixel) {
  const LightField lf = make_lf(Parameterization::Spherical, 80, 1.0, 16);
  std::mt19937 rng(17);
  int checked = 0;
  double mean_len = 0.0;
  int tiles = 0;
  for (int i = 0; i < 200; ++i) {
    const ViewParams v = testing::random_view(rng);
    const RenderParams p = make_render_params(v, lf, 48, 40);
    TileCandidates tc;
    build_tile_candidates(lf, p, 16, tc);
    for (std::uint32_t t = 0; t + 1 < tc.offsets.size(); ++t) {
      mean_len += tc.count(t);
      ++tiles;
    }
    for (int y = 0; y < 40; y += 3)
      for (int x = 0; x < 48; x += 3) {
        const glm::vec3 d = glm::normalize(p.camera.pixel_direction(x, y));
        float t = 0.f;
        if (!lf.surface().intersect(p.camera.eye, d, t)) continue;
        const glm::dvec3 pi(p.camera.eye + t * d);
        const std::uint32_t tile = tc.view().tile_of(x, y);
        const auto begin = tc.cameras.begin() + tc.offsets[tile];
        const auto end = tc.cameras.begin() + tc.offsets[tile + 1];
        ASSERT_TRUE(std::is_sorted(begin, end));
        std::vector<std::uint32_t> need;
        lf.index().within(pi, std::max(double(p.aperture_radius), 0.0) * 0.999, need);
        need.push_back(lf.index().nearest(pi));
        for (const std::uint32_t k : need) {
          EXPECT_TRUE(std::binary_search(begin, end, k))
              << "camera " << k << " missing from tile " << tile;
          ++checked;
        }
      }
  }
  std::printf("%d needed cameras checked; mean candidate list %.2f cameras\n", checked,
              mean_len / tiles);
  EXPECT_GT(checked, 5000);
}

// rect_footprint projects a rectangle in front of the camera with scalar vertices (the
// GPU keeps them in registers) and clips only what needs it; it must give the polygon
// path's rectangle to the bit, clipped cases included.
TEST(PageTesting, ScalarFootprintEqualsThePolygonPath) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> side(1, 64);
  std::uint64_t cases = 0, reading = 0;
  for (int kind = 0; kind < 2; ++kind) {
    const LightField lf = make_lf(kind ? Parameterization::TwoPlane : Parameterization::Spherical,
                                  kind ? 25u : 60u, 0.7, 16);
    for (int i = 0; i < 60 / kViewDivisor; ++i) {
      ViewParams v = testing::random_view(rng);
      const int w = 16 + side(rng) * 2, h = 16 + side(rng);
      const RenderParams p = make_render_params(v, lf, w, h);
      for (int r = 0; r < 40; ++r) {
        const int x0 = int(rng() % std::uint32_t(w)), y0 = int(rng() % std::uint32_t(h));
        const int x1 = std::min(w, x0 + side(rng)), y1 = std::min(h, y0 + side(rng));
        const TileRays rays = tile_rays(p.camera, x0, y0, x1, y1);
        const FocalRect fr =
            focal_rect(x0, y0, x1, y1, tile_focal_quad(rays, double(p.focal_depth)));
        for (std::uint32_t k = 0; k < lf.camera_count(); k += 3) {
          const FootprintCamera fc = footprint_camera(lf.camera(k), p.camera, p.focal_depth);
          detail::Poly poly;
          const double dv = rect_polygon(fc, fr, poly);
          TexelRect a{1, 2, 3, 4}, b{1, 2, 3, 4};
          const bool ra = rect_footprint(fc, fr, a);
          const bool rb = polygon_footprint(fc.frame, poly, dv, b);
          reading += ra;
          ++cases;
          ASSERT_EQ(ra, rb) << "view " << i << " camera " << k;
          if (ra) {
            ASSERT_TRUE(a.x0 == b.x0 && a.x1 == b.x1 && a.y0 == b.y0 && a.y1 == b.y1)
                << "view " << i << " camera " << k << ": " << a.x0 << ".." << a.x1 << " x "
                << a.y0 << ".." << a.y1 << " against " << b.x0 << ".." << b.x1 << " x " << b.y0
                << ".." << b.y1;
          }
        }
      }
    }
  }
  // Footprints that read texels and ones that read none must both be common.
  EXPECT_GT(reading, cases / 10);
  EXPECT_LT(reading, cases - cases / 10);
  std::printf("    %llu (rectangle, camera) cases, %llu reading texels\n",
              (unsigned long long)cases, (unsigned long long)reading);
}

TEST(PageTesting, FootprintOfATileAtTheCameraIsItsImageRegion) {
  // The rendering camera at light-field camera k, focal plane = S_k: a tile's footprint
  // is the tile's own image region (plus the bilinear reach).
  const LightField lf = make_lf(Parameterization::Spherical, 12, 0.5, 16);
  const LFCamera& cam = lf.camera(4);
  PinholeCamera pc;
  pc.eye = cam.centre;
  pc.forward = cam.normal;
  pc.right = cam.ex;
  pc.up = -cam.ey;
  pc.width = int(cam.width);
  pc.height = int(cam.height);
  pc.tan_half_fov_y = 0.5f * float(cam.height) * cam.texel / cam.plane_distance();
  // The rendering image is centred on the principal point, the window on the box.
  const glm::vec2 pp = cam.principal_point();
  const TileRays rays = tile_rays(pc, 16, 32, 32, 48);
  const TileFocalQuad quad = tile_focal_quad(rays, cam.plane_distance());
  TexelRect r;
  ASSERT_TRUE(tile_footprint(cam, quad, r));
  const double dx = pp.x - 0.5 * cam.width, dy = pp.y - 0.5 * cam.height;
  EXPECT_NEAR(r.x0, 16 + dx - 1, 1.01);
  EXPECT_NEAR(r.x1, 31 + dx + 1, 1.01);
  EXPECT_NEAR(r.y0, 32 + dy - 1, 1.01);
  EXPECT_NEAR(r.y1, 47 + dy + 1, 1.01);
  // A focal plane behind the camera projects nowhere.
  const TileFocalQuad behind = tile_focal_quad(rays, -1.0);
  EXPECT_FALSE(tile_footprint(cam, behind, r));
}

TEST(PageTesting, LogsTimePerView) {
  const LightField lf = make_lf(Parameterization::Spherical, 400, 0.5, 16);
  std::printf("light field: %u cameras, %u pages\n", lf.camera_count(), lf.layout().page_count());
  PageTester tester;
  std::vector<PageIndex> out;
  for (const double a : {0.0, 1.5, kFullAperture}) {
    ViewParams v;
    v.aperture = a;
    v.distance = 2.5;
    const RenderParams p = make_render_params(v, lf, 320, 180);
    const auto t0 = std::chrono::steady_clock::now();
    const int reps = 5;
    for (int i = 0; i < reps; ++i) tester.run(lf, p, 16, out);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
        reps;
    std::printf("aperture %.1f: %zu pages, %.3f ms per view at 320x180, T=16\n", a, out.size(), ms);
    EXPECT_FALSE(out.empty());
  }
}

}  // namespace
}  // namespace lfc
