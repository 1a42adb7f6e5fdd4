// Opening a stack without freezing the window: the reader, the transfer function's
// histogram and the preview's downsampled copy run on a worker thread; the window polls
// progress() and takes the result when finished(). Cancelling (or destroying the loader,
// e.g. when the window closes mid-load) stops the reader after its current slice and
// joins the thread, so nothing is left running.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/vtk/transfer_function.h"
#include "vtklfc/vtk/volume_scene.h"

namespace lfcvr::viewer {

struct LoadRequest {
  std::string path;  ///< multi-page TIFF or folder of slices
  std::int64_t channel = 0;
  std::int64_t time = 0;
  std::optional<glm::dvec3> spacing;  ///< micron per voxel replacing the file's
  std::string preset = "green";
  /// Every channel (up to VolumeScene::kMaxChannels) shown together, each in its own colour
  /// (red, green, blue, grey as Fiji's composite); `channel` is then the one the controls edit.
  bool composite = false;
  /// Keep this transfer function (a reload for another channel keeps the user's window
  /// only when the value range allows it); empty: the default from the histogram.
  std::optional<lfc::scene::TransferFunction> transfer_function;
  /// A light-field store (`lfcvr lightfield build`, e.g. a fitted one with depth slabs) to
  /// start from: its cameras, slabs and pages, when it was built for this stack and
  /// transfer function (else the stack opens with a light field of its own and says why).
  std::string light_field;
};

struct LoadedStack {
  LoadRequest request;
  lfc::io::StackInfo info;  ///< the whole stack (channels, time points, calibration)
  std::shared_ptr<lfc::scene::VolumeScene> scene;
  /// Per channel of the scene: darkest and brightest voxel (window sliders).
  std::vector<lfc::scene::Window> value_ranges;
  double seconds = 0.0;
  /// LoadRequest::light_field, read and verified (null when none was asked for or it does
  /// not fit; `store_note` says why).
  std::shared_ptr<lfc::io::StoredLightField> stored;
  std::string store_note;
};

class StackLoader {
 public:
  /// Starts loading at once.
  explicit StackLoader(LoadRequest request);
  ~StackLoader();
  StackLoader(const StackLoader&) = delete;
  StackLoader& operator=(const StackLoader&) = delete;

  void cancel() { cancel_ = true; }
  bool finished() const { return finished_; }
  /// 0..1 of the slices read (the last stages take a moment more at 1).
  double progress() const;
  /// What it is doing now, for the progress bar ("reading slices", "histogram", ...).
  std::string stage() const;

  /// After finished(): the stack, or null with error() set (empty error when cancelled).
  std::shared_ptr<LoadedStack> result() const;
  std::string error() const;
  bool cancelled() const { return cancelled_; }

 private:
  void run();
  void read_store(LoadedStack& out);
  void set_stage(const std::string& s);

  LoadRequest request_;
  std::atomic<bool> cancel_{false}, finished_{false}, cancelled_{false};
  std::atomic<std::int64_t> done_{0}, total_{0};
  mutable std::mutex mutex_;
  std::string stage_ = "opening";
  std::string error_;
  std::shared_ptr<LoadedStack> result_;
  std::thread thread_;  // last: started after every member it uses
};

}  // namespace lfcvr::viewer
