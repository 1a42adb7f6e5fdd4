// Opening a microscope stack for rendering: read it (lfc_io's z-stack reader: a multi-page
// TIFF or a folder of slices), pick the transfer function preset and wrap it in a
// VolumeScene. What the command line, the session and the viewer all do first.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/vtk/volume_scene.h"

namespace lfc::io {
struct ReadOptions;
}

namespace lfc::scene {

/// Reads a stack as lfc::io::read_stack does (a distributed build reads it once per node).
using StackReadFn = std::function<VolumePtr(const std::string&, const io::ReadOptions&)>;

struct StackSceneOptions {
  std::string path;              ///< multi-page TIFF or folder of single-slice TIFFs
  std::int64_t channel = 0;      ///< hyperstack channel
  std::int64_t time = 0;         ///< hyperstack time point
  std::string preset = "green";  ///< transfer function preset (preset_names())
  StackReadFn read;              ///< empty: io::read_stack
  /// Voxel spacing in micron replacing the file's (lfc::io::ReadOptions::spacing).
  std::optional<glm::dvec3> spacing;
};

/// Reads the stack and builds its scene; `seconds` receives the read time, `notes` the
/// reader's notes (StackInfo::notes; none through options.read). Throws lfc::Error naming
/// the file and the problem.
std::shared_ptr<VolumeScene> load_stack_scene(const StackSceneOptions& options,
                                              double* seconds = nullptr,
                                              std::vector<std::string>* notes = nullptr);

}  // namespace lfc::scene
