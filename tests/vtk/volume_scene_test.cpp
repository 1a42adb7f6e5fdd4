// The volume as VTK sees it: wrapped without a copy, kept alive by VTK, every voxel type,
// the property built from the transfer function, and the cached downsampled copies.
#include "vtklfc/vtk/volume_scene.h"

#include <cstdint>
#include <cstring>

#include <gtest/gtest.h>
#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkDataArray.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>

#include "tests/support/synthetic_volumes.h"
#include "vtklfc/core/error.h"

namespace lfc::scene {
namespace {

using lfc::testing::make_volume;

TEST(VolumeScene, WrapsTheVoxelsWithoutACopy) {
  VolumePtr v = make_volume(7, 5, 3, {0.5, 0.25, 2.0},
                            [](int x, int y, int z) { return 100 * z + 10 * y + x; });
  auto image = wrap_volume(v);
  int dims[3];
  image->GetDimensions(dims);
  EXPECT_EQ(dims[0], 7);
  EXPECT_EQ(dims[1], 5);
  EXPECT_EQ(dims[2], 3);
  double spacing[3];
  image->GetSpacing(spacing);
  EXPECT_DOUBLE_EQ(spacing[0], 0.5);
  EXPECT_DOUBLE_EQ(spacing[1], 0.25);
  EXPECT_DOUBLE_EQ(spacing[2], 2.0);
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  ASSERT_NE(scalars, nullptr);
  EXPECT_EQ(scalars->GetVoidPointer(0), v->data()) << "the voxels were copied";
  EXPECT_EQ(scalars->GetDataType(), VTK_UNSIGNED_SHORT);
  EXPECT_DOUBLE_EQ(image->GetScalarComponentAsDouble(6, 4, 2, 0), 246.0);
  // World bounds agree with lfc's (voxel centres from the origin).
  double b[6];
  image->GetBounds(b);
  const Box box = v->grid().bounds();
  EXPECT_DOUBLE_EQ(b[1], box.hi.x);
  EXPECT_DOUBLE_EQ(b[3], box.hi.y);
  EXPECT_DOUBLE_EQ(b[5], box.hi.z);
}

TEST(VolumeScene, VtkKeepsTheVolumeAlive) {
  VolumePtr v = make_volume(4, 4, 4, {1, 1, 1}, [](int x, int, int) { return x; });
  std::weak_ptr<Volume> weak = v;
  vtkSmartPointer<vtkImageData> image = wrap_volume(v);
  v.reset();
  ASSERT_FALSE(weak.expired()) << "VTK still reads the voxels";
  EXPECT_DOUBLE_EQ(image->GetScalarComponentAsDouble(3, 0, 0, 0), 3.0);
  // Another holder of the array (as a mapper or filter would be) keeps it alive too.
  vtkSmartPointer<vtkDataArray> array = image->GetPointData()->GetScalars();
  image = nullptr;
  EXPECT_FALSE(weak.expired());
  array = nullptr;
  EXPECT_TRUE(weak.expired()) << "the volume is released with the last VTK reference";
}

TEST(VolumeScene, WrapsEveryVoxelType) {
  const std::pair<VoxelType, int> types[] = {
      {VoxelType::UInt8, VTK_UNSIGNED_CHAR},   {VoxelType::Int8, VTK_SIGNED_CHAR},
      {VoxelType::UInt16, VTK_UNSIGNED_SHORT}, {VoxelType::Int16, VTK_SHORT},
      {VoxelType::UInt32, VTK_UNSIGNED_INT},   {VoxelType::Int32, VTK_INT},
      {VoxelType::Float32, VTK_FLOAT}};
  for (auto [type, vtk_type] : types) {
    VolumeGrid g;
    g.nx = 3;
    g.ny = 2;
    g.nz = 2;
    auto v = std::make_shared<Volume>(g, type);
    std::memset(v->data(), 0, v->bytes());
    static_cast<std::uint8_t*>(v->data())[0] = 7;  // low byte of voxel 0: 7 in every type
    if (type == VoxelType::Float32) *static_cast<float*>(v->data()) = 7.0f;
    auto image = wrap_volume(v);
    EXPECT_EQ(image->GetPointData()->GetScalars()->GetDataType(), vtk_type) << to_string(type);
    EXPECT_DOUBLE_EQ(image->GetScalarComponentAsDouble(0, 0, 0, 0), 7.0) << to_string(type);
  }
}

TEST(VolumeScene, RejectsBadSpacing) {
  VolumePtr v = make_volume(2, 2, 2, {1, 0, 1}, [](int, int, int) { return 0; });
  EXPECT_THROW(wrap_volume(v), Error);
  EXPECT_THROW(wrap_volume(nullptr), Error);
}

TEST(VolumeScene, PropertyFollowsTheTransferFunction) {
  VolumeScene scene(make_volume(8, 8, 8, {1, 1, 1}, [](int x, int, int) { return 100 * x; }));
  TransferFunction tf = scene.transfer_function();
  tf.preset = Preset::Grey;
  tf.window = {100.0, 600.0};
  scene.set_transfer_function(tf);
  vtkVolumeProperty* p = scene.property();
  EXPECT_EQ(p->GetInterpolationType(), VTK_LINEAR_INTERPOLATION);
  EXPECT_FALSE(p->GetShade());
  vtkPiecewiseFunction* opacity = p->GetScalarOpacity();
  EXPECT_DOUBLE_EQ(opacity->GetValue(50.0), 0.0);   // below the window: transparent
  EXPECT_DOUBLE_EQ(opacity->GetValue(100.0), 0.0);  // window bottom
  EXPECT_NEAR(opacity->GetValue(600.0), tf.opacity_max, 1e-9);
  EXPECT_NEAR(opacity->GetValue(5000.0), tf.opacity_max, 1e-9);  // clamped above
  EXPECT_NEAR(opacity->GetValue(350.0), tf.opacity_at(0.5), 0.01);
  double rgb[3];
  p->GetRGBTransferFunction()->GetColor(600.0, rgb);
  EXPECT_NEAR(rgb[0], 1.0, 1e-9);
  p->GetRGBTransferFunction()->GetColor(100.0, rgb);
  EXPECT_NEAR(rgb[1], 0.0, 1e-9);
  // Em reads the window backwards: dark voxels are bright and opaque.
  tf.preset = Preset::Em;
  scene.set_transfer_function(tf);
  EXPECT_NEAR(p->GetScalarOpacity()->GetValue(100.0), tf.opacity_max, 1e-9);
  EXPECT_DOUBLE_EQ(p->GetScalarOpacity()->GetValue(600.0), 0.0);
  // Default opacity unit: 1/100 of the bounding diameter.
  EXPECT_NEAR(p->GetScalarOpacityUnitDistance(), 2.0 * scene.bounds().radius() / 100.0, 1e-9);
  tf.window = {5.0, 5.0};
  EXPECT_THROW(scene.set_transfer_function(tf), Error);
}

TEST(VolumeScene, DownsamplingKeepsAThinAxis) {
  VolumeGrid golgi;  // the shape and spacing of the golgi test stack
  golgi.nx = 147;
  golgi.ny = 137;
  golgi.nz = 25;
  golgi.spacing = {0.3514, 0.3514, 0.3876};
  EXPECT_EQ(downsample_factors(golgi, 2), glm::ivec3(2, 2, 1));
  EXPECT_EQ(downsample_factors(golgi, 4), glm::ivec3(4, 4, 3));
  VolumeGrid iso;
  iso.nx = iso.ny = iso.nz = 64;
  EXPECT_EQ(downsample_factors(iso, 2), glm::ivec3(2));
  EXPECT_EQ(downsample_factors(iso, 1), glm::ivec3(1));
  VolumeGrid tiny;
  tiny.nx = 64;
  tiny.ny = 64;
  tiny.nz = 3;
  EXPECT_EQ(downsample_factors(tiny, 4), glm::ivec3(4, 4, 1)) << "keep at least 2 slices";
  EXPECT_THROW(downsample_factors(iso, 0), Error);
}

TEST(VolumeScene, DownsampledCopyIsAveragedAndCached) {
  VolumeScene scene(make_volume(16, 16, 16, {1, 1, 1}, [](int x, int, int) { return x; }));
  EXPECT_EQ(scene.downsampled(1), scene.image_data());
  vtkImageData* half = scene.downsampled(2);
  ASSERT_NE(half, nullptr);
  EXPECT_EQ(scene.downsampled(2), half) << "made once, then cached";
  int dims[3];
  half->GetDimensions(dims);
  EXPECT_EQ(dims[0], 8);
  double spacing[3];
  half->GetSpacing(spacing);
  EXPECT_DOUBLE_EQ(spacing[0], 2.0);
  // Voxel 0 of the copy averages x = 0 and 1.
  EXPECT_NEAR(half->GetScalarComponentAsDouble(0, 0, 0, 0), 0.5, 0.51);
  EXPECT_NEAR(half->GetScalarComponentAsDouble(7, 0, 0, 0), 14.5, 0.51);
}

}  // namespace
}  // namespace lfc::scene

