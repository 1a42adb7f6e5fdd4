// The SSIM-vs-camera-count curve on a real stack (docs/lightfield.md): light fields of the
// golgi stack with 12, 48 and 192 cameras, rendered on the CPU from a view that sits
// between cameras (a Voronoi vertex of every layout, so no camera sees exactly this
// view), compared by SSIM with the full-resolution VTK rendering of the same view. More
// cameras must give a clearly higher SSIM, at the nearest-camera aperture and at one
// spacing. Small viewport and the fixed-point mapper keep it to seconds on Mesa.
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "vtklfc/io/image_io.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/io/zstack_sample.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/lightfield_fit.h"

namespace lfc::scene {
namespace {

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

void keep(const ImageRGBA8& img, const std::string& name) {
  const char* dir = std::getenv("LFC_RENDER_TEST_DIR");
  if (dir && *dir)
    io::write_png(std::string(dir) + "/" + name + ".png", over_background(img, 0, 0, 0));
}

// The thick translucent test stack (a small io::SampleStack) as a scene.
std::shared_ptr<VolumeScene> thick_sample_scene(std::int64_t nx, std::int64_t nz) {
  io::SampleOptions so;
  so.nx = so.ny = nx;
  so.nz = nz;
  const io::SampleStack sample(so);
  VolumeGrid g;
  g.nx = so.nx;
  g.ny = so.ny;
  g.nz = so.nz;
  g.spacing = so.spacing;
  auto volume = std::make_shared<Volume>(g, VoxelType::UInt16);
  for (std::int64_t z = 0; z < g.nz; ++z)
    sample.slice(z, static_cast<std::uint16_t*>(volume->data()) + z * g.nx * g.ny);
  return std::make_shared<VolumeScene>(volume);
}

TEST(LightFieldCurve, SsimRisesWithTheNumberOfCameras) {
  if (!std::filesystem::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  auto scene = std::make_shared<VolumeScene>(io::read_stack(kGolgi));
  CurveOptions o;
  o.camera_counts = {12, 48, 192};
  o.width = o.height = 160;
  o.view.azimuth_deg = 35.0;
  o.view.elevation_deg = 40.0;
  o.apertures = {0.0, 1.0};
  o.mapper = MapperKind::Cpu;
  o.keep_images = true;
  const std::vector<CurvePoint> pts = ssim_curve(scene, o, [](const CurvePoint& p) {
    std::printf(
        "[ curve    ] %4u cameras (spacing %5.2f deg, eye %.2f spacings from the nearest): "
        "SSIM %.4f at aperture 0, %.4f at aperture 1; build %.1f s, %" PRIu64 " of %" PRIu64
        " pages stored\n",
        p.cameras, p.mean_spacing_deg, p.eye_to_nearest, p.ssim[0], p.ssim[1], p.build_seconds,
        p.stored_pages, p.pages);
  });
  ASSERT_EQ(pts.size(), 3u);
  keep(pts[0].reference, "curve_reference");
  for (const CurvePoint& p : pts) {
    keep(p.frames[0], "curve_n" + std::to_string(p.cameras) + "_a0");
    // Between cameras: at a Voronoi vertex the nearest camera is about 0.55 - 0.8 mean
    // spacings away (0.58 on a perfect hexagonal lattice).
    EXPECT_GT(p.eye_to_nearest, 0.45) << p.cameras << " cameras";
    // The same view for every camera count (the layout is rotated, not the view).
    EXPECT_NEAR(p.view.azimuth_deg, 35.0, 1e-6);
    EXPECT_NEAR(p.view.elevation_deg, 40.0, 1e-6);
    EXPECT_GT(p.stored_pages, 0u);
  }
  // Measured here (Mesa, fixed-point mapper): aperture 0: 0.945, 0.965, 0.978; aperture 1:
  // 0.933, 0.970, 0.987. Each quadrupling of the cameras must raise SSIM by at least 0.005
  // (a third of the smallest step seen), and 12 -> 192 by at least 0.02.
  for (std::size_t a = 0; a < o.apertures.size(); ++a) {
    EXPECT_GT(pts[1].ssim[a], pts[0].ssim[a] + 0.005) << "aperture " << o.apertures[a];
    EXPECT_GT(pts[2].ssim[a], pts[1].ssim[a] + 0.005) << "aperture " << o.apertures[a];
    EXPECT_GT(pts[2].ssim[a], pts[0].ssim[a] + 0.02) << "aperture " << o.apertures[a];
  }
  // With 192 cameras the light-field picture is the VTK picture, up to resampling.
  EXPECT_GT(pts[2].ssim[1], 0.97);
}

/// One camera count of the depth-aware curve: 160 x 160, the view between cameras at
/// azimuth 35, elevation 40, apertures 0 and 1.5, the fixed-point mapper, images kept.
CurveOptions depth_curve(std::uint32_t cameras) {
  CurveOptions o;
  o.camera_counts = {cameras};
  o.width = o.height = 160;
  o.view.azimuth_deg = 35.0;
  o.view.elevation_deg = 40.0;
  o.apertures = {0.0, 1.5};
  o.mapper = MapperKind::Cpu;
  o.depth = true;
  o.keep_images = true;
  return o;
}

// Depth-aware sampling on the thick stack where the focal plane fails (issue 14): the
// same pages sampled on the cameras' depth layers register the membranes.
TEST(LightFieldCurve, DepthLayersRegisterAThickStackBetweenCameras) {
  const std::string path =
      std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_nuclear_envelope_drosophila.tif";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "test stack not found: " << path;
  auto scene = std::make_shared<VolumeScene>(io::read_stack(path));
  const CurveOptions o = depth_curve(64);
  const std::vector<CurvePoint> pts = ssim_curve(scene, o);
  ASSERT_EQ(pts.size(), 1u);
  const CurvePoint& p = pts[0];
  ASSERT_EQ(p.depth_ssim.size(), 2u);
  keep(p.reference, "depth_reference");
  for (std::size_t a = 0; a < 2; ++a) {
    keep(p.frames[a], "depth_focal_a" + std::to_string(a));
    keep(p.depth_frames[a], "depth_layers_a" + std::to_string(a));
    std::printf("[ depth    ] aperture %.1f: frame SSIM %.4f focal plane, %.4f depth layers; "
                "object %.4f / %.4f; preview lod 2: %.4f / %.4f; layers %.2f s, %.2f MB\n",
                o.apertures[a], p.ssim[a], p.depth_ssim[a], p.object_ssim[a],
                p.depth_object_ssim[a], p.preview_ssim, p.preview_object_ssim, p.depth_seconds,
                p.depth_bytes / 1e6);
    // Measured at 256 cameras, 320 x 320: 0.64 -> 0.91 (a = 0), 0.68 -> 0.96 (a = 1.5).
    EXPECT_GT(p.depth_ssim[a], p.ssim[a] + 0.1) << "aperture " << o.apertures[a];
    EXPECT_GT(p.depth_object_ssim[a], p.object_ssim[a] + 0.1) << "aperture " << o.apertures[a];
  }
  EXPECT_GT(p.depth_bytes, 0u);
}

// Depth slabs (a two-layer multi-plane image) on a thick translucent stack: each slab
// registered at its own depth beats one depth for the whole ray (docs/lightfield.md,
// "Depth slabs"), for more stored pages.
TEST(LightFieldCurve, TwoDepthSlabsRegisterAThickStackBetterThanOneDepth) {
  auto scene = thick_sample_scene(192, 32);
  CurveOptions o = depth_curve(128);
  o.slabs = 2;
  const std::vector<CurvePoint> pts = ssim_curve(scene, o);
  ASSERT_EQ(pts.size(), 1u);
  const CurvePoint& p = pts[0];
  ASSERT_EQ(p.slab_ssim.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a) {
    keep(p.slab_frames[a], "slabs_a" + std::to_string(a));
    std::printf("[ slabs    ] aperture %.1f: frame SSIM %.4f one depth, %.4f two slabs; object "
                "%.4f / %.4f; preview %.4f / %.4f; stored pages %" PRIu64 " / %" PRIu64 "\n",
                o.apertures[a], p.depth_ssim[a], p.slab_ssim[a], p.depth_object_ssim[a],
                p.slab_object_ssim[a], p.preview_ssim, p.preview_object_ssim, p.stored_pages,
                p.slab_stored_pages);
  }
  // Measured here: a = 0 0.9667 -> 0.9680 (object 0.9117 -> 0.9151), a = 1.5 0.9680 ->
  // 0.9757 (0.9153 -> 0.9356); on 512 x 512 x 64 at 256 cameras 0.904 -> 0.943 (a = 1.5).
  // The gain is where several cameras are blended; the nearest camera alone gains little.
  EXPECT_GT(p.slab_ssim[1], p.depth_ssim[1] + 0.004);
  EXPECT_GT(p.slab_object_ssim[1], p.depth_object_ssim[1] + 0.01);
  EXPECT_GT(p.slab_ssim[0], p.depth_ssim[0]);
  EXPECT_GT(p.slab_object_ssim[0], p.depth_object_ssim[0]);
  EXPECT_GT(p.slab_stored_pages, p.stored_pages);
  EXPECT_LE(p.slab_stored_pages, 2 * p.stored_pages);
}

// A fit of three views at 160 x 160 (seconds on Mesa).
FitOptions small_fit(double target, std::uint32_t first, std::uint32_t max) {
  FitOptions o;
  o.target_ssim = target;
  o.first_cameras = first;
  o.max_cameras = max;
  o.views = 3;
  o.spec.viewport_width = o.spec.viewport_height = 160;
  o.spec.default_view.distance = 3.0;
  return o;
}

// The fitted light field doubles its cameras until the views between them reach the
// target, and stops there (measured: golgi 64 -> 0.990, 128 -> 0.995, 256 -> 0.998).
TEST(LightFieldFit, StopsAtTheFirstCameraCountReachingTheTarget) {
  if (!std::filesystem::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  auto scene = std::make_shared<VolumeScene>(io::read_stack(kGolgi));
  FitOptions o = small_fit(0.993, 32, 512);
  RenderedLightField chosen;
  const std::vector<FitStep> steps = fit_light_field(scene, o, {}, &chosen);
  ASSERT_GE(steps.size(), 2u);
  for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
    // Every doubling is within 0.02 of the target here: none skipped (a narrower skip
    // margin skipped 128 cameras, which reach it, and chose 256).
    EXPECT_FALSE(steps[i].skipped) << steps[i].cameras;
    EXPECT_FALSE(steps[i].reached);
    EXPECT_FALSE(steps[i].chosen);
    EXPECT_LT(steps[i].mean_ssim, o.target_ssim);
    EXPECT_EQ(steps[i + 1].cameras, 2 * steps[i].cameras);
    EXPECT_EQ(steps[i].slabs, 1u);
  }
  EXPECT_TRUE(steps.back().reached);
  EXPECT_TRUE(steps.back().chosen);
  EXPECT_GE(steps.back().mean_ssim, o.target_ssim);
  EXPECT_LT(steps.back().cameras, o.max_cameras);
  EXPECT_EQ(chosen.lf.camera_count(), steps.back().cameras);
  EXPECT_TRUE(chosen.lf.has_depth());

  // Fitting the slabs too on this thin stack: slabs are tried once, gain nothing, and the
  // fit goes on with cameras alone to the same count.
  o.max_slabs = 8;
  const std::vector<FitStep> with_slabs = fit_light_field(scene, o);
  std::size_t slab_steps = 0;
  for (const FitStep& s : with_slabs) {
    std::printf("[ fit      ] golgi %u cameras, %u slabs: %.4f\n", s.cameras, s.slabs,
                s.mean_ssim);
    slab_steps += s.slabs > 1;
  }
  EXPECT_EQ(slab_steps, 1u);
  EXPECT_EQ(chosen_step(with_slabs).cameras, steps.back().cameras);
  EXPECT_EQ(chosen_step(with_slabs).slabs, 1u);
  EXPECT_EQ(with_slabs.size(), steps.size() + 1);

  // A target it cannot reach: every count up to the cap tried, the best of them chosen.
  o.target_ssim = 0.99999;
  o.max_slabs = 0;
  o.first_cameras = 32;
  o.max_cameras = 64;
  const std::vector<FitStep> capped = fit_light_field(scene, o);
  ASSERT_EQ(capped.size(), 2u);
  EXPECT_FALSE(capped[0].reached);
  EXPECT_FALSE(capped[1].reached);
  const FitStep& best = chosen_step(capped);
  EXPECT_EQ(best.mean_ssim, std::max(capped[0].mean_ssim, capped[1].mean_ssim));
  EXPECT_EQ(capped[0].chosen + capped[1].chosen, 1);
}

// On a thick translucent stack the fit doubles the slabs as well as the cameras and
// chooses a light field with slabs, the smallest predicted first (measured here, 160 x
// 160, three views, aperture 1.5: 32 cameras 0.9107, 32 x 2 slabs 0.9274, 64 0.9424,
// 32 x 4 0.9405, 64 x 2 0.9582).
TEST(LightFieldFit, FitsTheSlabCountOfAThickStack) {
  auto scene = thick_sample_scene(192, 32);
  FitOptions o = small_fit(0.95, 32, 64);
  o.max_slabs = 8;
  RenderedLightField chosen;
  const std::vector<FitStep> steps = fit_light_field(scene, o, {}, &chosen);
  for (const FitStep& s : steps)
    std::printf("[ fit      ] thick %u cameras, %u slabs: %.4f, %.2f MB\n", s.cameras, s.slabs,
                s.mean_ssim, s.stored_bytes / 1e6);
  const FitStep& c = chosen_step(steps);
  ASSERT_TRUE(c.reached);
  EXPECT_TRUE(steps.back().chosen);
  EXPECT_GE(c.mean_ssim, o.target_ssim);
  EXPECT_GT(c.slabs, 1u);
  EXPECT_EQ(chosen.lf.slab_count(), c.slabs);
  EXPECT_EQ(chosen.lf.camera_count(), c.cameras);
  EXPECT_TRUE(chosen.lf.has_depth());
  // One depth at the largest camera count allowed was tried and is not enough.
  bool one_depth_at_cap = false;
  for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
    EXPECT_LT(steps[i].mean_ssim, o.target_ssim);
    one_depth_at_cap |= steps[i].cameras == o.max_cameras && steps[i].slabs == 1;
  }
  EXPECT_TRUE(one_depth_at_cap);
}

// A camera doubling predicted to stay short of the target is not built: the error 1 - SSIM
// falls by a similar ratio at every doubling, so after two built steps the next ones are
// predicted. When the caps come first, the skipped step predicted best (the largest) is
// built at the end, so that the choice is what building them all would have chosen.
TEST(LightFieldFit, SkipsCameraDoublingsPredictedShortOfTheTarget) {
  auto scene = thick_sample_scene(192, 32);
  FitOptions o = small_fit(0.995, 32, 256);
  const std::vector<FitStep> steps = fit_light_field(scene, o);
  std::vector<std::uint32_t> built, skipped;  // in the order tried
  for (const FitStep& s : steps) {
    std::printf("[ fit      ] thick %u cameras: %s %.4f\n", s.cameras,
                s.skipped ? "skipped, predicted" : "built", s.skipped ? s.predicted_ssim : s.mean_ssim);
    (s.skipped ? skipped : built).push_back(s.cameras);
    if (s.skipped) {
      EXPECT_LT(s.predicted_ssim, o.target_ssim - 0.02);
      EXPECT_EQ(s.build_seconds, 0.0);
      EXPECT_EQ(s.stored_pages, 0u);
      EXPECT_FALSE(s.chosen);
    }
  }
  // Measured: 32 cameras 0.9068, 64 0.9415; predicted 128 0.9633 (skipped), 256 0.9770
  // (within 0.02 of the target: built, 0.9819).
  EXPECT_EQ(built, (std::vector<std::uint32_t>{32, 64, 256}));
  EXPECT_EQ(skipped, (std::vector<std::uint32_t>{128}));
  const FitStep& c = chosen_step(steps);
  EXPECT_FALSE(c.reached);
  EXPECT_EQ(c.cameras, 256u);
  EXPECT_GT(c.predicted_ssim, 0.0);
  EXPECT_NEAR(c.predicted_ssim, c.mean_ssim, 0.02);  // the prediction was close

  // A cap the skipping reaches first: the best skipped is built at the end.
  o.max_cameras = 128;
  const std::vector<FitStep> capped = fit_light_field(scene, o);
  ASSERT_EQ(capped.size(), 4u);  // 32, 64, 128 skipped, 128 built after all
  EXPECT_TRUE(capped[2].skipped);
  EXPECT_FALSE(capped[3].skipped);
  EXPECT_EQ(capped[3].cameras, 128u);
  EXPECT_TRUE(capped[3].chosen);
}

}  // namespace
}  // namespace lfc::scene
