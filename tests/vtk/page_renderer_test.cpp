// Light-field pages rendered through the VTK scene (vtklfc/vtk/page_renderer.h): a page
// rendered alone holds the same texels as that part of the whole camera image, tiled
// camera images equal untiled ones, EMPTY pages are exactly the all-transparent ones, the
// page list is rendered in its order with duplicates once and sparse pages one by one,
// progress counts up with a rate and an ETA, a callback cancels, the fallback images are
// those of the fallback cameras, and bad requests are errors. Both mappers.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/image_stats.h"
#include "tests/support/synthetic_volumes.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/vtk/page_renderer.h"

namespace lfc::scene {
namespace {

void keep(const ImageRGBA8& img, const std::string& name) {
  const char* dir = std::getenv("LFC_RENDER_TEST_DIR");
  if (dir && *dir) io::write_png(std::string(dir) + "/" + name + ".png", img);
}

/// A cells volume and a small spherical light field around it: 6 cameras, texel 0.5
/// voxel (images of about 100 x 100 texels), 16 x 16 pages, so that every camera image
/// has interior pages, partial pages at its right and bottom edges and empty corners.
struct Fixture {
  std::shared_ptr<VolumeScene> scene;
  LightField lf;
  Fixture() {
    scene = std::make_shared<VolumeScene>(lfc::testing::make_cells(32));
    LightFieldSpec spec;
    spec.camera_count = 6;
    spec.viewport_width = spec.viewport_height = 96;
    spec.texel_size = 0.5;
    spec.page_size = 16;
    lf = build_light_field(scene->volume().grid(), spec);
  }
};

/// RMSE (8-bit levels over RGBA) of two pages.
double page_rmse(const std::uint8_t* a, const std::uint8_t* b, std::uint32_t p) {
  double s = 0.0;
  const std::size_t n = std::size_t(p) * p * 4;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = double(a[i]) - double(b[i]);
    s += d * d;
  }
  return std::sqrt(s / double(n));
}

/// Bilinear sample of channel c of `img` at continuous texel coordinates (centres at +0.5).
double bilinear(const ImageRGBA8& img, double x, double y, int c) {
  x -= 0.5;
  y -= 0.5;
  const int ix = int(std::floor(x)), iy = int(std::floor(y));
  const double fx = x - ix, fy = y - iy;
  auto at = [&](int a, int b) {
    a = std::clamp(a, 0, img.width - 1);
    b = std::clamp(b, 0, img.height - 1);
    return double(img.at(a, b)[c]);
  };
  return (1 - fy) * ((1 - fx) * at(ix, iy) + fx * at(ix + 1, iy)) +
         fy * ((1 - fx) * at(ix, iy + 1) + fx * at(ix + 1, iy + 1));
}

/// The sub-texel shift (0.05 steps within +-1 texel) that best registers page texels
/// `page` (P x P, image texels [x0, x1) x [y0, y1)) onto `whole`, and the RMSE left.
struct Registration {
  double dx = 0, dy = 0, rmse = 0;
};
Registration register_page(const std::uint8_t* page, std::uint32_t P, const ImageRGBA8& whole,
                           std::uint32_t x0, std::uint32_t y0, std::uint32_t x1, std::uint32_t y1) {
  Registration best{0, 0, 1e300};
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      const double dx = 0.05 * i, dy = 0.05 * j;
      double s = 0;
      int n = 0;
      for (std::uint32_t y = y0; y < y1; ++y)
        for (std::uint32_t x = x0; x < x1; ++x)
          for (int c = 0; c < 4; ++c) {
            const double d = double(page[((y - y0) * P + (x - x0)) * 4 + c]) -
                             bilinear(whole, x + 0.5 + dx, y + 0.5 + dy, c);
            s += d * d;
            ++n;
          }
      const double r = std::sqrt(s / n);
      if (r < best.rmse) best = {dx, dy, r};
    }
  return best;
}

