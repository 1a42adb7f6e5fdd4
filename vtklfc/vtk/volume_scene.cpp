#include "vtklfc/vtk/volume_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <vtkColorTransferFunction.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkImageShrink3D.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkType.h>

#include "vtklfc/core/error.h"

namespace lfc::scene {

namespace {

int vtk_type_of(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8:
      return VTK_UNSIGNED_CHAR;
    case VoxelType::Int8:
      return VTK_SIGNED_CHAR;
    case VoxelType::UInt16:
      return VTK_UNSIGNED_SHORT;
    case VoxelType::Int16:
      return VTK_SHORT;
    case VoxelType::UInt32:
      return VTK_UNSIGNED_INT;
    case VoxelType::Int32:
      return VTK_INT;
    case VoxelType::Float32:
      return VTK_FLOAT;
  }
  throw Error("volume has an unknown voxel type");
}

/// An image of `grid`'s shape and spacing, origin 0, over `array` (its voxels).
vtkSmartPointer<vtkImageData> image_over(const VolumeGrid& g, vtkDataArray* array) {
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(int(g.nx), int(g.ny), int(g.nz));
  image->SetSpacing(g.spacing.x, g.spacing.y, g.spacing.z);
  image->SetOrigin(0.0, 0.0, 0.0);
  image->GetPointData()->SetScalars(array);
  return image;
}

/// Observer whose only job is to own a reference to the volume: it lives in the
/// array's observer list and is released when the array is destroyed, after the array
/// has stopped using the (borrowed, save = 1) buffer.
class VolumeKeepAlive : public vtkCommand {
 public:
  static VolumeKeepAlive* New() { return new VolumeKeepAlive; }
  void Execute(vtkObject*, unsigned long, void*) override {}
  VolumePtr volume;
};

}  // namespace

vtkSmartPointer<vtkImageData> wrap_volume(const VolumePtr& volume) {
  LFC_CHECK_MSG(volume != nullptr, "wrap_volume: no volume");
  const VolumeGrid& g = volume->grid();
  LFC_CHECK_MSG(g.spacing.x > 0 && g.spacing.y > 0 && g.spacing.z > 0,
                "voxel spacing must be positive, got " << g.spacing.x << " x " << g.spacing.y
                                                       << " x " << g.spacing.z);
  LFC_CHECK_MSG(g.nx <= VTK_INT_MAX && g.ny <= VTK_INT_MAX && g.nz <= VTK_INT_MAX,
                "volume dimension too large for VTK");

  vtkSmartPointer<vtkDataArray> array = vtkSmartPointer<vtkDataArray>::Take(
      vtkDataArray::CreateDataArray(vtk_type_of(volume->type())));
  array->SetNumberOfComponents(1);
  array->SetName("voxels");
  // save = 1: VTK never frees or reallocates the buffer; the volume owns it.
  array->SetVoidArray(volume->data(), vtkIdType(g.voxel_count()), 1);
  vtkNew<VolumeKeepAlive> keep;
  keep->volume = volume;
  array->AddObserver(vtkCommand::DeleteEvent, keep);

  return image_over(g, array);
}

glm::ivec3 downsample_factors(const VolumeGrid& grid, int factor) {
  LFC_CHECK_MSG(factor >= 1, "downsample factor " << factor);
  const double finest = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  const double target = finest * double(factor);
  const double spacing[3] = {grid.spacing.x, grid.spacing.y, grid.spacing.z};
  const std::int64_t n[3] = {grid.nx, grid.ny, grid.nz};
  glm::ivec3 f(1);
  for (int a = 0; a < 3; ++a) {
    int fa = int(std::floor(target / spacing[a] + 1e-6));
    fa = std::clamp(fa, 1, factor);
    while (fa > 1 && n[a] / fa < 2) --fa;
    f[a] = fa;
  }
  return f;
}

const char* to_string(BlendMode mode) {
  return mode == BlendMode::MaximumIntensity ? "mip" : "composite";
}

BlendMode parse_blend_mode(const std::string& name) {
  if (name == "composite") return BlendMode::Composite;
  if (name == "mip" || name == "max" || name == "maximum") return BlendMode::MaximumIntensity;
  throw Error("unknown blend mode '" + name + "' (valid: composite, mip)");
}

VolumeScene::VolumeScene(VolumePtr volume)
    : VolumeScene(volume, volume ? default_transfer_function(*volume) : TransferFunction{}) {}

VolumeScene::VolumeScene(VolumePtr volume, const TransferFunction& tf)
    : VolumeScene(std::vector<VolumePtr>{std::move(volume)}, std::vector<TransferFunction>{tf}) {}

namespace {

// The channels' voxels interleaved (voxel i's components together), as VTK's multi-
// component arrays hold them.
vtkSmartPointer<vtkImageData> interleave(const std::vector<VolumePtr>& channels) {
  const VolumeGrid& g = channels[0]->grid();
  const VoxelType type = channels[0]->type();
  const std::size_t b = voxel_bytes(type);
  const std::size_t n = std::size_t(g.voxel_count()), c = channels.size();
  vtkSmartPointer<vtkDataArray> array =
      vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(vtk_type_of(type)));
  array->SetNumberOfComponents(int(c));
  array->SetNumberOfTuples(vtkIdType(n));
  array->SetName("voxels");
  auto* dst = static_cast<unsigned char*>(array->GetVoidPointer(0));
  for (std::size_t k = 0; k < c; ++k) {
    const auto* src = static_cast<const unsigned char*>(channels[k]->data());
    for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + (i * c + k) * b, src + i * b, b);
  }
  return image_over(g, array);
}

}  // namespace

