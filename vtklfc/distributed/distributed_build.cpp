#include "vtklfc/distributed/distributed_build.h"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>

#include "vtklfc/core/error.h"

namespace lfc::dist {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr int kCameraTag = 7101;
// Cameras a rank may have on the wire at once: enough to keep rendering while rank 0 is
// busy with a render of its own, few enough to bound the sender's memory.
constexpr std::size_t kMaxInFlight = 8;

enum : std::uint8_t { kEmptyState = 1, kStoredState = 2 };

struct CameraHeader {
  std::uint32_t camera, pages, fallback_bytes, stored;
};

std::size_t fallback_bytes(const FallbackLightField& fb, std::uint32_t k) {
  return std::size_t(fb.info(k).width) * fb.info(k).height * 4u;
}

// [header][fallback image][state per page][texels of the stored pages, in page order]
std::vector<std::byte> pack_camera(const LightField& lf, std::uint32_t k, const PageStore& store,
                                   const FallbackLightField& fb) {
  const CameraPages& cp = lf.layout().camera(k);
  CameraHeader h{k, cp.page_count(), std::uint32_t(fallback_bytes(fb, k)), 0};
  for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p) {
    LFC_CHECK_MSG(store.state(p) != PageState::Missing,
                  "distributed build: camera " << k << " page " << p << " was not rendered");
    h.stored += store.state(p) == PageState::Stored;
  }
  const std::size_t n =
      sizeof h + h.fallback_bytes + h.pages + std::size_t(h.stored) * store.page_bytes();
  LFC_CHECK_MSG(n < std::size_t(1) << 31, "distributed build: camera "
                                              << k << " is " << n
                                              << " bytes, above one MPI message (2 GiB)");
  std::vector<std::byte> out(n);
  std::byte* w = out.data();
  std::memcpy(w, &h, sizeof h);
  w += sizeof h;
  std::memcpy(w, fb.image(k), h.fallback_bytes);
  w += h.fallback_bytes;
  for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p)
    *w++ = std::byte(store.state(p) == PageState::Stored ? kStoredState : kEmptyState);
  for (PageIndex p = cp.first_page; p < cp.first_page + cp.page_count(); ++p)
    if (store.state(p) == PageState::Stored) {
      std::memcpy(w, store.texels(p), store.page_bytes());
      w += store.page_bytes();
    }
  return out;
}

// Checks everything a message claims against the light field and the split, then puts it
// into the store. Returns the camera's page count.
std::uint32_t unpack_camera(const LightField& lf, const WorkSplit& split, int source,
                            const std::vector<std::byte>& msg, std::vector<std::uint8_t>& received,
                            PageStore& store, FallbackLightField& fb) {
  auto bad = [&](const std::string& what) {
    return Error("distributed build: message from rank " + std::to_string(source) + ": " + what);
  };
  CameraHeader h;
  if (msg.size() < sizeof h) throw bad("truncated (" + std::to_string(msg.size()) + " bytes)");
  std::memcpy(&h, msg.data(), sizeof h);
  if (h.camera >= lf.camera_count()) throw bad("camera " + std::to_string(h.camera));
  if (split.owner[h.camera] != std::uint32_t(source))
    throw bad("camera " + std::to_string(h.camera) + " belongs to rank " +
              std::to_string(split.owner[h.camera]));
  if (received[h.camera]) throw bad("camera " + std::to_string(h.camera) + " sent twice");
  const CameraPages& cp = lf.layout().camera(h.camera);
  if (h.pages != cp.page_count() || h.fallback_bytes != fallback_bytes(fb, h.camera) ||
      h.stored > h.pages ||
      msg.size() !=
          sizeof h + h.fallback_bytes + h.pages + std::size_t(h.stored) * store.page_bytes())
    throw bad("camera " + std::to_string(h.camera) + " has the wrong size");
  const std::byte* r = msg.data() + sizeof h;
  std::memcpy(fb.image(h.camera), r, h.fallback_bytes);
  fb.mark_filled(h.camera);
  r += h.fallback_bytes;
  const std::byte* states = r;
  const std::byte* texels = r + h.pages;
  for (std::uint32_t i = 0; i < h.pages; ++i) {
    const PageIndex p = cp.first_page + i;
    if (states[i] == std::byte(kEmptyState)) {
      store.put_empty(p);
    } else if (states[i] == std::byte(kStoredState)) {
      store.put(p, reinterpret_cast<const std::uint8_t*>(texels));
      texels += store.page_bytes();
    } else {
      throw bad("camera " + std::to_string(h.camera) + ": bad page state");
    }
  }
  received[h.camera] = 1;
  return h.pages;
}

