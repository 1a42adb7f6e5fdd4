#include "vtklfc/vtk/stack_scene.h"

#include <chrono>

#include "vtklfc/io/zstack_reader.h"

namespace lfc::scene {

std::shared_ptr<VolumeScene> load_stack_scene(const StackSceneOptions& options, double* seconds,
                                              std::vector<std::string>* notes) {
  io::ReadOptions opt;
  opt.channel = options.channel;
  opt.time = options.time;
  opt.spacing = options.spacing;
  const auto t0 = std::chrono::steady_clock::now();
  io::StackInfo info;
  VolumePtr volume =
      options.read ? options.read(options.path, opt) : io::read_stack(options.path, opt, &info);
  if (notes) *notes = std::move(info.notes);
  if (seconds)
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const TransferFunction tf = default_transfer_function(*volume, parse_preset(options.preset));
  return std::make_shared<VolumeScene>(volume, tf);
}

}  // namespace lfc::scene
