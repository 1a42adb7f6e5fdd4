// The light-field side of `lfcvr bench pipeline` (cmd_vtk_bench_pipeline.cpp): a renderer of
// light-field frames and the SSIM against the full-resolution frame, behind one small
// interface. The command lives in the VTK area and always has the CPU backend (the CPU ray
// sampling of core and the CPU SSIM); the CUDA backend (cmd_vtkcuda_bench_pipeline.cpp,
// compiled only when both VTK and CUDA are built) registers a factory at start-up, and the
// command uses it when a device is present. Both run the same per-pixel bodies and the same
// SSIM definition, so their frames and scores agree; only the times differ.
#pragma once

#include <memory>
#include <string>

#include <glm/vec3.hpp>

#include "vtklfc/core/image.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/view.h"

namespace lfcvr::pipeline {

/// Times of one light-field frame.
struct LfFrameTimes {
  /// Wall time until the frame's RGBA is in host memory (CPU: the render; GPU: the render
  /// enqueued, its colour copied to pinned host memory, the stream synchronised).
  double host_ms = 0.0;
  /// GPU only: between CUDA events around the render on its stream (per-frame records,
  /// device-built tile lists, ray sampling); negative when there is no such time.
  double device_ms = -1.0;
};

/// What a backend renders from. Everything referenced must outlive the backend.
struct LfInputs {
  const lfc::LightField* lf = nullptr;
  const lfc::PageStore* pages = nullptr;
  const lfc::FallbackLightField* fallback = nullptr;
  int width = 0, height = 0;
  int threads = 0;                      ///< CPU renderer threads (0: all)
  glm::vec3 background{0.f, 0.f, 0.f};  ///< SSIM luminance is taken over this
};

class LfBackend {
 public:
  virtual ~LfBackend() = default;
  /// "cuda" or "cpu".
  virtual std::string name() const = 0;
  /// One line: where frames are rendered and what is resident, for logs and reports.
  virtual std::string description() const = 0;
  /// Renders `view` (width x height of the inputs) with every stored page resident and
  /// leaves the frame in `out` (colour, missing map, sums).
  virtual LfFrameTimes render(const lfc::ViewParams& view, lfc::LightFieldFrame& out) = 0;
  /// The full-resolution frame that the following SSIM calls compare against.
  virtual void set_reference(const lfc::ImageRGBA8& reference) = 0;
  /// SSIM (DESIGN.md §3 variant: frame and object means, no map) of a host image against
  /// the reference.
  virtual lfc::SsimResult ssim_vs_reference(const lfc::ImageRGBA8& image) = 0;
  /// SSIM of the last rendered light-field frame against the reference (the GPU backend
  /// reads the frame where it was rendered).
  virtual lfc::SsimResult ssim_last_frame(const lfc::LightFieldFrame& last) = 0;
};

/// Makes the CUDA backend; returns null with the reason in `why_not` when there is no
/// usable device.
using CudaBackendFactory = std::unique_ptr<LfBackend> (*)(const LfInputs& inputs,
                                                          std::string& why_not);

/// The CUDA backend's factory: set at start-up when the binary has one, else null.
inline CudaBackendFactory& cuda_backend_factory() {
  static CudaBackendFactory factory = nullptr;
  return factory;
}

}  // namespace lfcvr::pipeline
