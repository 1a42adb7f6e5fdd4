// Offscreen rendering of synthetic volumes with both mappers: coverage and transparent
// background, premultiplied alpha, view dependence, anisotropic spacing, preview versus
// full resolution, and bad arguments. Set LFC_RENDER_TEST_DIR to keep the images as PNGs.
#include "vtklfc/vtk/offscreen_renderer.h"

#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/image_stats.h"
#include "tests/support/synthetic_volumes.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/io/image_io.h"

namespace lfc::scene {
namespace {

using lfc::testing::make_cells;
using lfc::testing::make_cube;

void keep(const ImageRGBA8& img, const std::string& name) {
  const char* dir = std::getenv("LFC_RENDER_TEST_DIR");
  if (dir && *dir) io::write_png(std::string(dir) + "/" + name + ".png", img);
}

class OffscreenRendererTest : public ::testing::TestWithParam<MapperKind> {
 protected:
  std::string tag(const std::string& what) const {
    return std::string(to_string(GetParam())) + "_" + what;
  }
};

TEST_P(OffscreenRendererTest, ImageIsNotBlankAndBackgroundIsClear) {
  auto scene = std::make_shared<VolumeScene>(make_cells(48));
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  const ImageRGBA8 img = r.render(make_pinhole(view, scene->bounds(), 160, 128));
  keep(img, tag("cells"));
  ASSERT_EQ(img.width, 160);
  ASSERT_EQ(img.height, 128);
  const int covered = lfc::testing::count_alpha_above(img, 8);
  std::printf("[ render   ] %s 160x128: %.3f s, %d pixels covered\n", to_string(GetParam()),
              r.last_render_seconds(), covered);
  // The volume fills a good part of the view at distance 3 R with a 30 degree field ...
  EXPECT_GT(covered, 160 * 128 / 20);
  // ... and the corners, outside the volume's silhouette, are fully transparent.
  for (auto [x, y] : {std::pair{0, 0}, {159, 0}, {0, 127}, {159, 127}})
    EXPECT_EQ(img.at(x, y)[3], 0) << x << "," << y;
  EXPECT_LE(lfc::testing::premultiplied_violation(img), 1) << "colour exceeds alpha";
  EXPECT_GT(lfc::testing::max_alpha(img), 128);
}

TEST_P(OffscreenRendererTest, ChangesWithAzimuth) {
  auto scene = std::make_shared<VolumeScene>(make_cells(48));
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  const ImageRGBA8 a = r.render(make_pinhole(view, scene->bounds(), 128, 128));
  const ImageRGBA8 same = r.render(make_pinhole(view, scene->bounds(), 128, 128));
  view.azimuth_deg += 60.0;
  const ImageRGBA8 b = r.render(make_pinhole(view, scene->bounds(), 128, 128));
  keep(a, tag("az30"));
  keep(b, tag("az90"));
  EXPECT_LT(lfc::testing::rmse(a, same), 0.5) << "the same view renders the same image";
  EXPECT_GT(lfc::testing::rmse(a, b), 5.0) << "turning the camera changes the image";
}

TEST_P(OffscreenRendererTest, AnisotropicSpacingIsHonoured) {
  // The same 16^3 cube of voxels with 1x and 4x z spacing, seen from the side (+x, z up)
  // by one camera: it must be 4x as tall and equally wide.
  auto flat = std::make_shared<VolumeScene>(make_cube(20, {1, 1, 1}, 2, 17));
  auto tall = std::make_shared<VolumeScene>(make_cube(20, {1, 1, 4}, 2, 17));
  for (auto* s : {flat.get(), tall.get()}) {
    TransferFunction tf = s->transfer_function();
    tf.window = {0.0, 1000.0};
    tf.opacity_unit_distance = 1.0;  // same opacity per world length in both
    s->set_transfer_function(tf);
  }
  ViewParams view;
  view.azimuth_deg = 0.0;
  view.elevation_deg = 0.0;
  view.fov_deg = 40.0;
  const PinholeCamera cam = make_pinhole(view, tall->bounds(), 200, 256);
  // Both cubes share their centre in x and y, the tall one is centred higher in z: aim
  // the camera at each one's centre by shifting it vertically only.
  PinholeCamera cam_flat = cam;
  cam_flat.eye.z -= float(tall->bounds().center().z - flat->bounds().center().z);
  OffscreenRenderer rf(flat, GetParam()), rt(tall, GetParam());
  const ImageRGBA8 a = rf.render(cam_flat), b = rt.render(cam);
  keep(a, tag("cube_1x"));
  keep(b, tag("cube_4x"));
  const int threshold = lfc::testing::max_alpha(b) / 2;
  const auto ea = lfc::testing::silhouette(a, threshold),
             eb = lfc::testing::silhouette(b, threshold);
  std::printf("[ render   ] side view 1x: %d x %d px, 4x: %d x %d px\n", ea.width(), ea.height(),
              eb.width(), eb.height());
  ASSERT_GT(ea.height(), 20);
  EXPECT_NEAR(double(eb.height()) / ea.height(), 4.0, 0.2);
  EXPECT_NEAR(eb.width(), ea.width(), 2);
  EXPECT_NEAR(double(ea.height()) / ea.width(), 1.0, 0.1);
}

TEST_P(OffscreenRendererTest, PreviewIsCloseToFullButNotIdentical) {
  auto scene = std::make_shared<VolumeScene>(make_cells(64));
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  const PinholeCamera cam = make_pinhole(view, scene->bounds(), 192, 192);
  r.render(cam);  // warm-up: shader compilation and texture upload are not render time
  r.render(cam, RenderQuality::preview());
  const ImageRGBA8 full = r.render(cam);
  const double t_full = r.last_render_seconds();
  const ImageRGBA8 preview = r.render(cam, RenderQuality::preview());
  const double t_preview = r.last_render_seconds();
  keep(full, tag("full"));
  keep(preview, tag("preview"));
  const double e = lfc::testing::rmse(full, preview);
  const double s = ssim(full, preview, glm::vec3(0.0f)).mean;
  std::printf("[ render   ] %s 192x192 full %.4f s, preview %.4f s (%.1fx); SSIM %.4f, rmse %.2f\n",
              to_string(GetParam()), t_full, t_preview, t_full / t_preview, s, e);
  EXPECT_GT(e, 0.5) << "the preview must differ from full resolution";
  EXPECT_LT(s, 0.9999);
  EXPECT_GT(s, 0.95) << "but show the same structures";
  EXPECT_GT(lfc::testing::luminance_correlation(full, preview), 0.98);
}

TEST_P(OffscreenRendererTest, RejectsBadArguments) {
  auto scene = std::make_shared<VolumeScene>(make_cells(16));
  OffscreenRenderer r(scene, GetParam());
  ProjectiveCamera cam = from_pinhole(make_pinhole(ViewParams{}, scene->bounds(), 32, 32));
  EXPECT_THROW(r.render(cam, TexelRect{0, 0, 0, 10}), Error);
  EXPECT_THROW(r.render(cam, TexelRect{0, 0, 100000, 10}), Error);
  RenderQuality q;
  q.image_sample_distance = 0.5;
  EXPECT_THROW(r.render(cam, TexelRect{0, 0, 32, 32}, q), Error);
  ProjectiveCamera skew = cam;
  skew.e_y = glm::normalize(cam.e_y + 0.3 * cam.e_x);
  EXPECT_THROW(r.render(skew, TexelRect{0, 0, 32, 32}), Error);
  ProjectiveCamera behind = cam;
  behind.origin = cam.eye - (cam.origin - cam.eye);
  EXPECT_THROW(r.render(behind, TexelRect{0, 0, 32, 32}), Error);
  // Still usable after the refusals.
  EXPECT_GT(lfc::testing::count_alpha_above(r.render(cam, TexelRect{0, 0, 32, 32}), 8), 0);
}

TEST(OffscreenRenderer, VolumeLargerThanAGlTextureIsRendered) {
  // 2100 voxels along x exceeds Mesa's 3D texture limit (2048): the GPU mapper must split
  // the volume into blocks and show what the CPU mapper shows, not an empty picture.
  auto scene = std::make_shared<VolumeScene>(lfc::testing::make_volume(
      2100, 6, 6, {1, 40, 40}, [](int x, int, int) { return (x / 150) % 2 ? 1000.0 : 100.0; }));
  ViewParams view;
  view.azimuth_deg = 90.0;
  view.elevation_deg = 10.0;
  view.distance = 1.3;
  view.fov_deg = 45.0;
  const PinholeCamera cam = make_pinhole(view, scene->bounds(), 256, 64);
  OffscreenRenderer gpu(scene, MapperKind::Gpu), cpu(scene, MapperKind::Cpu);
  const ImageRGBA8 a = gpu.render(cam), b = cpu.render(cam);
  keep(a, "large_gpu");
  keep(b, "large_cpu");
  const int covered = lfc::testing::count_alpha_above(a, 16);
  EXPECT_GT(covered, 256 * 4);
  EXPECT_NEAR(covered, lfc::testing::count_alpha_above(b, 16), covered / 5);
  EXPECT_GT(lfc::testing::luminance_correlation(a, b), 0.95);
}

// Two channels shown together (composite): a blob in one channel, red, and a blob in the
// other, cyan, at opposite ends of the x axis. Seen from -y (x to the right), the left
// blob is red and the right one cyan (green, no red); MIP keeps the two colours apart too.
TEST_P(OffscreenRendererTest, CompositeChannelsRenderInTheirOwnColours) {
  const int n = 32;
  VolumePtr left = lfc::testing::make_blob(n, glm::dvec3(1.0), glm::dvec3(8, 16, 16), 3.0);
  VolumePtr right = lfc::testing::make_blob(n, glm::dvec3(1.0), glm::dvec3(23, 16, 16), 3.0);
  TransferFunction red = default_transfer_function(*left, Preset::Red);
  TransferFunction green = default_transfer_function(*right, Preset::Cyan);
  red.window = green.window = {10.0, 900.0};
  auto scene = std::make_shared<VolumeScene>(std::vector<VolumePtr>{left, right},
                                             std::vector<TransferFunction>{red, green});
  ASSERT_EQ(scene->channel_count(), 2);
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  view.azimuth_deg = -90.0;  // the eye on the -y side
  view.elevation_deg = 0.0;
  for (BlendMode mode : {BlendMode::Composite, BlendMode::MaximumIntensity}) {
    scene->set_blend_mode(mode);
    const ImageRGBA8 img = r.render(make_pinhole(view, scene->bounds(), 128, 96));
    keep(img, tag(std::string("composite_") + to_string(mode)));
    double red_l = 0, green_l = 0, red_r = 0, green_r = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const std::uint8_t* p = img.at(x, y);
        (x < img.width / 2 ? red_l : red_r) += p[0];
        (x < img.width / 2 ? green_l : green_r) += p[1];
      }
    SCOPED_TRACE(to_string(mode));
    EXPECT_GT(red_l, 4.0 * green_l);
    EXPECT_GT(green_r, 4.0 * red_r);
    EXPECT_GT(red_l, 1000.0);
    EXPECT_GT(green_r, 1000.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Mappers, OffscreenRendererTest,
                         ::testing::Values(MapperKind::Gpu, MapperKind::Cpu),
                         [](const auto& param_info) {
                           return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace lfc::scene