VolumeScene::VolumeScene(const std::vector<VolumePtr>& channels,
                         const std::vector<TransferFunction>& tfs)
    : property_(vtkSmartPointer<vtkVolumeProperty>::New()) {
  LFC_CHECK_MSG(!channels.empty() && channels[0] != nullptr, "VolumeScene: no volume");
  LFC_CHECK_MSG(channels.size() <= std::size_t(kMaxChannels),
                "VolumeScene: " << channels.size() << " channels, at most " << kMaxChannels);
  LFC_CHECK_MSG(tfs.size() == channels.size(),
                "VolumeScene: " << tfs.size() << " transfer functions for " << channels.size()
                                << " channels");
  volume_ = channels[0];
  const VolumeGrid& g = volume_->grid();
  for (const VolumePtr& v : channels) {
    LFC_CHECK_MSG(v != nullptr, "VolumeScene: no volume");
    LFC_CHECK_MSG(v->grid().nx == g.nx && v->grid().ny == g.ny && v->grid().nz == g.nz &&
                      v->type() == volume_->type(),
                  "VolumeScene: channels of different shapes or voxel types");
  }
  image_ = channels.size() == 1 ? wrap_volume(volume_) : interleave(channels);
  property_->SetInterpolationTypeToLinear();
  property_->ShadeOff();
  property_->IndependentComponentsOn();
  tfs_.resize(channels.size());
  for (std::size_t k = 0; k < channels.size(); ++k) set_transfer_function(int(k), tfs[k]);
}

void VolumeScene::set_transfer_function(int channel, const TransferFunction& tf) {
  LFC_CHECK_MSG(channel >= 0 && channel < channel_count(),
                "transfer function of channel " << channel << " of " << channel_count());
  LFC_CHECK_MSG(tf.window.hi > tf.window.lo,
                "transfer function window [" << tf.window.lo << ", " << tf.window.hi << "]");
  LFC_CHECK_MSG(tf.opacity_start >= 0.0 && tf.opacity_start < 1.0 && tf.opacity_max >= 0.0 &&
                    tf.opacity_gamma > 0.0,
                "transfer function opacity parameters");
  tfs_[std::size_t(channel)] = tf;
  const double lo = tf.window.lo, span = tf.window.hi - tf.window.lo;
  const bool invert = tf.preset == Preset::Em;
  // Window position t -> voxel value; the Em preset reads the window backwards.
  auto value_at = [&](double t) { return invert ? lo + (1.0 - t) * span : lo + t * span; };

  auto color = vtkSmartPointer<vtkColorTransferFunction>::New();
  for (const ColorPoint& p : preset_colors(tf.preset))
    color->AddRGBPoint(value_at(p.t), p.r, p.g, p.b);
  color->ClampingOn();

  // The opacity curve is sampled densely enough that its gamma shape survives VTK's
  // piecewise-linear interpolation.
  auto opacity = vtkSmartPointer<vtkPiecewiseFunction>::New();
  constexpr int kSamples = 33;
  for (int i = 0; i < kSamples; ++i) {
    const double t = double(i) / double(kSamples - 1);
    opacity->AddPoint(value_at(t), tf.opacity_at(t));
  }
  opacity->ClampingOn();

  property_->SetColor(channel, color);
  property_->SetScalarOpacity(channel, opacity);
  double unit = tf.opacity_unit_distance;
  if (!(unit > 0.0)) unit = std::max(2.0 * bounds().radius() / 100.0, 1e-12);
  property_->SetScalarOpacityUnitDistance(channel, unit);
}

vtkImageData* VolumeScene::downsampled(int factor) {
  LFC_CHECK_MSG(factor >= 1, "downsample factor " << factor);
  const glm::ivec3 f = downsample_factors(volume_->grid(), factor);
  if (f == glm::ivec3(1)) return image_;
  const int key = (f.x << 16) | (f.y << 8) | f.z;
  auto it = downsampled_.find(key);
  if (it != downsampled_.end()) return it->second;
  vtkNew<vtkImageShrink3D> shrink;
  shrink->SetInputData(image_);
  shrink->SetShrinkFactors(f.x, f.y, f.z);
  shrink->AveragingOn();
  shrink->Update();
  vtkSmartPointer<vtkImageData> out = shrink->GetOutput();  // keeps it past the filter
  downsampled_[key] = out;
  return out;
}

}  // namespace lfc::scene

namespace lfc::scene {

bool VolumeScene::depth_supported(std::string* why) const {
  std::string reason;
  if (channel_count() != 1)
    reason = "depth layers need a single-channel scene (this one shows " +
             std::to_string(channel_count()) + " channels)";
  else if (blend_ != BlendMode::Composite)
    reason = "depth layers need composite blending (maximum-intensity projection has no depth "
             "of accumulation)";
  if (why) *why = reason;
  return reason.empty();
}

Box VolumeScene::content_bounds() const {
  if (!depth_supported()) return bounds();
  return opaque_bounds(*volume_, opacity_table());
}

OpacityTable VolumeScene::opacity_table() const {
  const TransferFunction& tf = tfs_[0];
  vtkPiecewiseFunction* f = property_->GetScalarOpacity(0);
  OpacityTable t;
  t.lo = tf.window.lo;
  t.hi = tf.window.hi;
  constexpr int kEntries = 257;
  t.alpha.resize(kEntries);
  for (int i = 0; i < kEntries; ++i)
    t.alpha[std::size_t(i)] = float(f->GetValue(t.lo + (t.hi - t.lo) * i / double(kEntries - 1)));
  t.unit_distance = property_->GetScalarOpacityUnitDistance(0);
  return t;
}

}  // namespace lfc::scene