int page_alpha_sum(const std::uint8_t* t, std::uint32_t p) {
  int s = 0;
  for (std::size_t i = 0; i < std::size_t(p) * p; ++i) s += t[i * 4 + 3];
  return s;
}

class PageRendererTest : public ::testing::TestWithParam<MapperKind> {
 protected:
  std::string tag(const std::string& what) const {
    return std::string(to_string(GetParam())) + "_pages_" + what;
  }
  /// The same rays cast in different windows: identical for the GPU mapper; the
  /// fixed-point mapper quantizes ray positions relative to its window (as in
  /// page_camera_test).
  double tolerance() const { return GetParam() == MapperKind::Gpu ? 0.5 : 2.5; }
};

TEST_P(PageRendererTest, PageRenderedAloneEqualsTheSameTexelsOfTheWholeImage) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  const PageLayout& layout = f.lf.layout();
  const std::uint32_t P = layout.page_size();
  const bool gpu = GetParam() == MapperKind::Gpu;
  int compared = 0, partial = 0;
  double worst_rmse = 0.0, worst_shift = 0.0, worst_registered = 0.0;
  for (std::uint32_t k : {0u, 3u}) {
    const ImageRGBA8 whole = r.render_camera_image(k);
    keep(whole, tag("whole_" + std::to_string(k)));
    const CameraPages& cp = layout.camera(k);
    ASSERT_EQ(std::uint32_t(whole.width), cp.width);
    ASSERT_EQ(std::uint32_t(whole.height), cp.height);
    // Every page with content, each rendered on its own; every partial page.
    std::vector<std::uint8_t> cut(P * P * 4);
    for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p) {
      std::uint32_t x0, y0, x1, y1;
      layout.texel_rect(p, x0, y0, x1, y1);
      const bool is_partial = x1 - x0 < P || y1 - y0 < P;
      extract_page(whole, layout, p, cut.data());
      const bool content = page_alpha_sum(cut.data(), P) >= 255 * 8;
      if (!content && !is_partial) continue;
      PageStore store(layout);
      const PageRenderResult res = r.render_pages({p}, store);
      EXPECT_EQ(res.renders, 1u);
      EXPECT_EQ(res.texels, std::uint64_t(x1 - x0) * (y1 - y0));
      if (is_partial) {
        // Texels outside the image are zero.
        ++partial;
        if (const std::uint8_t* t = store.texels(p))
          for (std::uint32_t y = 0; y < P; ++y)
            for (std::uint32_t x = 0; x < P; ++x)
              if (x >= x1 - x0 || y >= y1 - y0) {
                ASSERT_EQ(std::memcmp(t + (y * P + x) * 4, "\0\0\0\0", 4), 0);
              }
      }
      if (!content) continue;
      ASSERT_EQ(store.state(p), PageState::Stored) << "page " << p;
      const std::uint8_t* alone = store.texels(p);
      const double e = page_rmse(alone, cut.data(), P);
      worst_rmse = std::max(worst_rmse, e);
      if (gpu) {
        // The same rays in another window: the same texels.
        EXPECT_LT(e, tolerance()) << "camera " << k << " page " << p;
      } else {
        // Known defect of the fixed-point path: where the window clips the volume's
        // projection (always, for a page), its rays land up to ~0.9 texel away from the
        // texel centres, differently for every window (the GPU mapper is exact; see
        // docs/lightfield.md). What still holds is that the page is the same picture
        // within a texel of where the whole image has it. These bounds guard against it
        // getting worse (measured: shift 0.92 texel, RMSE 2.7 after registering); they
        // are not a property to rely on, which is why builds default to the GPU mapper.
        const Registration reg = register_page(alone, P, whole, x0, y0, x1, y1);
        worst_shift = std::max(worst_shift, std::hypot(reg.dx, reg.dy));
        worst_registered = std::max(worst_registered, reg.rmse);
        EXPECT_LT(std::hypot(reg.dx, reg.dy), 1.0) << "camera " << k << " page " << p;
        EXPECT_LT(reg.rmse, 4.0) << "camera " << k << " page " << p;
      }
      ++compared;
    }
  }
  std::printf(
      "[ pages    ] %s: %d pages rendered alone against the whole image (%d partial "
      "pages): worst RMSE %.2f levels",
      to_string(GetParam()), compared, partial, worst_rmse);
  if (!gpu)
    std::printf("; registered: worst shift %.2f texel, worst RMSE after it %.2f", worst_shift,
                worst_registered);
  std::printf("\n");
  EXPECT_GE(compared, 8);
  EXPECT_GE(partial, 4);
}

