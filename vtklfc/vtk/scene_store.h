// A scene's light-field store: what a store written for a scene records about how its pages
// look (metadata), and what a reader asks of a store before its pages may serve the scene
// (expectation). One definition for every command and the viewer.
#pragma once

#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/volume_scene.h"

namespace lfc::scene {

/// The transfer function (first channel) as the store's manifest records it.
io::LightFieldMetadata store_metadata(const VolumeScene& scene);
/// The scene's volume box and transfer-function hash, checked against a store's.
io::LightFieldExpectation store_expectation(const VolumeScene& scene);

}  // namespace lfc::scene
