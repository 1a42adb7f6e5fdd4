#include "vtklfc/io/zstack_reader.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <thread>

#include "vtklfc/core/worker_pool.h"
#include "vtklfc/io/zstack_reader_impl.h"

namespace lfc::io {

namespace {

std::uint64_t read_meminfo_available() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kb = 0;
  std::string unit;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kb * 1024;
  }
  return 0;
}

std::uint64_t read_cgroup_room() {
  std::ifstream max_in("/sys/fs/cgroup/memory.max"), cur_in("/sys/fs/cgroup/memory.current");
  std::string max_s;
  std::uint64_t cur = 0;
  if (!(max_in >> max_s) || max_s == "max" || !(cur_in >> cur)) return 0;
  char* end = nullptr;
  const unsigned long long max = std::strtoull(max_s.c_str(), &end, 10);
  if (!end || *end) return 0;
  return max > cur ? max - cur : 1;
}

}  // namespace

std::uint64_t default_memory_limit() {
  std::uint64_t avail = read_meminfo_available();
  const std::uint64_t cg = read_cgroup_room();
  if (cg && (!avail || cg < avail)) avail = cg;
  if (!avail) return std::uint64_t(4) << 30;
  return avail / 5 * 4;
}

const char* to_string(Flavour f) {
  switch (f) {
    case Flavour::Plain:
      return "plain TIFF";
    case Flavour::ImageJ:
      return "ImageJ";
    case Flavour::OME:
      return "OME-TIFF";
  }
  return "?";
}

namespace {

template <typename T>
void subsample(const T* src, std::int64_t nx, std::int64_t ny, std::int64_t step, T* dst) {
  const std::int64_t ox = (nx + step - 1) / step, oy = (ny + step - 1) / step;
  for (std::int64_t y = 0; y < oy; ++y)
    for (std::int64_t x = 0; x < ox; ++x) dst[y * ox + x] = src[(y * step) * nx + x * step];
}

template <typename T>
void accumulate(const T* src, std::int64_t nx, std::int64_t ny, std::int64_t step, double* acc) {
  const std::int64_t ox = (nx + step - 1) / step;
  for (std::int64_t y = 0; y < ny; ++y) {
    double* row = acc + (y / step) * ox;
    const T* s = src + y * nx;
    for (std::int64_t x = 0; x < nx; ++x) row[x / step] += double(s[x]);
  }
}

template <typename T>
void store_average(const double* acc, std::int64_t nx, std::int64_t ny, std::int64_t step,
                   std::int64_t nzb, T* dst) {
  const std::int64_t ox = (nx + step - 1) / step, oy = (ny + step - 1) / step;
  for (std::int64_t y = 0; y < oy; ++y) {
    const std::int64_t by = std::min(step, ny - y * step);
    for (std::int64_t x = 0; x < ox; ++x) {
      const std::int64_t bx = std::min(step, nx - x * step);
      const double v = acc[y * ox + x] / double(bx * by * nzb);
      if constexpr (std::is_floating_point_v<T>)
        dst[y * ox + x] = T(v);
      else
        dst[y * ox + x] = T(std::llround(v));  // the mean lies within T's range
    }
  }
}

template <typename F>
void dispatch(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::UInt8:
      return f(std::uint8_t{});
    case VoxelType::Int8:
      return f(std::int8_t{});
    case VoxelType::UInt16:
      return f(std::uint16_t{});
    case VoxelType::Int16:
      return f(std::int16_t{});
    case VoxelType::UInt32:
      return f(std::uint32_t{});
    case VoxelType::Int32:
      return f(std::int32_t{});
    case VoxelType::Float32:
      return f(float{});
  }
}

}  // namespace

TiffFile& StackReader::Impl::open_file(SliceDecoder& d, std::int64_t index) {
  if (index == d.open_index && d.file) return *d.file;
  d.file.reset();
  d.open_index = -1;
  auto f = std::make_unique<TiffFile>(sources[std::size_t(index)], max_alloc());
  if (const auto& chain = chains[std::size_t(index)]) f->adopt_pages(*chain);
  d.file = std::move(f);
  d.open_index = index;
  return *d.file;
}