TEST_P(PageRendererTest, TiledCameraImageEqualsTheWholeRender) {
  Fixture f;
  PageRenderer whole_r(f.scene, f.lf, GetParam());
  PageRenderOptions small;
  small.max_render_side = 2 * int(f.lf.page_size()) + 5;  // rounded down to 2 pages
  PageRenderer tiled_r(f.scene, f.lf, GetParam(), small);
  const std::uint32_t k = 1;
  const ImageRGBA8 whole = whole_r.render_camera_image(k);
  const ImageRGBA8 tiled = tiled_r.render_camera_image(k);
  keep(tiled, tag("tiled"));
  ASSERT_EQ(whole.width, tiled.width);
  ASSERT_GT(lfc::testing::count_alpha_above(whole, 8), whole.width * whole.height / 10);
  const double e = lfc::testing::rmse(whole, tiled);
  const double corr = lfc::testing::luminance_correlation(whole, tiled);
  std::printf(
      "[ pages    ] %s: tiled (2 x 2 pages) vs whole camera image: RMSE %.2f, luminance "
      "correlation %.5f\n",
      to_string(GetParam()), e, corr);
  EXPECT_LT(e, tolerance());
  // GPU: the same texels. Fixed-point mapper: rays off by up to a texel per window (see
  // above; measured RMSE 2.1, correlation 0.9983).
  EXPECT_GT(corr, GetParam() == MapperKind::Gpu ? 0.9999 : 0.995);

  // All pages in tiles of 2 x 2 pages: one render per tile.
  PageStore store(f.lf.layout());
  const PageRenderResult res = tiled_r.render_all_pages(store);
  std::uint64_t tiles = 0;
  for (const CameraPages& c : f.lf.layout().cameras())
    tiles += std::uint64_t((c.tiles_x + 1) / 2) * ((c.tiles_y + 1) / 2);
  EXPECT_EQ(res.renders, tiles);
  EXPECT_EQ(res.pages, f.lf.layout().page_count());
}

// A camera's slab images (front first) composited, each over those behind it.
ImageRGBA8 composite_slabs(const std::vector<ImageRGBA8>& front_to_back) {
  ImageRGBA8 over = front_to_back.back();
  for (std::size_t i = front_to_back.size() - 1; i-- > 0;)
    over = composite_over(front_to_back[i], over);
  return over;
}