namespace lfc::scene {
namespace {

TEST(VolumeScene, ChannelsAreInterleavedWithATransferFunctionEach) {
  using lfc::testing::make_volume;
  VolumePtr a = make_volume(4, 3, 2, {1, 1, 1}, [](int x, int, int) { return x; });
  VolumePtr b = make_volume(4, 3, 2, {1, 1, 1}, [](int, int y, int) { return 10 * y; });
  TransferFunction ta = default_transfer_function(*a, Preset::Red);
  TransferFunction tb = default_transfer_function(*b, Preset::Cyan);
  ta.window = {0.0, 3.0};
  tb.window = {0.0, 20.0};
  VolumeScene scene({a, b}, {ta, tb});
  ASSERT_EQ(scene.channel_count(), 2);
  vtkImageData* img = scene.image_data();
  ASSERT_EQ(img->GetNumberOfScalarComponents(), 2);
  vtkDataArray* s = img->GetPointData()->GetScalars();
  // Voxel (x, y, z) = x + 4 y + 12 z: component 0 is x, component 1 is 10 y.
  EXPECT_EQ(s->GetComponent(3 + 4 * 2, 0), 3.0);
  EXPECT_EQ(s->GetComponent(3 + 4 * 2, 1), 20.0);
  EXPECT_EQ(scene.transfer_function(1).preset, Preset::Cyan);
  // Each channel's colour follows its own preset at the top of its window.
  double rgb[3];
  scene.property()->GetRGBTransferFunction(0)->GetColor(3.0, rgb);
  EXPECT_GT(rgb[0], 0.9);
  EXPECT_LT(rgb[1], 0.1);
  scene.property()->GetRGBTransferFunction(1)->GetColor(20.0, rgb);
  EXPECT_LT(rgb[0], 0.1);
  EXPECT_GT(rgb[2], 0.9);
  // Changing one channel leaves the other.
  tb.preset = Preset::Magenta;
  scene.set_transfer_function(1, tb);
  EXPECT_EQ(scene.transfer_function(0).preset, Preset::Red);
  scene.property()->GetRGBTransferFunction(1)->GetColor(20.0, rgb);
  EXPECT_GT(rgb[0], 0.9);
  EXPECT_THROW(scene.set_transfer_function(2, ta), lfc::Error);
  // The preview copy keeps the components.
  EXPECT_EQ(scene.downsampled(2)->GetNumberOfScalarComponents(), 2);
}

TEST(VolumeScene, RefusesChannelsThatDoNotFit) {
  using lfc::testing::make_volume;
  VolumePtr a = make_volume(4, 4, 4, {1, 1, 1}, [](int, int, int) { return 1; });
  VolumePtr b = make_volume(4, 4, 5, {1, 1, 1}, [](int, int, int) { return 1; });
  const TransferFunction t = default_transfer_function(*a);
  EXPECT_THROW(VolumeScene({a, b}, {t, t}), lfc::Error);
  EXPECT_THROW(VolumeScene({a, a}, {t}), lfc::Error);
  EXPECT_THROW(VolumeScene({a, a, a, a, a}, {t, t, t, t, t}), lfc::Error);
  EXPECT_THROW(VolumeScene(std::vector<VolumePtr>{}, std::vector<TransferFunction>{}), lfc::Error);
}

}  // namespace
}  // namespace lfc::scene
