#include "vtklfc/vtk/scene_store.h"

#include "vtklfc/vtk/page_renderer.h"

namespace lfc::scene {

io::LightFieldMetadata store_metadata(const VolumeScene& scene) {
  io::LightFieldMetadata meta;
  meta.transfer_function_id = describe(scene.transfer_function());
  meta.transfer_function_hash = transfer_function_hash(scene.transfer_function());
  return meta;
}

io::LightFieldExpectation store_expectation(const VolumeScene& scene) {
  io::LightFieldExpectation expect;
  expect.volume_bounds = scene.bounds();
  expect.transfer_function_hash = transfer_function_hash(scene.transfer_function());
  return expect;
}

}  // namespace lfc::scene