// A camera's depth slabs composited front to back are its whole image: the clip planes
// split each ray's integral and drop nothing. Clipped slabs are rendered by the CPU ray
// caster whatever the mapper (PageRenderer::clipped_renderer), so the whole image they
// compose is the CPU ray caster's.
TEST_P(PageRendererTest, DepthSlabsCompositedFrontToBackAreTheWholeImage) {
  Fixture f;
  PageRenderer whole_r(f.scene, f.lf, MapperKind::Cpu);
  for (std::uint32_t count : {2u, 3u}) {
    std::vector<std::unique_ptr<PageRenderer>> slab_r;
    for (std::uint32_t i = 0; i < count; ++i) {
      PageRenderOptions o;
      o.slab = DepthSlab{i, count};
      slab_r.push_back(std::make_unique<PageRenderer>(f.scene, f.lf, GetParam(), o));
    }
    for (std::uint32_t k : {0u, 4u}) {
      const ImageRGBA8 whole = whole_r.render_camera_image(k);
      std::vector<ImageRGBA8> images;
      int slabs_seen = 0;
      double worst_alone = 1e9;
      for (std::uint32_t i = 0; i < count; ++i) {
        images.push_back(slab_r[i]->render_camera_image(k));
        const ImageRGBA8& s = images.back();
        keep(s, tag("slab" + std::to_string(i) + "of" + std::to_string(count)));
        if (lfc::testing::count_alpha_above(s, 8) > whole.width * whole.height / 20) ++slabs_seen;
        worst_alone = std::min(worst_alone, lfc::testing::rmse(whole, s));
      }
      const double e = lfc::testing::rmse(whole, composite_slabs(images));
      std::printf(
          "[ pages    ] %s camera %u, %u slabs: whole vs the closest slab alone RMSE %.2f, "
          "vs all slabs composited %.2f\n",
          to_string(GetParam()), k, count, worst_alone, e);
      EXPECT_GE(slabs_seen, 2);         // the cut falls through the object
      EXPECT_GT(worst_alone, 4.0 * e);  // no slab alone is the image
      EXPECT_LT(e, 1.0);                // together they are (0.24-0.27 measured)
    }
  }
}

// VTK 9.1's GPU ray caster clips rays inconsistently on volumes whose voxel counts differ
// between axes: four slabs of this 96 x 96 x 12 stack of cells, rendered by it, composite
// to RMSE 2.8-11.4 from the whole image (the CPU ray caster's: 0.2-0.3). Slab images must
// compose the whole image whichever mapper the light field is built with.
TEST_P(PageRendererTest, SlabsOfAFlatStackComposeItsWholeImage) {
  auto scene = std::make_shared<VolumeScene>(
      lfc::testing::make_volume(96, 96, 12, glm::dvec3(1.0), [](int x, int y, int z) {
        const double u = x / 95.0, v = y / 95.0, w = z / 11.0;
        double val = 40.0;
        for (int i = 0; i < 9; ++i) {
          const double cx = 0.2 + 0.3 * (i % 3), cy = 0.2 + 0.3 * (i / 3),
                       cz = 0.2 + 0.3 * ((i * 5) % 3);
          const double d2 = (u - cx) * (u - cx) + (v - cy) * (v - cy) + 0.2 * (w - cz) * (w - cz);
          val += 2500.0 * std::exp(-0.5 * d2 / 0.006);
        }
        return val;
      }));
  LightFieldSpec spec;
  spec.camera_count = 16;
  spec.viewport_width = spec.viewport_height = 160;
  const LightField lf = build_light_field(scene->volume().grid(), spec);
  const std::uint32_t slabs = 4;
  const LightField slab_lf = lf.with_slabs(slabs);
  PageRenderer slab_r(scene, slab_lf, GetParam());
  PageRenderer whole_r(scene, lf, MapperKind::Cpu);
  for (std::uint32_t cam : {0u, 5u, 11u}) {  // 5 and 11 see the stack obliquely
    std::vector<ImageRGBA8> images;
    for (std::uint32_t i = 0; i < slabs; ++i)
      images.push_back(slab_r.render_camera_image(i * lf.camera_count() + cam));
    const double e = lfc::testing::rmse(whole_r.render_camera_image(cam), composite_slabs(images));
    std::printf("[ pages    ] %s, flat stack, camera %u: %u slabs composited vs whole RMSE %.2f\n",
                to_string(GetParam()), cam, slabs, e);
    EXPECT_LT(e, 1.0);
  }
}

