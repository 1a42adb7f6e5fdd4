// The volume as VTK sees it: a vtkImageData that wraps the lfc::Volume's voxels without
// copying them (a multi-GB stack must not exist twice), its world placement and spacing,
// the volume property built from a TransferFunction (composite ray casting, linear
// interpolation, no shading) and the downsampled copies the fast preview reads, made once
// and cached. One scene can feed several renderers.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <vtkImageData.h>
#include <vtkSmartPointer.h>
#include <vtkVolumeProperty.h>

#include "vtklfc/core/lightfield/depth_render.h"
#include "vtklfc/core/volume.h"
#include "vtklfc/vtk/transfer_function.h"

namespace lfc::scene {

/// A vtkImageData over the voxels of `volume` (no copy): origin 0, the volume's spacing,
/// one scalar component of the matching VTK type. The array holds a reference to the
/// volume, so the voxels stay alive for as long as VTK uses them, even after the caller
/// drops its VolumePtr. VTK must not write to the array.
vtkSmartPointer<vtkImageData> wrap_volume(const VolumePtr& volume);

/// Per-axis shrink factors for a downsample `factor`: each axis is shrunk towards
/// `factor x` the finest spacing but never coarser, and keeps at least 2 samples.
glm::ivec3 downsample_factors(const VolumeGrid& grid, int factor);

/// How samples along a ray combine: front-to-back compositing (the default) or the
/// maximum-intensity projection microscopists use for sparse fluorescence.
enum class BlendMode { Composite, MaximumIntensity };
/// "composite", "mip".
const char* to_string(BlendMode mode);
/// Parses to_string's names ("max" and "maximum" are accepted for mip); throws lfc::Error.
BlendMode parse_blend_mode(const std::string& name);

class VolumeScene {
 public:
  /// Wraps `volume` with `tf` (default: default_transfer_function(*volume)).
  explicit VolumeScene(VolumePtr volume);
  VolumeScene(VolumePtr volume, const TransferFunction& tf);
  /// Channels shown together (Fiji's composite): 1 to 4 volumes of one grid and voxel type,
  /// each with its transfer function (VTK's independent components, blended per sample).
  /// More than one channel is interleaved into one copy (VTK needs the components
  /// together); the first channel stays as volume() for its grid and statistics.
  VolumeScene(const std::vector<VolumePtr>& channels, const std::vector<TransferFunction>& tfs);

  /// Largest number of channels a scene shows together (VTK's independent components).
  static constexpr int kMaxChannels = 4;
  int channel_count() const { return int(tfs_.size()); }

  const Volume& volume() const { return *volume_; }
  const VolumePtr& volume_ptr() const { return volume_; }
  /// World box of the voxel centres (as lfc::VolumeGrid::bounds and VTK place them).
  Box bounds() const { return volume_->grid().bounds(); }

  /// The full-resolution image data (wraps the volume's voxels).
  vtkImageData* image_data() const { return image_; }
  /// The volume shrunk by `factor` (see downsample_factors), averaged; `factor` 1 is
  /// image_data(). Built on first use and cached.
  vtkImageData* downsampled(int factor);

  /// The first channel's transfer function.
  const TransferFunction& transfer_function() const { return tfs_[0]; }
  const TransferFunction& transfer_function(int channel) const { return tfs_.at(std::size_t(channel)); }
  /// Rebuilds the colour and opacity functions (of the first channel, or of `channel`);
  /// renderers pick the change up next frame.
  void set_transfer_function(const TransferFunction& tf) { set_transfer_function(0, tf); }
  void set_transfer_function(int channel, const TransferFunction& tf);
  /// Shared by every renderer of this scene.
  vtkVolumeProperty* property() const { return property_; }

  /// Whether depth layers can be rendered for this scene (depth_render.h): one channel,
  /// composite blending; otherwise why not.
  bool depth_supported(std::string* why = nullptr) const;
  /// The first channel's opacity as the host depth renderer reads it: VTK's piecewise
  /// function of the property (33 points over the window, clamped) on a 257-entry table,
  /// with the property's unit distance.
  OpacityTable opacity_table() const;
  /// The part of the volume that can show anything under the current transfer function
  /// (lfc::opaque_bounds of the opacity table; a scan of the voxels): the window a light
  /// field's images need (LightFieldSpec::content). The whole box where depth layers are
  /// not supported (several channels, maximum intensity).
  Box content_bounds() const;

  BlendMode blend_mode() const { return blend_; }
  /// Renderers of this scene use the new mode from their next render.
  void set_blend_mode(BlendMode mode) { blend_ = mode; }

 private:
  VolumePtr volume_;
  vtkSmartPointer<vtkImageData> image_;
  std::map<int, vtkSmartPointer<vtkImageData>> downsampled_;
  std::vector<TransferFunction> tfs_;  // one per channel
  vtkSmartPointer<vtkVolumeProperty> property_;
  BlendMode blend_ = BlendMode::Composite;
};

}  // namespace lfc::scene
