// Rendering the depth layers (depth_field.h): one ray per depth texel of each camera,
// marched through the volume with the scene's opacity (front-to-back compositing, the
// sample weights VTK's ray caster gives the colour), reduced to one depth per texel
// (DepthEstimate). Pure C++ on the host volume: the depth does not depend on the volume
// renderer, its mapper or the GPU, and a texel costs a fraction of a colour texel (it is
// rendered at 1/factor^2 of the texels, with early ray termination and empty-space
// skipping over 8^3 bricks).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "vtklfc/core/lightfield/depth_field.h"
#include "vtklfc/core/lightfield/depth_slab.h"
#include "vtklfc/core/volume.h"

namespace lfc {

class LightField;

/// Opacity per `unit_distance` of world length as a function of the voxel value: samples
/// at lo + i (hi - lo) / (n - 1), linear between them, clamped beyond.
struct OpacityTable {
  std::vector<float> alpha;
  double lo = 0.0, hi = 1.0;
  double unit_distance = 1.0;
};

struct DepthRenderOptions {
  std::uint32_t factor = 4;  ///< full-resolution texels per depth texel, per axis
  DepthEstimate estimate = DepthEstimate::HalfOpacity;
  /// Also the quartile planes (DepthField::kPlanesWithQuartiles): the depths where a
  /// quarter and three quarters of each ray's opacity have accumulated.
  bool quartiles = false;
  std::uint32_t planes() const { return quartiles ? DepthField::kPlanesWithQuartiles : 1u; }
  /// The part of each camera's rays that is marched (depth_slab.h): the layers of one slab.
  DepthSlab slab;
  double step = 0.0;  ///< world units between samples; 0: the smallest voxel spacing
  /// Threads of one image (DepthRenderer::render) or of the cameras (render_depth_field);
  /// 0: std::thread::hardware_concurrency().
  int threads = 0;
};

/// Renders camera images of depth for one volume and opacity (the volume must outlive
/// it). Thread-safe: render() may run for different cameras at once. Texels whose rays
/// accumulate less than 1/512 opacity are filled from their neighbours (the volume
/// centre's depth where the whole image is empty).
class DepthRenderer {
 public:
  /// Throws lfc::Error for a bad factor or opacity table.
  DepthRenderer(const Volume& volume, const OpacityTable& opacity, const DepthRenderOptions& o);
  ~DepthRenderer();
  const DepthRenderOptions& options() const { return options_; }
  /// Renders camera k's depth image into `field` (made for `lf` at options().factor).
  void render(const LightField& lf, std::uint32_t k, DepthField& field) const;
  /// Camera k's layer as planes() x w x h floats (field.width(k) x field.height(k) of a
  /// DepthField at options().factor), for callers that set it into the field themselves; on
  /// `threads` threads (0: options().threads).
  void render_image(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                    std::vector<float>& depth, int threads = 0) const;

  /// opaque_bounds (below) of this renderer's volume and opacity.
  Box opaque_bounds() const;

  struct Impl;  // the renderer of one voxel type

 private:
  DepthRenderOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// The part of the volume that can show anything: the box of the 8^3 bricks whose voxels
/// (with the +1 border trilinear samples read) reach a non-zero opacity, in world
/// coordinates, within the volume's box; the whole box when none does. Conservative: no
/// sample outside it has opacity (LightFieldSpec::content).
Box opaque_bounds(const Volume& volume, const OpacityTable& opacity);

/// Every camera's depth image, the cameras spread over `threads` threads (0: all cores),
/// one thread per image. `progress(done, total)` after each batch of cameras; returning
/// false stops (the field then holds the cameras done).
DepthField render_depth_field(const DepthRenderer& renderer, const LightField& lf, int threads,
                              const std::function<bool(std::uint32_t, std::uint32_t)>& progress = {});
/// The same with a renderer made for the call (o.threads: the cameras' threads).
DepthField render_depth_field(const Volume& volume, const OpacityTable& opacity,
                              const LightField& lf, const DepthRenderOptions& o,
                              const std::function<bool(std::uint32_t, std::uint32_t)>& progress = {});

/// Sets each camera's depth range to that of the volume's box (its 8 corners' depths):
/// what any depth layer of the scene can hold, known before a layer is rendered, so page
/// testing is conservative while the layers arrive one by one. Cameras whose plane cuts
/// the box get none.
void set_box_depth_ranges(LightField& lf);

/// Copies each camera's depth range (DepthField::range) into the light field's cameras
/// (LFCamera::depth_near/far), where page testing reads it; cameras without a depth image
/// keep none.
void set_depth_ranges(const DepthField& field, LightField& lf);

}  // namespace lfc