// A slab light field renders all its images with one renderer, its clip planes changed
// from image to image (one or two of them): each image must be the one a renderer
// made for that slab alone gives, in whatever order the images come.
TEST_P(PageRendererTest, ASlabLightFieldsImagesAreItsSlabsInAnyOrder) {
  Fixture f;
  const std::uint32_t slabs = 3, n = f.lf.camera_count();
  const LightField slab_lf = f.lf.with_slabs(slabs);
  PageRenderer shared(f.scene, slab_lf, GetParam());
  std::vector<std::unique_ptr<PageRenderer>> alone;
  for (std::uint32_t i = 0; i < slabs; ++i) {
    PageRenderOptions o;
    o.slab = DepthSlab{i, slabs};
    alone.push_back(std::make_unique<PageRenderer>(f.scene, f.lf, GetParam(), o));
  }
  // Front, back, middle, front again, back, middle: every change of plane count (the
  // front and back slabs have one plane, the middle one two).
  const std::uint32_t order[] = {0, 2, 1, 0, 2, 1};
  for (std::uint32_t cam : {0u, 4u})
    for (std::uint32_t i : order) {
      const ImageRGBA8 got = shared.render_camera_image(i * n + cam);
      const ImageRGBA8 want = alone[i]->render_camera_image(cam);
      const double e = lfc::testing::rmse(got, want);
      EXPECT_LT(e, 0.5) << to_string(GetParam()) << " camera " << cam << ", slab " << i << " of "
                        << slabs << ": RMSE " << e;
    }
}

TEST_P(PageRendererTest, EveryPageIsStoredOrEmptyAndEmptyMeansTransparent) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  PageStore store(f.lf.layout());
  const PageRenderResult res = r.render_all_pages(store);
  const PageLayout& layout = f.lf.layout();
  EXPECT_EQ(res.pages, layout.page_count());
  EXPECT_EQ(res.renders, f.lf.camera_count());  // one render per camera image
  EXPECT_EQ(res.stored + res.empty, res.pages);
  EXPECT_EQ(store.stored_count(), res.stored);
  EXPECT_EQ(store.empty_count(), res.empty);
  EXPECT_EQ(store.missing_count(), 0u);
  EXPECT_EQ(store.stored_bytes(), res.stored * store.page_bytes());
  EXPECT_GT(res.stored, 0u);
  EXPECT_GT(res.empty, 0u) << "the fixture must have transparent corners";
  // The same render of the whole image, cut by the core's extract_page: states and texels
  // agree exactly.
  std::vector<std::uint8_t> cut(store.page_bytes());
  for (std::uint32_t k = 0; k < f.lf.camera_count(); ++k) {
    const ImageRGBA8 whole = r.render_camera_image(k);
    const CameraPages& cp = layout.camera(k);
    for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p) {
      extract_page(whole, layout, p, cut.data());
      if (is_empty_page(cut.data(), layout.page_size())) {
        EXPECT_EQ(store.state(p), PageState::Empty) << "page " << p;
      } else {
        ASSERT_EQ(store.state(p), PageState::Stored) << "page " << p;
        EXPECT_EQ(std::memcmp(store.texels(p), cut.data(), cut.size()), 0) << "page " << p;
      }
    }
  }
  std::printf("[ pages    ] %s: %u pages, %" PRIu64 " stored, %" PRIu64 " empty; %" PRIu64
              " renders, %.3f s (%.2f ms per page)\n",
              to_string(GetParam()), layout.page_count(), res.stored, res.empty, res.renders,
              res.seconds, 1e3 * res.seconds / double(res.pages));
}

TEST_P(PageRendererTest, PagesAreRenderedInTheGivenOrderOnce) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  const PageLayout& layout = f.lf.layout();
  const PageIndex p = layout.camera(1).first_page + 5;
  const PageIndex q = layout.camera(0).first_page + 6;
  const PageIndex s = layout.camera(1).first_page + 9;
  PageStore store(layout);
  int calls = 0;
  const PageRenderResult res =
      r.render_pages({p, q, p, s}, store, [&](const PageRenderProgress& g) {
        ++calls;
        EXPECT_EQ(g.pages_total, 3u);
        EXPECT_EQ(g.pages_done, std::uint64_t(calls));
        // Runs of one camera in list order: [p], [q], [s].
        EXPECT_NE(store.state(p), PageState::Missing);
        EXPECT_EQ(store.state(q) != PageState::Missing, calls >= 2);
        EXPECT_EQ(store.state(s) != PageState::Missing, calls >= 3);
        return true;
      });
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(res.pages, 3u);
  EXPECT_EQ(res.renders, 3u);
  EXPECT_FALSE(res.cancelled);
  EXPECT_EQ(store.missing_count(), layout.page_count() - 3);
}

