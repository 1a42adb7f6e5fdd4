// Helpers of the light-field commands and measurements (vtklfc/vtk/lightfield_views.h,
// rotated layouts of lightfield_build.h): points between cameras are Voronoi vertices
// of the layout on U, the rotated layout puts one in the asked direction, views round-trip
// through their eye, partial residency keeps EMPTY pages and the asked fraction, and the
// source-colour and missing maps colour what the frame says. No rendering.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "vtklfc/core/compositor/compositor.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/ray_sampling.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/lightfield_views.h"

namespace lfc::scene {
namespace {

VolumeGrid slab_grid() {
  VolumeGrid g;
  g.nx = 60;
  g.ny = 50;
  g.nz = 12;
  g.spacing = {0.35, 0.35, 0.39};
  return g;
}

/// Distances from x to its three nearest cameras.
std::vector<double> three_nearest(const LightField& lf, const glm::dvec3& x) {
  std::vector<std::uint32_t> ids;
  lf.index().k_nearest(x, 4, ids);
  std::vector<double> d;
  for (std::uint32_t k : ids) d.push_back(glm::length(lf.index().point(k) - x));
  return d;
}

TEST(LightFieldViews, PointBetweenCamerasIsAVoronoiVertexOnTheSphere) {
  for (std::uint32_t n : {12u, 50u, 300u}) {
    LightFieldSpec spec;
    spec.camera_count = n;
    const LightField lf = build_light_field(slab_grid(), spec);
    const glm::dvec3 c(lf.surface().centre);
    // Directions all round (with few cameras the Voronoi vertex nearest a direction can be
    // the far-side circumcentre of three cameras: 12 cameras failed at some of these).
    std::vector<glm::dvec3> dirs{glm::dvec3(1, 0, 0), glm::dvec3(0.3, -0.5, 0.8)};
    for (int i = 0; i < 12; ++i)
      for (double el : {-60.0, -25.0, 35.0, 80.0})
        dirs.push_back(orbit_direction(17.0 + 30.0 * i, el));
    for (const glm::dvec3& dir : dirs) {
      double nearest = 0.0;
      const glm::dvec3 v = point_between_cameras(lf, c + 2.0 * dir, &nearest);
      EXPECT_NEAR(glm::length(v - c), double(lf.surface().radius), 1e-3 * lf.surface().radius);
      const std::vector<double> d = three_nearest(lf, v);
      EXPECT_NEAR(d[0], nearest, 1e-9);
      // Equidistant from three cameras, the fourth no closer.
      EXPECT_NEAR(d[1], d[0], 1e-5 * d[0]) << n << " cameras";
      EXPECT_NEAR(d[2], d[0], 1e-5 * d[0]) << n << " cameras";
      EXPECT_GE(d[3], d[0] * (1.0 - 1e-9));
      EXPECT_GT(nearest, 0.45 * lf.mean_spacing()) << n << " cameras";
    }
  }
}

TEST(LightFieldViews, PointBetweenCamerasOfAGridIsACellCentre) {
  LightFieldSpec spec;
  spec.parameterization = Parameterization::TwoPlane;
  spec.camera_count = 64;  // 8 x 8
  const LightField lf = build_light_field(slab_grid(), spec);
  const glm::dvec3 c = lf.bounds().center();
  double nearest = 0.0;
  const glm::dvec3 v = point_between_cameras(lf, c + glm::dvec3(3.0, 2.0, 40.0), &nearest);
  // On the plane, half a cell diagonal from the four corners of its cell.
  EXPECT_NEAR(glm::dot(v - glm::dvec3(lf.surface().centre), glm::dvec3(lf.surface().normal)), 0.0,
              1e-6 * lf.bounding_radius());
  EXPECT_NEAR(nearest, lf.mean_spacing() / std::sqrt(2.0), 1e-6 * lf.mean_spacing());
  const std::vector<double> d = three_nearest(lf, v);
  EXPECT_NEAR(d[3], d[0], 1e-6 * d[0]);  // four equidistant corners
}

TEST(LightFieldViews, RotatedLayoutPutsAPointBetweenCamerasInTheAskedDirection) {
  LightFieldSpec spec;
  spec.camera_count = 48;
  const glm::dvec3 dir = orbit_direction(35.0, 40.0);
  const LightField base = build_light_field(slab_grid(), spec);
  const LightField lf = rotated_spherical_light_field(slab_grid(), spec, dir);
  EXPECT_EQ(lf.camera_count(), 48u);
  EXPECT_EQ(lf.page_size(), base.page_size());
  EXPECT_DOUBLE_EQ(lf.texel_size(), base.texel_size());
  EXPECT_NEAR(lf.mean_spacing(), base.mean_spacing(), 1e-4 * base.mean_spacing());
  const glm::dvec3 eye = glm::dvec3(lf.surface().centre) + double(lf.surface().radius) * dir;
  const std::vector<double> d = three_nearest(lf, eye);
  EXPECT_NEAR(d[1], d[0], 1e-4 * d[0]);
  EXPECT_NEAR(d[2], d[0], 1e-4 * d[0]);
  EXPECT_GT(d[0], 0.45 * lf.mean_spacing());
}

TEST(LightFieldViews, ViewFromEyeRoundTrips) {
  LightFieldSpec spec;
  spec.camera_count = 20;
  const LightField lf = build_light_field(slab_grid(), spec);
  ViewParams v;
  v.azimuth_deg = -120.0;
  v.elevation_deg = 25.0;
  v.distance = 2.5;
  v.fov_deg = 22.0;
  v.aperture = 1.5;
  const PinholeCamera pin = make_pinhole(v, lf.bounds(), 64, 48);
  const ViewParams back = view_from_eye(lf, glm::dvec3(pin.eye), v);
  EXPECT_NEAR(back.azimuth_deg, v.azimuth_deg, 1e-4);
  EXPECT_NEAR(back.elevation_deg, v.elevation_deg, 1e-4);
  EXPECT_NEAR(back.distance, v.distance, 1e-5);
  EXPECT_EQ(back.fov_deg, v.fov_deg);
  EXPECT_EQ(back.aperture, v.aperture);
  EXPECT_THROW(view_from_eye(lf, lf.bounds().center()), Error);
}

TEST(LightFieldViews, ResidentSubsetKeepsEmptyPagesAndTheAskedFraction) {
  LightFieldSpec spec;
  spec.camera_count = 30;
  spec.page_size = 8;
  const LightField lf = build_light_field(slab_grid(), spec);
  PageStore store(lf.layout());
  std::vector<std::uint8_t> page(store.page_bytes(), 200);
  std::uint32_t stored = 0;
  for (PageIndex p = 0; p < lf.layout().page_count(); ++p) {
    if (p % 5 == 0) {
      store.put_empty(p);
    } else if (p % 7 != 0) {  // the rest stays missing
      store.put(p, page.data());
      ++stored;
    }
  }
  ASSERT_GT(stored, 1000u);
  auto resident = [](const std::vector<std::int32_t>& t) {
    std::uint32_t n = 0;
    for (std::int32_t e : t) n += e >= 0;
    return n;
  };
  EXPECT_EQ(resident_subset(store, 1.0, 1), store.slots());
  const std::vector<std::int32_t> none = resident_subset(store, 0.0, 1);
  EXPECT_EQ(resident(none), 0u);
  const std::vector<std::int32_t> part = resident_subset(store, 0.3, 9);
  // Binomial(stored, 0.3): within 5 standard deviations.
  const double sd = std::sqrt(stored * 0.3 * 0.7);
  EXPECT_NEAR(double(resident(part)), 0.3 * stored, 5.0 * sd);
  for (PageIndex p = 0; p < lf.layout().page_count(); ++p) {
    const std::int32_t e = store.slots()[p];
    if (e < 0) {
      EXPECT_EQ(none[p], e);  // EMPTY stays EMPTY, missing stays missing
      EXPECT_EQ(part[p], e);
    } else {
      EXPECT_TRUE(part[p] == e || part[p] == kNotResident);  // same slot or not resident
    }
  }
  EXPECT_EQ(resident_subset(store, 0.3, 9), part);  // seeded
  EXPECT_NE(resident_subset(store, 0.3, 10), part);
  EXPECT_THROW(resident_subset(store, 1.5, 1), Error);
  EXPECT_THROW(resident_subset(store, -0.1, 1), Error);
}

TEST(LightFieldViews, SourcesAndMissingMapsShowWhatTheFrameSays) {
  LightFieldFrame f;
  f.colour = ImageRGBA8(3, 1);
  f.lod = ImageGray8(3, 1);
  f.missing = ImageF(3, 1);
  const std::uint8_t lods[3] = {kLodFull, kLodFallback, kLodNone};
  const std::uint8_t alpha[3] = {255, 0, 255};
  const float miss[3] = {0.f, 0.5f, 1.f};
  for (int x = 0; x < 3; ++x) {
    *f.lod.at(x, 0) = lods[x];
    f.colour.at(x, 0)[3] = alpha[x];
    *f.missing.at(x, 0) = miss[x];
  }
  const ImageRGBA8 s = sources_map(f);
  std::uint8_t grey[4], blue[4];
  source_colour(CompositorSource::FullLightField, grey);
  source_colour(CompositorSource::Fallback, blue);
  EXPECT_EQ(s.at(0, 0)[0], grey[0]);  // opaque: full colour
  EXPECT_EQ(s.at(0, 0)[1], grey[1]);
  EXPECT_EQ(s.at(1, 0)[2], std::uint8_t(std::lround(blue[2] * 0.3)));  // transparent: dimmed
  EXPECT_EQ(s.at(1, 0)[0], 0);
  EXPECT_EQ(s.at(2, 0)[0] + s.at(2, 0)[1] + s.at(2, 0)[2], 0);  // no source: black
  for (int x = 0; x < 3; ++x) EXPECT_EQ(s.at(x, 0)[3], 255);
  const ImageGray8 m = missing_map(f);
  EXPECT_EQ(*m.at(0, 0), 0);
  EXPECT_EQ(*m.at(1, 0), 128);
  EXPECT_EQ(*m.at(2, 0), 255);
}

}  // namespace
}  // namespace lfc::scene
