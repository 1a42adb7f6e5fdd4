// How much work one volume rendering may do. Full resolution casts one ray per pixel with
// half-voxel steps; the fast preview the viewer shows while the camera moves casts fewer
// rays (image sample distance), takes longer steps and may read a downsampled copy of the
// volume, which is made once and cached by the scene.
#pragma once

namespace lfc::scene {

struct RenderQuality {
  /// Pixels per ray along each image axis: 1 casts a ray per pixel, 2 one per 2x2 pixels
  /// (the mapper interpolates the rest).
  double image_sample_distance = 1.0;
  /// Ray step in units of the finest voxel spacing of the full-resolution volume.
  double sample_distance = 0.5;
  /// Render a copy of the volume shrunk by up to this factor per axis (1: the volume
  /// itself). Axes are shrunk towards `factor x` the finest spacing and never past it,
  /// so a thin z axis is kept.
  int volume_downsample = 1;

  /// Full resolution: every pixel, half-voxel steps, the volume itself.
  static RenderQuality full() { return {}; }
  /// Fast preview at level of detail `lod` >= 1: a ray every `lod` pixels, steps of `lod`
  /// finest voxels (2 lod times the full step), and from lod 2 on the volume averaged down
  /// by 2, so that each step reads one voxel of it. At lod 2 that is about 10x faster than
  /// full resolution with either mapper on Mesa (SSIM ~0.99 against it on the demo stack;
  /// see the vtk README). A downsample past 2 costs more quality than it saves time.
  static RenderQuality preview(double lod = 2.0) {
    RenderQuality q;
    q.image_sample_distance = lod;
    q.sample_distance = lod;
    q.volume_downsample = lod >= 2.0 ? 2 : 1;
    return q;
  }
};

}  // namespace lfc::scene