TEST_P(PageRendererTest, SparsePagesOfOneCameraAreRenderedOneByOne) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  const PageLayout& layout = f.lf.layout();
  const CameraPages& c = layout.camera(2);
  ASSERT_GE(c.tiles_x, 3u);
  ASSERT_GE(c.tiles_y, 3u);
  const PageIndex a = layout.index({2, 0, 0});
  const PageIndex b = layout.index({2, c.tiles_x - 1, c.tiles_y - 1});
  const PageIndex n1 = layout.index({2, 1, 1}), n2 = layout.index({2, 2, 1});
  PageStore store(layout);
  // Two far apart pages: their bounding rectangle would be mostly waste.
  PageRenderResult res = r.render_pages({a, b}, store);
  EXPECT_EQ(res.renders, 2u);
  std::uint32_t x0, y0, x1, y1, u0, v0, u1, v1;
  layout.texel_rect(a, x0, y0, x1, y1);
  layout.texel_rect(b, u0, v0, u1, v1);
  EXPECT_EQ(res.texels, std::uint64_t(x1 - x0) * (y1 - y0) + std::uint64_t(u1 - u0) * (v1 - v0));
  // Two neighbours: one render of both.
  res = r.render_pages({n1, n2}, store);
  EXPECT_EQ(res.renders, 1u);
  EXPECT_EQ(res.texels, std::uint64_t(2 * layout.page_size()) * layout.page_size());
}

TEST_P(PageRendererTest, CancellingStopsAfterTheCurrentRender) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  PageStore store(f.lf.layout());
  const PageRenderResult res =
      r.render_all_pages(store, [](const PageRenderProgress&) { return false; });
  EXPECT_TRUE(res.cancelled);
  EXPECT_EQ(res.renders, 1u);
  EXPECT_EQ(res.pages, f.lf.layout().camera(0).page_count());  // camera 0's render finished
  EXPECT_EQ(store.missing_count(), f.lf.layout().page_count() - res.pages);

  FallbackLightField fb(f.lf);
  int n = 0;
  const PageRenderResult fr =
      r.render_fallback(fb, [&](const PageRenderProgress&) { return ++n < 2; });
  EXPECT_TRUE(fr.cancelled);
  EXPECT_EQ(fr.pages, 2u);
  EXPECT_FALSE(fb.complete());
  // Resuming renders only the missing fallback images.
  const PageRenderResult rest = r.render_fallback(fb);
  EXPECT_EQ(rest.pages, f.lf.camera_count() - 2);
  EXPECT_TRUE(fb.complete());
}

TEST_P(PageRendererTest, ProgressCountsUpToTheTotalWithRateAndEta) {
  Fixture f;
  PageRenderOptions opt;
  opt.max_render_side = int(f.lf.page_size());  // one page per render: many reports
  PageRenderer r(f.scene, f.lf, GetParam(), opt);
  PageStore store(f.lf.layout());
  std::vector<PageRenderProgress> seen;
  r.render_all_pages(store, [&](const PageRenderProgress& p) {
    seen.push_back(p);
    return true;
  });
  ASSERT_EQ(seen.size(), f.lf.layout().page_count());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].pages_done, i + 1);
    EXPECT_EQ(seen[i].pages_total, f.lf.layout().page_count());
    EXPECT_GT(seen[i].pages_per_second(), 0.0);
    EXPECT_GE(seen[i].eta_seconds(), 0.0);
    if (i > 0) {
      EXPECT_GE(seen[i].seconds, seen[i - 1].seconds);
    }
  }
  EXPECT_EQ(seen.back().eta_seconds(), 0.0);
  // The ETA at the middle predicts the rest within reason (rates vary per page: loose).
  const PageRenderProgress& mid = seen[seen.size() / 2];
  const double rest = seen.back().seconds - mid.seconds;
  std::printf("[ pages    ] %s: ETA at half way %.3f s, actual %.3f s\n", to_string(GetParam()),
              mid.eta_seconds(), rest);
  EXPECT_GT(mid.eta_seconds(), 0.0);
}

