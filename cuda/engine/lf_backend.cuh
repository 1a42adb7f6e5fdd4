// The engine's CUDA light-field backend (mirrors vtklfc/engine/cpu_backend.cpp): slots in
// the device page cache (DevicePageCache mirrors the host PageCache's transfer list), page
// testing on the GPU (DevicePageQuery), ray sampling and the compositor as CUDA kernels of
// the same per-pixel bodies as the CPU backend, the fallback light field on the device,
// updated image by image as the engine renders it. Frames are composed on the device and
// copied to the host (the session scores them; a viewer would draw them).
#pragma once

#include <memory>
#include <string>

#include "vtklfc/engine/lf_backend.h"

namespace lfc::cuda {

/// The backend, or null with the reason in `why_not` (no usable device).
std::unique_ptr<engine::LightFieldBackend> make_engine_backend(const LightField& lf,
                                                               const FallbackLightField& fallback,
                                                               std::uint32_t tile_size,
                                                               std::string& why_not);

}  // namespace lfc::cuda