// Non-blocking sends with a bounded number in flight.
class CameraSender {
 public:
  void send(std::vector<std::byte> msg) {
    in_flight_.push_back({std::move(msg), MPI_REQUEST_NULL});
    Pending& p = in_flight_.back();
    check_mpi(MPI_Isend(p.bytes.data(), int(p.bytes.size()), MPI_BYTE, 0, kCameraTag,
                        MPI_COMM_WORLD, &p.request),
              "sending a camera to rank 0");
    while (in_flight_.size() > kMaxInFlight) wait_oldest();
    poll();
  }
  // Lets MPI progress the sends (needed on transports without a progress thread).
  void poll() {
    while (!in_flight_.empty()) {
      int done = 0;
      check_mpi(MPI_Test(&in_flight_.front().request, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (!done) return;
      in_flight_.pop_front();
    }
  }
  void finish() {
    while (!in_flight_.empty()) wait_oldest();
  }

 private:
  struct Pending {
    std::vector<std::byte> bytes;
    MPI_Request request;
  };
  void wait_oldest() {
    check_mpi(MPI_Wait(&in_flight_.front().request, MPI_STATUS_IGNORE), "sending a camera");
    in_flight_.pop_front();
  }
  std::deque<Pending> in_flight_;
};

std::uint64_t status_bytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(key);
  while (std::getline(in, line))
    if (line.compare(0, n, key) == 0) return std::strtoull(line.c_str() + n, nullptr, 10) * 1024u;
  return 0;
}

// Fixed-size part of a RankReport for MPI_Gather.
struct RankNumbers {
  double cameras, cost, pages, stored, empty, renders, texels, render_seconds, fb_renders,
      fb_texels, fb_render_seconds, seconds, peak_rss, shared_rss;
  char host[64];
};

void fnv(std::uint64_t& h, const void* p, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
}

}  // namespace

std::uint64_t light_field_fingerprint(const LightField& lf) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  const std::uint32_t head[3] = {lf.camera_count(), lf.page_size(), lf.fallback_factor()};
  fnv(h, head, sizeof head);
  for (const LFCamera& c : lf.cameras()) {
    for (const glm::vec3* v : {&c.centre, &c.origin, &c.ex, &c.ey, &c.normal})
      fnv(h, &v->x, 3 * sizeof(float));
    fnv(h, &c.texel, sizeof c.texel);
    fnv(h, &c.width, sizeof c.width);
    fnv(h, &c.height, sizeof c.height);
  }
  return h;
}

void maybe_kill_for_test(const MpiSession& mpi) {
  const char* v = std::getenv("LFCVR_TEST_KILL_RANK");
  if (v && *v && std::atoi(v) == mpi.rank()) std::raise(SIGKILL);
}