TEST_P(PageRendererTest, FallbackImagesComeFromTheFallbackCameras) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  FallbackLightField fb(f.lf);
  const PageRenderResult res = r.render_fallback(fb);
  EXPECT_TRUE(fb.complete());
  EXPECT_EQ(res.pages, f.lf.camera_count());
  const double factor = f.lf.fallback_factor();
  for (std::uint32_t k = 0; k < f.lf.camera_count(); ++k) {
    const FallbackImageInfo& info = fb.info(k);
    EXPECT_EQ(info.width, f.lf.fallback_width(k));
    EXPECT_EQ(info.height, f.lf.fallback_height(k));
    ImageRGBA8 small(int(info.width), int(info.height));
    std::memcpy(small.pixels.data(), fb.image(k), small.pixels.size());
    const ImageRGBA8 whole = r.render_camera_image(k);
    if (k == 0) {
      keep(small, tag("fallback_0"));
      keep(whole, tag("full_0"));
    }
    // Same object, same place: the alpha centroids agree (in full-resolution texels) to
    // within a fallback texel.
    const glm::dvec2 cs = lfc::testing::alpha_centroid(small) * factor;
    const glm::dvec2 cw = lfc::testing::alpha_centroid(whole);
    ASSERT_GT(cw.x, 0.0);
    EXPECT_NEAR(cs.x, cw.x, factor) << "camera " << k;
    EXPECT_NEAR(cs.y, cw.y, factor) << "camera " << k;
  }
}

// Which pages may be rendered in bands or alone without changing their texels: the GPU
// mapper's, unless they are clipped slabs (rendered by the CPU ray caster, whose rays move
// with the window; the engine then does not band them: VtkVolumeRenderer::renders_bands).
TEST(PageRenderer, OnlyTheGpuMappersUnclippedTexelsIgnoreTheWindow) {
  Fixture f;
  EXPECT_TRUE(PageRenderer(f.scene, f.lf, MapperKind::Gpu).texels_independent_of_window());
  EXPECT_FALSE(PageRenderer(f.scene, f.lf, MapperKind::Cpu).texels_independent_of_window());
  const LightField slabs = f.lf.with_slabs(2);
  EXPECT_FALSE(PageRenderer(f.scene, slabs, MapperKind::Gpu).texels_independent_of_window());
  PageRenderOptions one_slab;
  one_slab.slab = DepthSlab{1, 2};
  EXPECT_FALSE(
      PageRenderer(f.scene, f.lf, MapperKind::Gpu, one_slab).texels_independent_of_window());
}