void StackReader::Impl::decode_plane(SliceDecoder& d, std::int64_t z, void* dst) {
  const PlaneRef& p = planes[std::size_t(z)];
  TiffFile& f = open_file(d, p.file);
  if (p.contiguous) {
    detail::decode_contiguous_plane(f, format, sel, p.offset, dst, d.scratch);
    return;
  }
  f.go_to_page(p.page);
  f.clear_messages();
  const PageFormat pf = detail::read_page_format(f, p.page);
  if (!pf.same_samples(format) || pf.out_type != format.out_type) {
    if (info.is_folder)
      throw Error(f.path() + ": slice is " + pf.describe() + ", expected " + format.describe() +
                  " as in " + format_source);
    throw Error(f.path() + ": page " + std::to_string(p.page) + " is " + pf.describe() +
                ", expected " + format.describe() + " as " + format_source);
  }
  detail::decode_page(f, pf, sel, dst, d.scratch, limit);
}

void StackReader::Impl::read_slice(SliceDecoder& d, std::int64_t z, void* dst) {
  LFC_CHECK_MSG(z >= 0 && z < info.grid.nz, "slice " << z << " outside 0.." << info.grid.nz - 1);
  const std::int64_t nx = info.nx, ny = info.ny, kxy = opt.step_xy, kz = opt.step_z;
  const bool average = opt.reduction == Reduction::Average && (kxy > 1 || kz > 1);
  if (!average) {
    const std::int64_t src = z * kz;
    if (kxy == 1) {
      decode_plane(d, src, dst);
      return;
    }
    d.page.resize(std::size_t(format.plane_bytes()));
    decode_plane(d, src, d.page.data());
    dispatch(format.out_type, [&](auto tag) {
      using T = decltype(tag);
      subsample(reinterpret_cast<const T*>(d.page.data()), nx, ny, kxy, static_cast<T*>(dst));
    });
    return;
  }
  d.acc.assign(std::size_t(info.grid.nx * info.grid.ny), 0.0);
  d.page.resize(std::size_t(format.plane_bytes()));
  const std::int64_t z0 = z * kz, z1 = std::min(info.nz, z0 + kz);
  for (std::int64_t s = z0; s < z1; ++s) {
    decode_plane(d, s, d.page.data());
    dispatch(format.out_type, [&](auto tag) {
      using T = decltype(tag);
      accumulate(reinterpret_cast<const T*>(d.page.data()), nx, ny, kxy, d.acc.data());
    });
  }
  dispatch(format.out_type, [&](auto tag) {
    using T = decltype(tag);
    store_average(d.acc.data(), nx, ny, kxy, z1 - z0, static_cast<T*>(dst));
  });
}

// Working memory of one decoder: strip/tile buffers (at most a stored plane), a decoded
// plane for reduced loads, and the averaging accumulator.
std::uint64_t StackReader::Impl::working_bytes() const {
  const bool reduced = opt.step_xy > 1 || opt.step_z > 1;
  std::uint64_t work =
      std::min<std::uint64_t>(detail::stored_plane_bytes(format), std::uint64_t(1) << 34);
  if (reduced) work += format.plane_bytes();
  if (reduced && opt.reduction == Reduction::Average)
    work += std::uint64_t(info.grid.nx) * std::uint64_t(info.grid.ny) * sizeof(double);
  return work;
}

int StackReader::Impl::thread_count() const {
  int t = opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency());
  t = std::clamp(t, 1, opt.threads > 0 ? 64 : 8);
  // Slices are the unit of work; each thread costs its working buffers.
  t = int(std::min<std::int64_t>(t, std::max<std::int64_t>(1, info.grid.nz)));
  const std::uint64_t per = std::max<std::uint64_t>(1, working_bytes());
  return std::max(1, int(std::min<std::uint64_t>(std::uint64_t(t), limit / 4 / per)));
}

