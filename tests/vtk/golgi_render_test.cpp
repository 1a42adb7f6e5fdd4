// The real Golgi stack (25 slices, ImageJ calibration 0.3514 x 0.3514 x 0.3876 micron)
// read by lfc_io and rendered by both mappers: the default transfer function shows its
// structures, and seen from the side the stack is as flat as its spacing says: the
// silhouette of the whole box matches the analytic projection of its corners, which for
// voxel units (spacing ignored) would be 10 % lower.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/image_stats.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {
namespace {

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

void keep(const ImageRGBA8& img, const std::string& name) {
  const char* dir = std::getenv("LFC_RENDER_TEST_DIR");
  if (dir && *dir) io::write_png(std::string(dir) + "/" + name + ".png", img);
}

/// Pixel bounding box of the projections of the 8 box corners.
lfc::testing::Extent projected_box(const PinholeCamera& pin, const Box& b) {
  const ProjectiveCamera cam = from_pinhole(pin);
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 c((i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y,
                       (i & 4) ? b.hi.z : b.lo.z);
    glm::dvec2 p(0.0);
    EXPECT_TRUE(cam.project(c, p));
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  // Pixels whose centres lie inside [x0, x1] x [y0, y1].
  return {int(std::ceil(x0 - 0.5)), int(std::ceil(y0 - 0.5)), int(std::floor(x1 - 0.5)),
          int(std::floor(y1 - 0.5))};
}

class GolgiRenderTest : public ::testing::TestWithParam<MapperKind> {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
    volume_ = io::read_stack(kGolgi);
  }
  std::string tag(const std::string& what) const {
    return std::string("golgi_") + to_string(GetParam()) + "_" + what;
  }
  VolumePtr volume_;
};

TEST_P(GolgiRenderTest, DefaultTransferFunctionShowsTheGolgi) {
  auto scene = std::make_shared<VolumeScene>(volume_);
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  view.distance = 2.0;  // the Golgi is a small part of the field
  const ImageRGBA8 img = r.render(make_pinhole(view, scene->bounds(), 256, 256));
  keep(img, tag("default"));
  const int covered = lfc::testing::count_alpha_above(img, 32);
  std::printf("[ golgi    ] %s 256x256: %.3f s, %d pixels with alpha > 32, window [%g, %g]\n",
              to_string(GetParam()), r.last_render_seconds(), covered,
              scene->transfer_function().window.lo, scene->transfer_function().window.hi);
  EXPECT_GT(covered, 500) << "the bright structures are visible";
  EXPECT_LT(covered, 256 * 256 / 4) << "the dim background stays transparent";
  EXPECT_GT(lfc::testing::max_alpha(img), 200);
  for (auto [x, y] : {std::pair{0, 0}, {255, 0}, {0, 255}, {255, 255}})
    EXPECT_EQ(img.at(x, y)[3], 0) << x << "," << y;
}

TEST_P(GolgiRenderTest, IsAsFlatAsItsSpacingSays) {
  const VolumeGrid& g = volume_->grid();
  ASSERT_EQ(g.nz, 25);
  ASSERT_NEAR(g.spacing.z, 0.3876, 1e-4);
  ASSERT_NEAR(g.spacing.x, 0.35144, 1e-4);
  // Make every non-zero voxel opaque, so the silhouette is the stack's whole box.
  TransferFunction tf = default_transfer_function(*volume_, Preset::Grey);
  tf.window = {0.0, 10.0};
  tf.opacity_start = 0.0;
  tf.opacity_max = 1.0;
  tf.opacity_gamma = 1.0;
  auto scene = std::make_shared<VolumeScene>(volume_, tf);
  OffscreenRenderer r(scene, GetParam());
  ViewParams side;  // from +x, level: image x is world y, image y is world -z
  side.azimuth_deg = 0.0;
  side.elevation_deg = 0.0;
  side.distance = 5.0;
  side.fov_deg = 12.0;
  const PinholeCamera cam = make_pinhole(side, scene->bounds(), 384, 192);
  const ImageRGBA8 img = r.render(cam);
  keep(img, tag("side"));
  const auto got = lfc::testing::silhouette(img, 128);
  const auto want = projected_box(cam, scene->bounds());
  std::printf(
      "[ golgi    ] side silhouette %d x %d px (box projects to %d x %d): height/width "
      "%.3f, spacing says %.3f\n",
      got.width(), got.height(), want.width(), want.height(), double(got.height()) / got.width(),
      double(want.height()) / want.width());
  EXPECT_NEAR(got.width(), want.width(), 3);
  EXPECT_NEAR(got.height(), want.height(), 3);
  EXPECT_NEAR(got.y0, want.y0, 2);
  EXPECT_NEAR(got.x0, want.x0, 2);
  // Flat: 24 x 0.3876 micron high over 136 x 0.3514 micron wide (about 0.19 with the
  // near face's perspective); with the spacing ignored it would be 24 / 136.
  const double ratio = double(got.height()) / got.width();
  EXPECT_LT(ratio, 0.25);
  const double voxel_ratio = double(want.height()) / want.width() * (24.0 / 136.0) /
                             (24.0 * g.spacing.z / (136.0 * g.spacing.y));
  EXPECT_GT(std::abs(ratio - voxel_ratio),
            2.0 * std::abs(ratio - double(want.height()) / want.width()))
      << "closer to the calibrated shape than to the voxel-unit one";
}

INSTANTIATE_TEST_SUITE_P(Mappers, GolgiRenderTest,
                         ::testing::Values(MapperKind::Gpu, MapperKind::Cpu),
                         [](const auto& param_info) {
                           return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace lfc::scene