// A viewer on a slow ray caster renders a page or fallback image in bands of rows across
// idle slices (engine pages_in_bands): with the GPU mapper the bands are the same texels as
// the whole render (the fixed-point mapper's rays move with the window, so the engine
// does not band with it: VtkVolumeRenderer::renders_bands).
TEST_P(PageRendererTest, PageAndFallbackRowsInBandsAreTheWholeRender) {
  if (GetParam() != MapperKind::Gpu) GTEST_SKIP() << "bands are used with the GPU mapper only";
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  const PageLayout& layout = f.lf.layout();
  const std::uint32_t P = layout.page_size();
  int compared = 0, partial = 0;
  double worst = 0.0;
  for (std::uint32_t k : {0u, 3u}) {
    const CameraPages& cp = layout.camera(k);
    for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p) {
      PageStore store(layout);
      r.render_pages({p}, store);
      std::vector<std::uint8_t> zero(std::size_t(P) * P * 4, 0);
      const std::uint8_t* reference =
          store.state(p) == PageState::Stored ? store.texels(p) : zero.data();  // EMPTY: clear
      std::uint32_t x0, y0, x1, y1;
      layout.texel_rect(p, x0, y0, x1, y1);
      partial += (y1 - y0 < P) ? 1 : 0;
      // Bands of 5, 3 and the rest of the rows (past the image's last row for a partial page).
      std::vector<std::uint8_t> banded(std::size_t(P) * P * 4, 0);
      r.render_page_rows(p, 0, 5, banded.data());
      r.render_page_rows(p, 5, 8, banded.data());
      const PageRenderResult last = r.render_page_rows(p, 8, P, banded.data());
      EXPECT_EQ(last.texels, std::uint64_t(x1 - x0) * (y1 - y0 - std::min(y1 - y0, 8u)));
      const double e = page_rmse(banded.data(), reference, P);
      worst = std::max(worst, e);
      EXPECT_LT(e, tolerance()) << "camera " << k << " page " << p;
      ++compared;
    }
    const ImageRGBA8 whole = r.render_fallback_image(k);
    ImageRGBA8 banded(whole.width, whole.height);
    for (std::uint32_t y = 0; y < std::uint32_t(whole.height); y += 3) {
      const std::uint32_t y1 = std::min<std::uint32_t>(y + 3, whole.height);
      const ImageRGBA8 rows = r.render_fallback_rows(k, y, y1);
      ASSERT_EQ(rows.width, whole.width);
      ASSERT_EQ(rows.height, int(y1 - y));
      std::copy(rows.pixels.begin(), rows.pixels.end(),
                banded.pixels.begin() + std::ptrdiff_t(y) * whole.width * 4);
    }
    EXPECT_LT(lfc::testing::rmse(banded, whole), tolerance()) << "fallback image " << k;
  }
  std::printf("[ bands    ] %d pages in three bands against whole (%d partial): worst RMSE %.2f\n",
              compared, partial, worst);
  EXPECT_GE(compared, 8);
  EXPECT_GE(partial, 1);
  PageStore store(layout);
  std::vector<std::uint8_t> texels(std::size_t(P) * P * 4);
  EXPECT_THROW(r.render_page_rows(0, 4, 4, texels.data()), Error);
  EXPECT_THROW(r.render_page_rows(0, 0, P + 1, texels.data()), Error);
  EXPECT_THROW(r.render_fallback_rows(0, 0, 100000), Error);
}

TEST_P(PageRendererTest, BadRequestsAreErrors) {
  Fixture f;
  PageRenderer r(f.scene, f.lf, GetParam());
  PageStore store(f.lf.layout());
  EXPECT_THROW(r.render_pages({f.lf.layout().page_count()}, store), Error);
  LightFieldSpec other;
  other.camera_count = 4;
  other.viewport_width = other.viewport_height = 96;
  const LightField lf2 = build_light_field(f.scene->volume().grid(), other);
  PageStore wrong(lf2.layout());
  EXPECT_THROW(r.render_pages({0}, wrong), Error);
  FallbackLightField wrong_fb(lf2);
  EXPECT_THROW(r.render_fallback(wrong_fb), Error);
  EXPECT_THROW(r.render_camera_image(f.lf.camera_count()), Error);
  PageRenderOptions bad;
  bad.max_render_side = 0;
  EXPECT_THROW(PageRenderer(f.scene, f.lf, GetParam(), bad), Error);
}

INSTANTIATE_TEST_SUITE_P(Mappers, PageRendererTest,
                         ::testing::Values(MapperKind::Gpu, MapperKind::Cpu),
                         [](const auto& param_info) {
                           return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace lfc::scene
