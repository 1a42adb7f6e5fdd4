// The off-axis projective camera light-field pages are rendered with: a single bright
// blob must land at the texel the analytic projection (ProjectiveCamera::project, the
// light-field README's convention) predicts, for an on-axis window, a strongly off-axis
// window and a mirrored basis; sub-rectangles must tile the whole image; from_pinhole must
// reproduce the pinhole render. Both mappers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "tests/support/image_stats.h"
#include "tests/support/synthetic_volumes.h"
#include "vtklfc/core/lightfield/camera_layout.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {
namespace {

void keep(const ImageRGBA8& img, const std::string& name) {
  const char* dir = std::getenv("LFC_RENDER_TEST_DIR");
  if (dir && *dir) io::write_png(std::string(dir) + "/" + name + ".png", img);
}

/// A 33^3 volume (spacing 0.5, so world box [0, 16]^3) with one Gaussian blob off centre.
struct BlobScene {
  glm::dvec3 voxel{21.0, 11.0, 17.0};
  glm::dvec3 spacing{0.5, 0.5, 0.5};
  std::shared_ptr<VolumeScene> scene;
  glm::dvec3 world() const { return voxel * spacing; }

  BlobScene() {
    scene = std::make_shared<VolumeScene>(lfc::testing::make_blob(33, spacing, voxel, 1.2));
    TransferFunction tf = scene->transfer_function();
    tf.preset = Preset::Grey;
    tf.window = {0.0, 1000.0};
    tf.opacity_start = 0.0;
    tf.opacity_gamma = 1.0;
    tf.opacity_max = 0.5;
    tf.opacity_unit_distance = 0.5;
    scene->set_transfer_function(tf);
  }
};

/// Camera at `eye` with a right-handed basis around `normal`, rotated by `roll` about it,
/// image plane at distance `focal` with its origin such that the principal point (the
/// foot of the eye on the plane) is at texel (cx, cy).
ProjectiveCamera make_camera(glm::dvec3 eye, glm::dvec3 normal, double roll_deg, double focal,
                             double texel, double cx, double cy) {
  ProjectiveCamera c;
  c.eye = eye;
  c.normal = glm::normalize(normal);
  const glm::dvec3 helper = std::abs(c.normal.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
  glm::dvec3 ex = glm::normalize(glm::cross(helper, c.normal));
  const glm::dmat4 roll = glm::rotate(glm::dmat4(1.0), glm::radians(roll_deg), c.normal);
  ex = glm::dvec3(roll * glm::dvec4(ex, 0.0));
  c.e_x = glm::normalize(ex);
  c.e_y = glm::normalize(glm::cross(c.normal, c.e_x));  // e_x x e_y = normal
  const glm::dvec3 principal = eye + focal * c.normal;
  c.origin = principal - cx * texel * c.e_x - cy * texel * c.e_y;
  c.texel = texel;
  return c;
}

class PageCameraTest : public ::testing::TestWithParam<MapperKind> {
 protected:
  std::string tag(const std::string& what) const {
    return std::string(to_string(GetParam())) + "_page_" + what;
  }
  /// RMSE allowed between renders of the same rays through different windows.
  double tolerance() const { return GetParam() == MapperKind::Gpu ? 0.5 : 2.5; }
  /// Renders `rect`, returns the blob's alpha centroid in texel coordinates.
  glm::dvec2 blob_texel(OffscreenRenderer& r, const ProjectiveCamera& cam, const TexelRect& rect,
                        const std::string& name) {
    const ImageRGBA8 img = r.render(cam, rect);
    keep(img, tag(name));
    EXPECT_GT(lfc::testing::max_alpha(img), 64) << name << ": blob not visible";
    const glm::dvec2 c = lfc::testing::alpha_centroid(img);
    return c + glm::dvec2(rect.x0, rect.y0);
  }
};

TEST_P(PageCameraTest, BlobLandsAtTheAnalyticTexelOnAxis) {
  BlobScene b;
  OffscreenRenderer r(b.scene, GetParam());
  const glm::dvec3 centre = b.scene->bounds().center();
  const glm::dvec3 eye = centre + glm::dvec3(30.0, -22.0, 14.0);
  const ProjectiveCamera cam = make_camera(eye, centre - eye, 17.0, 20.0, 0.09, 96.0, 96.0);
  glm::dvec2 expected;
  ASSERT_TRUE(cam.project(b.world(), expected));
  const glm::dvec2 got = blob_texel(r, cam, TexelRect{0, 0, 192, 192}, "on_axis");
  std::printf("[ page     ] on-axis: expected (%.2f, %.2f), rendered (%.2f, %.2f)\n", expected.x,
              expected.y, got.x, got.y);
  EXPECT_NEAR(got.x, expected.x, 0.5);
  EXPECT_NEAR(got.y, expected.y, 0.5);
}

TEST_P(PageCameraTest, BlobLandsAtTheAnalyticTexelFarOffAxis) {
  BlobScene b;
  OffscreenRenderer r(b.scene, GetParam());
  const glm::dvec3 centre = b.scene->bounds().center();
  const glm::dvec3 eye = centre + glm::dvec3(-26.0, 20.0, -12.0);
  // The camera looks 35 degrees away from the volume: the blob projects far from the
  // principal point, and only a small window around it is rendered.
  const glm::dvec3 to_c = glm::normalize(centre - eye);
  const glm::dvec3 side = glm::normalize(glm::cross(to_c, glm::dvec3(0, 0, 1)));
  const glm::dvec3 normal =
      std::cos(glm::radians(35.0)) * to_c + std::sin(glm::radians(35.0)) * side;
  const ProjectiveCamera cam = make_camera(eye, normal, -40.0, 15.0, 0.06, 50.0, 40.0);
  glm::dvec2 expected;
  ASSERT_TRUE(cam.project(b.world(), expected));
  const double off_axis = glm::length(expected - glm::dvec2(50.0, 40.0));
  const int ix = int(std::floor(expected.x)), iy = int(std::floor(expected.y));
  const TexelRect rect{ix - 32, iy - 32, ix + 32, iy + 32};
  const glm::dvec2 got = blob_texel(r, cam, rect, "off_axis");
  std::printf(
      "[ page     ] off-axis (%.0f texels from the principal point): expected (%.2f, "
      "%.2f), rendered (%.2f, %.2f)\n",
      off_axis, expected.x, expected.y, got.x, got.y);
  EXPECT_GT(off_axis, 150.0) << "the test window must be far off axis";
  EXPECT_NEAR(got.x, expected.x, 0.5);
  EXPECT_NEAR(got.y, expected.y, 0.5);
}

TEST_P(PageCameraTest, MirroredBasisRendersMirrored) {
  BlobScene b;
  OffscreenRenderer r(b.scene, GetParam());
  const glm::dvec3 centre = b.scene->bounds().center();
  const glm::dvec3 eye = centre + glm::dvec3(5.0, 34.0, -9.0);
  ProjectiveCamera cam = make_camera(eye, centre - eye, 63.0, 20.0, 0.08, 80.0, 64.0);
  // Left-handed: e_x flipped, origin moved so the same plane region is covered.
  cam.origin += 160.0 * cam.texel * cam.e_x;
  cam.e_x = -cam.e_x;
  glm::dvec2 expected;
  ASSERT_TRUE(cam.project(b.world(), expected));
  const glm::dvec2 got = blob_texel(r, cam, TexelRect{0, 0, 160, 128}, "mirrored");
  EXPECT_NEAR(got.x, expected.x, 0.5);
  EXPECT_NEAR(got.y, expected.y, 0.5);
}

TEST_P(PageCameraTest, SubRectanglesTileTheImage) {
  auto scene = std::make_shared<VolumeScene>(lfc::testing::make_cells(40));
  OffscreenRenderer r(scene, GetParam());
  const glm::dvec3 centre = scene->bounds().center();
  const glm::dvec3 eye = centre + glm::dvec3(70.0, 40.0, 50.0);
  const ProjectiveCamera cam = make_camera(eye, centre - eye, 0.0, 30.0, 0.12, 64.0, 64.0);
  const ImageRGBA8 whole = r.render(cam, TexelRect{0, 0, 128, 128});
  ImageRGBA8 tiled(128, 128);
  for (int ty = 0; ty < 2; ++ty)
    for (int tx = 0; tx < 2; ++tx) {
      const TexelRect rect{tx * 64, ty * 64, tx * 64 + 64, ty * 64 + 64};
      const ImageRGBA8 page = r.render(cam, rect);
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
          std::copy_n(page.at(x, y), 4, tiled.at(rect.x0 + x, rect.y0 + y));
    }
  keep(whole, tag("whole"));
  keep(tiled, tag("tiled"));
  ASSERT_GT(lfc::testing::count_alpha_above(whole, 8), 128 * 128 / 10);
  // The same rays, cast in four windows. The GPU mapper gives the same bits; the
  // fixed-point mapper quantizes ray positions relative to its window (15-bit fixed
  // point), which moves samples by a fraction of a step.
  EXPECT_LT(lfc::testing::rmse(whole, tiled), tolerance());
  EXPECT_GT(lfc::testing::luminance_correlation(whole, tiled), 0.999);
}

TEST_P(PageCameraTest, FromPinholeReproducesThePinholeView) {
  auto scene = std::make_shared<VolumeScene>(lfc::testing::make_cells(40));
  OffscreenRenderer r(scene, GetParam());
  ViewParams view;
  view.azimuth_deg = 75.0;
  view.elevation_deg = -20.0;
  const PinholeCamera pin = make_pinhole(view, scene->bounds(), 96, 64);
  TexelRect rect;
  const ProjectiveCamera cam = from_pinhole(pin, &rect);
  // The pinhole's centre pixel ray and the projective camera agree analytically ...
  glm::dvec2 p;
  ASSERT_TRUE(cam.project(glm::dvec3(pin.eye) + 7.0 * glm::dvec3(pin.pixel_direction(10, 50)), p));
  EXPECT_NEAR(p.x, 10.5, 1e-3);
  EXPECT_NEAR(p.y, 50.5, 1e-3);
  // ... and a page of it is the same part of the pinhole render.
  const ImageRGBA8 full = r.render(pin);
  const ImageRGBA8 part = r.render(cam, TexelRect{32, 16, 80, 48});
  ImageRGBA8 crop(48, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 48; ++x) std::copy_n(full.at(32 + x, 16 + y), 4, crop.at(x, y));
  EXPECT_LT(lfc::testing::rmse(crop, part), tolerance());
}

TEST_P(PageCameraTest, LightFieldCamerasPutTheBlobWhereTheyProjectIt) {
  BlobScene b;
  OffscreenRenderer r(b.scene, GetParam());
  const Box box = b.scene->bounds();
  const double texel = box.radius() / 60.0;
  std::vector<LFCamera> cameras =
      spherical_cameras(box, box.center(), 3.0 * box.radius(), fibonacci_directions(6), texel);
  TwoPlaneGrid grid;
  grid.distance = 3.0 * box.radius();
  grid.extent = 1.5 * box.radius();
  grid.grid = 2;  // four sheared (off-axis) frusta over one image plane
  for (const LFCamera& c : two_plane_cameras(box, grid, texel)) cameras.push_back(c);
  constexpr std::uint32_t kPage = 32;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const ProjectiveCamera cam = from_lf_camera(cameras[k]);
    glm::vec2 expected;
    ASSERT_TRUE(cameras[k].project(glm::vec3(b.world()), expected)) << k;
    // The page holding the blob's projection, widened by one page on each side so that
    // the whole blob is inside the rendered rectangle.
    const std::uint32_t tx = std::uint32_t(expected.x) / kPage,
                        ty = std::uint32_t(expected.y) / kPage;
    TexelRect rect = page_rect(tx, ty, kPage);
    rect.x0 -= int(kPage);
    rect.y0 -= int(kPage);
    rect.x1 += int(kPage);
    rect.y1 += int(kPage);
    const glm::dvec2 got = blob_texel(r, cam, rect, "lf" + std::to_string(k));
    EXPECT_NEAR(got.x, expected.x, 0.5) << "camera " << k;
    EXPECT_NEAR(got.y, expected.y, 0.5) << "camera " << k;
    // A page well outside the camera's window over the volume box is empty.
    const ImageRGBA8 empty = r.render(cam, page_rect(cameras[k].width / kPage + 2, 0, kPage));
    EXPECT_EQ(lfc::testing::max_alpha(empty), 0) << "camera " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Mappers, PageCameraTest,
                         ::testing::Values(MapperKind::Gpu, MapperKind::Cpu),
                         [](const auto& param_info) {
                           return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace lfc::scene