DistributedBuild render_light_field_mpi(MpiSession& mpi, std::shared_ptr<scene::VolumeScene> scene,
                                        LightField lf, scene::MapperKind mapper,
                                        const scene::PageRenderOptions& options,
                                        const scene::BuildProgressFn& progress) {
  if (lf.slab_count() > 1)
    throw Error("the distributed build does not split depth slabs yet (" +
                std::to_string(lf.slab_count()) + " per camera): build on one machine");
  DistributedBuild out;
  scene::RenderedLightField& built = out.built;
  built.lf = std::move(lf);
  const LightField& L = built.lf;
  const PageLayout& layout = L.layout();

  std::uint64_t mine = light_field_fingerprint(L), root = mine;
  check_mpi(MPI_Bcast(&root, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "comparing light fields");
  if (mine != root)
    throw Error(
        "this rank built a different light field from rank 0 (another lfcvr binary or "
        "stack on this node?)");

  out.split = split_cameras(L, std::uint32_t(mpi.size()));
  const std::vector<std::uint32_t>& cameras = out.split.cameras[std::size_t(mpi.rank())];
  const bool root_rank = mpi.rank() == 0;
  built.pages = PageStore(layout);
  built.fallback = FallbackLightField(L);
  scene::PageRenderer renderer(std::move(scene), L, mapper, options);
  const auto t0 = Clock::now();

  // Rank 0 takes other ranks' cameras between its own renders, and counts the job's pages.
  std::vector<std::uint8_t> received(L.camera_count(), 0);
  std::uint64_t pages_received = 0, cameras_received = 0;
  const std::uint64_t cameras_expected = L.camera_count() - cameras.size();
  std::vector<std::byte> msg;
  // Takes one waiting camera (or waits for one when `block`); false when none was waiting.
  auto take_one = [&](bool block) {
    MPI_Status st;
    int ready = 1;
    if (block)
      check_mpi(MPI_Probe(MPI_ANY_SOURCE, kCameraTag, MPI_COMM_WORLD, &st), "waiting for ranks");
    else
      check_mpi(MPI_Iprobe(MPI_ANY_SOURCE, kCameraTag, MPI_COMM_WORLD, &ready, &st), "MPI_Iprobe");
    if (!ready) return false;
    int n = 0;
    MPI_Get_count(&st, MPI_BYTE, &n);
    msg.resize(std::size_t(n));
    check_mpi(MPI_Recv(msg.data(), n, MPI_BYTE, st.MPI_SOURCE, kCameraTag, MPI_COMM_WORLD,
                       MPI_STATUS_IGNORE),
              "receiving a camera");
    pages_received +=
        unpack_camera(L, out.split, st.MPI_SOURCE, msg, received, built.pages, built.fallback);
    ++cameras_received;
    return true;
  };
  auto take_waiting = [&] {
    while (cameras_received < cameras_expected && take_one(false)) {
    }
  };
  CameraSender sender;
  auto between_renders = [&] {
    if (root_rank)
      take_waiting();
    else
      sender.poll();
  };

  // Fallback images of this rank's cameras.
  scene::PageRenderResult fb = renderer.render_fallback_images(
      built.fallback, cameras, [&](const scene::PageRenderProgress& p) {
        between_renders();
        return !progress || progress(scene::BuildStage::Fallback, p);
      });
  if (fb.cancelled) throw Cancelled();

  // Pages, camera by camera (each camera one run, as in render_all_pages).
  std::uint64_t own_pages_total = 0;
  for (std::uint32_t k : cameras) own_pages_total += layout.camera(k).page_count();
  scene::PageRenderResult pr;
  std::vector<PageIndex> run;
  bool first_sent = false;
  for (std::uint32_t k : cameras) {
    const CameraPages& cp = layout.camera(k);
    run.resize(cp.page_count());
    for (std::uint32_t i = 0; i < cp.page_count(); ++i) run[i] = cp.first_page + i;
    const std::uint64_t before = pr.pages;
    const scene::PageRenderResult r =
        renderer.render_pages(run, built.pages, [&](const scene::PageRenderProgress& p) {
          between_renders();
          if (!progress) return true;
          scene::PageRenderProgress job = p;
          job.pages_done = before + p.pages_done + (root_rank ? pages_received : 0);
          job.pages_total = root_rank ? layout.page_count() : own_pages_total;
          job.seconds = since(t0);
          return progress(scene::BuildStage::Pages, job);
        });
    pr += r;
    if (r.cancelled) throw Cancelled();
    if (!root_rank) {
      sender.send(pack_camera(L, k, built.pages, built.fallback));
      // Only what is on the wire stays: the slots are reused by the next camera.
      for (std::uint32_t i = 0; i < cp.page_count(); ++i) built.pages.erase(cp.first_page + i);
      if (!first_sent) maybe_kill_for_test(mpi);
      first_sent = true;
    }
  }
  const double own_seconds = since(t0);
  if (root_rank) {
    const auto t_wait = Clock::now();
    while (cameras_received < cameras_expected) {
      take_one(true);
      take_waiting();
      if (progress) {
        scene::PageRenderProgress job;
        job.pages_done = pr.pages + pages_received;
        job.pages_total = layout.page_count();
        job.seconds = since(t0);
        if (!progress(scene::BuildStage::Pages, job)) throw Cancelled();
      }
    }
    out.wait_seconds = since(t_wait);
  } else {
    sender.finish();
  }

  // Every rank's numbers to rank 0.
  RankNumbers me{};
  me.cameras = double(cameras.size());
  me.cost = double(out.split.cost[std::size_t(mpi.rank())]);
  me.pages = double(pr.pages);
  me.stored = double(pr.stored);
  me.empty = double(pr.empty);
  me.renders = double(pr.renders);
  me.texels = double(pr.texels);
  me.render_seconds = pr.render_seconds;
  me.fb_renders = double(fb.renders);
  me.fb_texels = double(fb.texels);
  me.fb_render_seconds = fb.render_seconds;
  me.seconds = own_seconds;
  me.peak_rss = double(status_bytes("VmHWM:"));
  me.shared_rss = double(status_bytes("RssShmem:"));
  std::snprintf(me.host, sizeof me.host, "%s", mpi.host().c_str());
  std::vector<RankNumbers> all(root_rank ? std::size_t(mpi.size()) : 0);
  check_mpi(MPI_Gather(&me, int(sizeof me), MPI_BYTE, all.data(), int(sizeof me), MPI_BYTE, 0,
                       MPI_COMM_WORLD),
            "gathering rank reports");
  if (!root_rank) return out;

  LFC_CHECK_MSG(built.pages.missing_count() == 0 && built.fallback.complete(),
                "distributed build: " << built.pages.missing_count()
                                      << " pages missing after every rank finished");
  for (const RankNumbers& n : all) {
    RankReport r;
    r.host = n.host;
    r.cameras = std::uint32_t(n.cameras);
    r.cost = std::uint64_t(n.cost);
    r.pages.pages = std::uint64_t(n.pages);
    r.pages.stored = std::uint64_t(n.stored);
    r.pages.empty = std::uint64_t(n.empty);
    r.pages.renders = std::uint64_t(n.renders);
    r.pages.texels = std::uint64_t(n.texels);
    r.pages.render_seconds = n.render_seconds;
    r.fallback.pages = r.cameras;
    r.fallback.renders = std::uint64_t(n.fb_renders);
    r.fallback.texels = std::uint64_t(n.fb_texels);
    r.fallback.render_seconds = n.fb_render_seconds;
    r.seconds = n.seconds;
    r.peak_rss = std::uint64_t(n.peak_rss);
    r.shared_rss = std::uint64_t(n.shared_rss);
    built.page_result += r.pages;
    built.fallback_result += r.fallback;
    out.ranks.push_back(std::move(r));
  }
  built.fallback_result.seconds = fb.seconds;
  built.page_result.seconds = since(t0) - fb.seconds;
  return out;
}

}  // namespace lfc::dist
