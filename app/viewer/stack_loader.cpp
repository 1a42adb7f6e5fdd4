#include "app/viewer/stack_loader.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <new>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "vtklfc/core/error.h"
#include "vtklfc/vtk/render_quality.h"
#include "vtklfc/vtk/scene_store.h"

namespace lfcvr::viewer {

StackLoader::StackLoader(LoadRequest request)
    : request_(std::move(request)), thread_([this] { run(); }) {}

StackLoader::~StackLoader() {
  cancel_ = true;
  if (thread_.joinable()) thread_.join();
}

double StackLoader::progress() const {
  const std::int64_t t = total_;
  return t > 0 ? double(done_) / double(t) : 0.0;
}

std::string StackLoader::stage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stage_;
}

std::shared_ptr<LoadedStack> StackLoader::result() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return result_;
}

std::string StackLoader::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void StackLoader::set_stage(const std::string& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_ = s;
}

// The store's pages are valid only for this volume's box and transfer function (the
// store's own check) and for one channel (a composite's pages are rendered otherwise).
void StackLoader::read_store(LoadedStack& out) {
  set_stage("light-field store");
  const std::string& dir = request_.light_field;
  if (out.scene->channel_count() != 1) {
    out.store_note = "light-field store " + dir + " not used: it holds one channel's pages";
    return;
  }
  try {
    out.stored = std::make_shared<lfc::io::StoredLightField>(
        lfc::io::read_light_field_store(dir, lfc::scene::store_expectation(*out.scene)));
  } catch (const std::bad_alloc&) {
    out.store_note = "light-field store " + dir + " not used: out of memory reading it";
  } catch (const std::exception& e) {
    out.store_note = "light-field store not used: " + std::string(e.what());
  }
}

void StackLoader::run() {
  // Below the GUI thread's priority (Linux nice values are per thread and inherited by the
  // threads this one starts, VTK's included): the event loop never waits for a decoder.
  setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
  const auto t0 = std::chrono::steady_clock::now();
  auto out = std::make_shared<LoadedStack>();
  out->request = request_;
  try {
    lfc::io::ReadOptions opt;
    opt.channel = request_.channel;
    opt.time = request_.time;
    opt.spacing = request_.spacing;
    // Decoding threads leave a core to the GUI thread (its event loop must stay responsive).
    opt.threads = int(std::max(1u, std::thread::hardware_concurrency()) > 1
                          ? std::min(8u, std::thread::hardware_concurrency() - 1)
                          : 1u);
    opt.progress = [this](std::int64_t done, std::int64_t total) {
      done_ = done;
      total_ = total;
      return !cancel_.load();
    };
    set_stage("reading the stack's metadata");
    out->info = lfc::io::probe_stack(request_.path, opt);
    const int channels =
        request_.composite
            ? int(std::min<std::int64_t>(out->info.channels, lfc::scene::VolumeScene::kMaxChannels))
            : 1;
    static const lfc::scene::Preset kComposite[] = {lfc::scene::Preset::Red, lfc::scene::Preset::Green,
                                                    lfc::scene::Preset::Blue, lfc::scene::Preset::Grey};
    std::vector<lfc::VolumePtr> volumes;
    std::vector<lfc::scene::TransferFunction> tfs;
    for (int c = 0; c < channels; ++c) {
      set_stage(channels > 1 ? "reading slices (channel " + std::to_string(c + 1) + " of " +
                                   std::to_string(channels) + ")"
                             : std::string("reading slices"));
      if (channels > 1) opt.channel = c;
      volumes.push_back(lfc::io::read_stack(request_.path, opt));
      if (cancel_) throw lfc::Cancelled();
      set_stage("histogram");
      const lfc::Volume::Range range = volumes.back()->value_range();  // cached by the volume
      out->value_ranges.push_back({range.min, range.max});
      tfs.push_back(lfc::scene::default_transfer_function(
          *volumes.back(), channels > 1 ? kComposite[c] : lfc::scene::parse_preset(request_.preset)));
    }
    if (request_.transfer_function && channels == 1) tfs[0] = *request_.transfer_function;
    if (cancel_) throw lfc::Cancelled();
    set_stage("preview copy");
    out->scene = std::make_shared<lfc::scene::VolumeScene>(volumes, tfs);
    volumes.clear();  // the scene holds the first channel and the interleaved copy
    // The preview's averaged copy is computed here, not on the first preview frame.
    out->scene->downsampled(lfc::scene::RenderQuality::preview(2.0).volume_downsample);
    if (!request_.light_field.empty()) read_store(*out);
    out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(mutex_);
    result_ = out;
    stage_ = "done";
  } catch (const lfc::Cancelled&) {
    cancelled_ = true;
  } catch (const std::bad_alloc&) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = request_.path + ": out of memory while loading the stack";
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = e.what();
  }
  finished_ = true;
}

}  // namespace lfcvr::viewer