// body(decoder, worker, z) for every output slice: worker w takes a contiguous run of z
// (libtiff steps forward through a page chain cheaply, and seeks back slowly), each with
// its own handle. Progress is counted here; the first failure stops the other workers.
void StackReader::Impl::parallel_slices(
    const std::function<void(SliceDecoder&, int, std::int64_t)>& body) {
  const std::int64_t nz = info.grid.nz;
  const int threads = thread_count();
  std::mutex progress_mutex;
  std::int64_t done = 0;
  std::atomic<bool> stop{false}, cancelled{false};
  auto report = [&] {
    if (!opt.progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    if (!opt.progress(++done, nz)) {
      cancelled = true;
      stop = true;
    }
  };
  if (threads == 1) {
    for (std::int64_t z = 0; z < nz && !stop; ++z) {
      body(main, 0, z);
      report();
    }
  } else {
    WorkerPool pool(threads);
    pool.run(std::size_t(threads), [&](std::size_t w) {
      SliceDecoder d;
      const std::int64_t z0 = nz * std::int64_t(w) / threads,
                         z1 = nz * std::int64_t(w + 1) / threads;
      try {
        for (std::int64_t z = z0; z < z1 && !stop; ++z) {
          body(d, int(w), z);
          report();
        }
      } catch (...) {
        stop = true;
        throw;
      }
    });
  }
  if (cancelled) throw Cancelled();
}

// ---------------------------------------------------------------------------------------

glm::dvec3 parse_spacing(const std::string& text) {
  glm::dvec3 out(0.0);
  std::size_t pos = 0;
  for (int a = 0; a < 3; ++a) {
    const std::size_t end = a < 2 ? text.find(',', pos) : text.size();
    if (end == std::string::npos) break;
    const std::string part = text.substr(pos, end - pos);
    char* stop = nullptr;
    errno = 0;
    const double v = part.empty() ? 0.0 : std::strtod(part.c_str(), &stop);
    if (part.empty() || errno == ERANGE || stop != part.c_str() + part.size() || !(v > 0.0) ||
        !std::isfinite(v))
      throw Error(
          "--spacing: expected three positive numbers X,Y,Z in micron (such as "
          "0.1,0.1,0.4), got '" +
          text.substr(0, 80) + "'");
    out[a] = v;
    pos = end + 1;
  }
  if (!(out.z > 0.0))
    throw Error(
        "--spacing: expected three positive numbers X,Y,Z in micron (such as "
        "0.1,0.1,0.4), got '" +
        text.substr(0, 80) + "'");
  return out;
}

StackReader::StackReader(const std::string& path, const ReadOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->opt = options;
  impl_->probe(path);
}

StackReader::~StackReader() = default;

const StackInfo& StackReader::info() const {
  return impl_->info;
}

std::size_t StackReader::slice_bytes() const {
  return std::size_t(grid().nx) * std::size_t(grid().ny) * voxel_bytes(type());
}

int StackReader::threads() const {
  return impl_->thread_count();
}

void StackReader::read_slice(std::int64_t z, void* dst) {
  impl_->read_slice(impl_->main, z, dst);
}

void StackReader::for_each_slice(
    const std::function<void(std::int64_t z, const void* slice, int worker)>& fn) {
  const std::size_t workers = std::size_t(threads());
  std::vector<std::vector<std::uint8_t>> buffers(workers);
  impl_->parallel_slices([&](SliceDecoder& d, int w, std::int64_t z) {
    auto& buf = buffers[std::size_t(w)];
    buf.resize(slice_bytes());
    impl_->read_slice(d, z, buf.data());
    fn(z, buf.data(), w);
  });
}

VolumePtr StackReader::read_all() {
  const StackInfo& in = impl_->info;
  const std::string& path = in.path;
  const std::uint64_t vb = detail::checked_mul(
      detail::checked_mul(detail::checked_mul(std::uint64_t(in.grid.nx), std::uint64_t(in.grid.ny),
                                              path, "volume size"),
                          std::uint64_t(in.grid.nz), path, "volume size"),
      voxel_bytes(in.type), path, "volume size");
  const std::uint64_t work = impl_->working_bytes() * std::uint64_t(threads());
  if (vb > impl_->limit || work > impl_->limit - vb)
    throw Error(path + ": reading needs " + detail::human_bytes(vb + work) + " (volume " +
                detail::human_bytes(vb) + " + working buffers), over the memory limit of " +
                detail::human_bytes(impl_->limit) + "; read a reduced stack or raise the limit");
  auto vol = std::make_shared<Volume>(in.grid, in.type);
  impl_->parallel_slices(
      [&](SliceDecoder& d, int, std::int64_t z) { impl_->read_slice(d, z, vol->slice(z)); });
  // Buffers are not needed once the volume is complete.
  impl_->main = SliceDecoder{};
  return vol;
}

StackInfo probe_stack(const std::string& path, const ReadOptions& options) {
  StackReader reader(path, options);
  return reader.info();
}

VolumePtr read_stack(const std::string& path, const ReadOptions& options, StackInfo* info) {
  StackReader reader(path, options);
  VolumePtr volume = reader.read_all();
  if (info) *info = reader.info();
  return volume;
}

}  // namespace lfc::io
