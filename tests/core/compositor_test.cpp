// The per-pixel LOD compositor: source choice by level of detail, tie order, validity of
// the full volume, the source-colour view and the counts, on images where every pixel's
// expected source is known by construction.
#include "vtklfc/core/compositor/compositor_cpu.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc {
namespace {

// An image whose every pixel holds `tag` in red and its index in green/blue, so that the
// composed colour tells which source and which pixel it came from.
ImageRGBA8 tagged(int w, int h, std::uint8_t tag) {
  ImageRGBA8 img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      const int i = y * w + x;
      p[0] = tag;
      p[1] = std::uint8_t(i & 0xff);
      p[2] = std::uint8_t((i >> 8) & 0xff);
      p[3] = 255;
    }
  return img;
}

struct Sources {
  ImageRGBA8 full, lf, preview;
  ImageGray8 lod;
};

Sources make_sources(int w, int h, unsigned seed) {
  Sources s{tagged(w, h, 10), tagged(w, h, 20), tagged(w, h, 30), ImageGray8(w, h)};
  std::mt19937 rng(seed);
  for (auto& v : s.lod.pixels) v = std::uint8_t(rng() % 3);
  return s;
}

TEST(Compositor, FullVolumeWinsWhenValid) {
  const int w = 7, h = 5;
  Sources s = make_sources(w, h, 1);
  CompositorFrame f{&s.full, true, &s.lf, &s.lod, &s.preview, {}, nullptr, {}};
  ImageRGBA8 out;
  ImageGray8 src;
  const CompositorCounts counts = composite_cpu(f, w, h, out, src);
  EXPECT_EQ(counts[CompositorSource::FullVolume], std::uint64_t(w * h));
  EXPECT_EQ(out.pixels, s.full.pixels);
  for (auto v : src.pixels) EXPECT_EQ(v, std::uint8_t(CompositorSource::FullVolume));
}

TEST(Compositor, InvalidFullVolumeFallsBackPerPixelByLod) {
  const int w = 13, h = 11;
  Sources s = make_sources(w, h, 2);
  // Default LODs: full LF 0 > preview -1 > fallback -3.
  CompositorFrame f{&s.full, false, &s.lf, &s.lod, &s.preview, {}, nullptr, {}};
  ImageRGBA8 out, view;
  ImageGray8 src;
  const CompositorCounts counts = composite_cpu(f, w, h, out, src, &view);
  std::uint64_t n_full = 0, n_prev = 0;
  for (int i = 0; i < w * h; ++i) {
    const bool full_lf = s.lod.pixels[i] == kLfLodFull;
    const CompositorSource want =
        full_lf ? CompositorSource::FullLightField : CompositorSource::Preview;
    (full_lf ? n_full : n_prev) += 1;
    ASSERT_EQ(src.pixels[i], std::uint8_t(want)) << "pixel " << i;
    const ImageRGBA8& from = full_lf ? s.lf : s.preview;
    for (int c = 0; c < 4; ++c) ASSERT_EQ(out.pixels[4 * i + c], from.pixels[4 * i + c]);
    std::uint8_t expect_view[4];
    source_colour(want, expect_view);
    for (int c = 0; c < 4; ++c) ASSERT_EQ(view.pixels[4 * i + c], expect_view[c]);
  }
  EXPECT_EQ(counts[CompositorSource::FullLightField], n_full);
  EXPECT_EQ(counts[CompositorSource::Preview], n_prev);
  EXPECT_EQ(counts.total(), std::uint64_t(w * h));
}

TEST(Compositor, FallbackBeatsACoarserPreview) {
  const int w = 9, h = 4;
  Sources s = make_sources(w, h, 3);
  CompositorFrame f{nullptr, false,   &s.lf,   &s.lod, &s.preview, make_source_lods(4.0, 8.0),
                    nullptr, {}};
  ImageRGBA8 out;
  ImageGray8 src;
  composite_cpu(f, w, h, out, src);
  for (int i = 0; i < w * h; ++i) {
    CompositorSource want = CompositorSource::Preview;  // LF LOD none: only the preview
    if (s.lod.pixels[i] == kLfLodFull) want = CompositorSource::FullLightField;
    if (s.lod.pixels[i] == kLfLodFallback) want = CompositorSource::Fallback;  // -2 > -3
    ASSERT_EQ(src.pixels[i], std::uint8_t(want)) << "pixel " << i;
  }
}

TEST(Compositor, TiesGoToTheVolumeRenderer) {
  const int w = 6, h = 6;
  Sources s = make_sources(w, h, 4);
  // Preview at full rate ties the full light field (0) and the fallback ties nothing.
  CompositorFrame f{nullptr, false,   &s.lf,   &s.lod, &s.preview, make_source_lods(8.0, 1.0),
                    nullptr, {}};
  ImageRGBA8 out;
  ImageGray8 src;
  const CompositorCounts counts = composite_cpu(f, w, h, out, src);
  EXPECT_EQ(counts[CompositorSource::Preview], std::uint64_t(w * h));
  // Full volume and full light field tie at 0 too: the full volume wins.
  CompositorFrame g{&s.full, true, &s.lf, &s.lod, nullptr, {}, nullptr, {}};
  EXPECT_EQ(composite_cpu(g, w, h, out, src)[CompositorSource::FullVolume], std::uint64_t(w * h));
}

TEST(Compositor, NoSourceGivesTransparentBlackAndNone) {
  const int w = 5, h = 3;
  Sources s = make_sources(w, h, 5);
  for (auto& v : s.lod.pixels) v = kLfLodNone;
  CompositorFrame f{&s.full, false, &s.lf, &s.lod, nullptr, {}, nullptr, {}};
  ImageRGBA8 out, view;
  ImageGray8 src;
  const CompositorCounts counts = composite_cpu(f, w, h, out, src, &view);
  EXPECT_EQ(counts[CompositorSource::None], std::uint64_t(w * h));
  for (auto v : out.pixels) EXPECT_EQ(v, 0);
  for (int i = 0; i < w * h; ++i) {
    EXPECT_EQ(view.pixels[4 * i + 0], 0);
    EXPECT_EQ(view.pixels[4 * i + 3], 255);
  }
}

// Light-field pixels whose samples disagree take the preview in, linearly from blend.lo to
// blend.hi; only where the preview is there, only over light-field pixels, and counted as
// the preview's once it weighs half or more.
TEST(Compositor, BlendsThePreviewIntoUncertainLightFieldPixels) {
  const int w = 256, h = 2;
  ImageRGBA8 lf(w, h), preview(w, h), full(w, h);
  ImageGray8 lod(w, h), spread(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::fill_n(lf.at(x, y), 4, std::uint8_t(40));
      std::fill_n(preview.at(x, y), 4, std::uint8_t(240));
      *lod.at(x, y) = y == 0 ? kLfLodFull : kLfLodFallback;
      *spread.at(x, y) = std::uint8_t(x);
    }
  CompositorFrame f{nullptr, false, &lf, &lod, &preview, {}, nullptr, {}};
  f.light_field_spread = &spread;
  f.blend.lo = 10.f;
  f.blend.hi = 30.f;
  f.lods.fallback = 0.f;  // the fallback above the preview too: both rows are light field
  ImageRGBA8 out;
  ImageGray8 src;
  const CompositorCounts counts = composite_cpu(f, w, h, out, src);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double t = std::clamp((x - 10.0) / 20.0, 0.0, 1.0);
      const double expect = 40.0 + t * 200.0;
      EXPECT_NEAR(out.at(x, y)[0], expect, 1.0) << x;
      EXPECT_EQ(out.at(x, y)[0], out.at(x, y)[3]);
      const CompositorSource lf_source =
          y == 0 ? CompositorSource::FullLightField : CompositorSource::Fallback;
      EXPECT_EQ(src.at(x, y)[0],
                std::uint8_t(t >= 0.5 - 1e-9 ? CompositorSource::Preview : lf_source))
          << x;
    }
  EXPECT_EQ(counts.total(), std::uint64_t(w * h));
  // No preview this frame: the light field as it is.
  f.preview = nullptr;
  composite_cpu(f, w, h, out, src);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) EXPECT_EQ(out.pixels[i], 40);
  // Off (hi <= lo), or no spread map: no blending.
  f.preview = &preview;
  f.blend.hi = f.blend.lo;
  composite_cpu(f, w, h, out, src);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) EXPECT_EQ(out.pixels[i], 40);
  f.blend.hi = 30.f;
  f.light_field_spread = nullptr;
  composite_cpu(f, w, h, out, src);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) EXPECT_EQ(out.pixels[i], 40);
  // The full volume, where valid, is never blended.
  std::fill(full.pixels.begin(), full.pixels.end(), std::uint8_t(90));
  f.full_volume = &full;
  f.full_volume_valid = true;
  f.light_field_spread = &spread;
  composite_cpu(f, w, h, out, src);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) EXPECT_EQ(out.pixels[i], 90);
}

TEST(Compositor, SourceColoursAreTheDesignColours) {
  std::uint8_t c[4];
  source_colour(CompositorSource::FullVolume, c);
  EXPECT_TRUE(c[0] == 0 && c[1] == 255 && c[2] == 0);
  source_colour(CompositorSource::Preview, c);
  EXPECT_TRUE(c[0] == 255 && c[1] == 0 && c[2] == 0);
  source_colour(CompositorSource::Fallback, c);
  EXPECT_TRUE(c[0] == 0 && c[1] == 0 && c[2] == 255);
  source_colour(CompositorSource::FullLightField, c);
  EXPECT_TRUE(c[0] == c[1] && c[1] == c[2] && c[0] > 0 && c[0] < 255);
}

TEST(Compositor, RejectsMismatchedImages) {
  Sources s = make_sources(8, 8, 6);
  ImageRGBA8 small = tagged(4, 8, 1), out;
  ImageGray8 src;
  CompositorFrame bad_size{nullptr, false, &s.lf, &s.lod, &small, {}, nullptr, {}};
  EXPECT_THROW(composite_cpu(bad_size, 8, 8, out, src), Error);
  CompositorFrame lf_without_lod{nullptr, false, &s.lf, nullptr, nullptr, {}, nullptr, {}};
  EXPECT_THROW(composite_cpu(lf_without_lod, 8, 8, out, src), Error);
  EXPECT_THROW(make_source_lods(0.5, 2.0), Error);
  EXPECT_THROW(make_source_lods(8.0, std::nan("")), Error);
}

TEST(Compositor, SameViewWrapsAzimuth) {
  ViewParams a, b;
  a.azimuth_deg = 179.9999999999;
  b.azimuth_deg = -180.0;
  EXPECT_TRUE(same_view(a, b, 1e-6));
  b.distance = a.distance + 1e-3;
  EXPECT_FALSE(same_view(a, b, 1e-6));
  ViewParams c = a;
  c.aperture += 0.5;
  EXPECT_FALSE(same_view(a, c));
  EXPECT_TRUE(same_view(a, a));
}

}  // namespace
}  // namespace lfc
