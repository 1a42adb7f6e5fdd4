#include "vtklfc/io/lightfield_store.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/depth_render.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the store format is little-endian");

namespace lfc::io {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kManifest[] = "manifest.json";
constexpr char kPagesFile[] = "pages.bin";
constexpr char kFallbackFile[] = "fallback.bin";
constexpr char kPagesMagic[8] = {'L', 'F', 'C', 'P', 'A', 'G', 'E', '1'};
constexpr char kFallbackMagic[8] = {'L', 'F', 'C', 'F', 'A', 'L', 'L', '1'};
constexpr char kDepthMagic[8] = {'L', 'F', 'C', 'D', 'E', 'P', 'T', '1'};
constexpr char kDepthFile[] = "depth.bin";
constexpr char kFormatName[] = "lfcvr-light-field";

std::atomic<unsigned> temp_counter{0};

std::string errno_text() {
  return std::strerror(errno);
}

/// 64-bit checksum of a byte range (word-wise multiply-xor with a final avalanche):
/// catches flipped bits and misplaced data, not an adversary.
std::uint64_t checksum64(const std::uint8_t* data, std::size_t n) {
  std::uint64_t h = 0x9e3779b97f4a7c15ull ^ n;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data + i, 8);
    h = (h ^ w) * 0x100000001b3ull;
    h ^= h >> 29;
  }
  for (; i < n; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// ---------------------------------------------------------------- binary headers

struct PagesHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t page_size;
  std::uint32_t page_count;
  std::uint32_t stored;
  std::uint32_t empty;
  std::uint32_t reserved;
  std::uint64_t data_offset;
};
static_assert(sizeof(PagesHeader) == 40, "packed header");

/// The header of the per-camera image files (fallback.bin, depth.bin): a table of one
/// entry per camera follows it, then the images from data_offset on.
struct ImageFileHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t camera_count;
  std::uint32_t factor;
  std::uint32_t reserved;
  std::uint64_t data_offset;
};
static_assert(sizeof(ImageFileHeader) == 32, "packed header");

struct FallbackEntry {
  std::uint32_t width;
  std::uint32_t height;
  std::uint64_t checksum;
  std::uint32_t filled;
  std::uint32_t reserved;
};
static_assert(sizeof(FallbackEntry) == 24, "packed entry");

struct DepthEntry {
  std::uint32_t width;
  std::uint32_t height;
  float z0;
  float zscale;
  std::uint64_t checksum;
};
static_assert(sizeof(DepthEntry) == 24, "packed entry");

// ---------------------------------------------------------------- writing

class Writer {
 public:
  explicit Writer(const std::string& path) : path_(path) {
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) throw Error(path + ": cannot create file: " + errno_text());
  }
  ~Writer() {
    if (f_) std::fclose(f_);
  }
  void write(const void* data, std::size_t n) {
    if (n && std::fwrite(data, 1, n, f_) != n)
      throw Error(path_ + ": write failed: " + errno_text());
    bytes_ += n;
  }
  std::uint64_t bytes() const { return bytes_; }
  void close() {
    const bool ok = std::fflush(f_) == 0 && ::fsync(::fileno(f_)) == 0;
    const int saved = errno;
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    errno = saved;
    if (!ok || !closed) throw Error(path_ + ": write failed: " + errno_text());
  }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::uint64_t bytes_ = 0;
};

json vec3(const glm::vec3& v) {
  return json::array({double(v.x), double(v.y), double(v.z)});
}
json dvec3(const glm::dvec3& v) {
  return json::array({v.x, v.y, v.z});
}

void fsync_dir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

/// Writes pages.bin; returns the checksum of its header and index.
std::uint64_t write_pages(const std::string& path, const PageStore& pages, std::uint64_t& bytes) {
  const PageLayout& layout = pages.layout();
  const std::uint32_t n = layout.page_count();
  // Compact the slots: stored pages in page order.
  std::vector<std::int32_t> index(n);
  std::vector<PageIndex> order;
  for (PageIndex p = 0; p < n; ++p) {
    const PageState s = pages.state(p);
    if (s == PageState::Stored) {
      index[p] = std::int32_t(order.size());
      order.push_back(p);
    } else {
      index[p] = s == PageState::Empty ? kEmptyPage : kNotResident;
    }
  }
  std::vector<std::uint64_t> sums(order.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    sums[i] = checksum64(pages.texels(order[i]), pages.page_bytes());
  PagesHeader h{};
  std::memcpy(h.magic, kPagesMagic, 8);
  h.version = kLightFieldStoreVersion;
  h.page_size = layout.page_size();
  h.page_count = n;
  h.stored = std::uint32_t(order.size());
  h.empty = pages.empty_count();
  h.data_offset = sizeof(PagesHeader) + std::uint64_t(n) * 4u + sums.size() * 8u;
  // Index checksum covers the header, the index and the page checksums.
  std::vector<std::uint8_t> meta(h.data_offset);
  std::memcpy(meta.data(), &h, sizeof h);
  std::memcpy(meta.data() + sizeof h, index.data(), std::size_t(n) * 4u);
  std::memcpy(meta.data() + sizeof h + std::size_t(n) * 4u, sums.data(), sums.size() * 8u);
  Writer w(path);
  w.write(meta.data(), meta.size());
  for (const PageIndex p : order) w.write(pages.texels(p), pages.page_bytes());
  bytes = w.bytes();
  w.close();
  return checksum64(meta.data(), meta.size());
}

/// Writes an image file: header (magic, factor, one entry per camera), the entries, then
/// `bytes` of images; returns the checksum of header and entries (the manifest's).
template <class Entry>
std::uint64_t write_image_file(const std::string& path, const char* magic, std::uint32_t factor,
                               const std::vector<Entry>& entries, const void* images,
                               std::size_t bytes, std::uint64_t& file_bytes,
                               std::uint32_t reserved = 0) {
  ImageFileHeader h{};
  std::memcpy(h.magic, magic, 8);
  h.version = kLightFieldStoreVersion;
  h.camera_count = std::uint32_t(entries.size());
  h.factor = factor;
  h.reserved = reserved;
  h.data_offset = sizeof(ImageFileHeader) + std::uint64_t(entries.size()) * sizeof(Entry);
  std::vector<std::uint8_t> meta(h.data_offset);
  std::memcpy(meta.data(), &h, sizeof h);
  std::memcpy(meta.data() + sizeof h, entries.data(), entries.size() * sizeof(Entry));
  Writer w(path);
  w.write(meta.data(), meta.size());
  w.write(images, bytes);
  file_bytes = w.bytes();
  w.close();
  return checksum64(meta.data(), meta.size());
}

std::uint64_t write_fallback(const std::string& path, const FallbackLightField& fb,
                             std::uint64_t& bytes) {
  std::vector<FallbackEntry> entries(fb.camera_count());
  for (std::uint32_t k = 0; k < fb.camera_count(); ++k) {
    const FallbackImageInfo& im = fb.info(k);
    entries[k].width = im.width;
    entries[k].height = im.height;
    entries[k].checksum = checksum64(fb.image(k), std::size_t(im.width) * im.height * 4u);
    entries[k].filled = fb.filled(k) ? 1u : 0u;
  }
  return write_image_file(path, kFallbackMagic, fb.factor(), entries, fb.data().data(),
                          fb.data().size(), bytes);
}

/// depth.bin: the depth layers (complete), codes per camera with their dequantization.
std::uint64_t write_depth(const std::string& path, const DepthField& d, std::uint64_t& bytes) {
  std::vector<DepthEntry> entries(d.camera_count());
  for (std::uint32_t k = 0; k < d.camera_count(); ++k) {
    const DepthImageInfo& im = d.image(k);
    entries[k].width = im.width;
    entries[k].height = im.height;
    entries[k].z0 = im.z0;
    entries[k].zscale = im.zscale;
    entries[k].checksum = checksum64(
        reinterpret_cast<const std::uint8_t*>(d.texels().data() + im.offset),
        d.image_codes(k) * 2u);
  }
  // The header's spare word holds the planes beyond one (0: one plane, as files before).
  return write_image_file(path, kDepthMagic, d.factor(), entries, d.texels().data(),
                          d.texels().size() * 2u, bytes, d.planes() == 1 ? 0u : d.planes());
}

// ---------------------------------------------------------------- reading

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw Error(file + ": " + what);
}

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {
    f_ = std::fopen(path.c_str(), "rb");
    if (!f_) fail(path, "cannot open: " + errno_text());
    std::error_code ec;
    size_ = fs::file_size(path, ec);
    if (ec) fail(path, "cannot read its size: " + ec.message());
  }
  ~Reader() {
    if (f_) std::fclose(f_);
  }
  std::uint64_t size() const { return size_; }
  void read(void* dst, std::size_t n, const char* what) {
    if (n && std::fread(dst, 1, n, f_) != n)
      fail(path_, std::string("truncated while reading ") + what);
  }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::uint64_t size_ = 0;
};

const json& field(const json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) fail(file, std::string("missing field \"") + key + "\"");
  return j.at(key);
}

double number(const json& j, const char* key, const std::string& file) {
  const json& v = field(j, key, file);
  if (!v.is_number()) fail(file, std::string("field \"") + key + "\" is not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(file, std::string("field \"") + key + "\" is not finite");
  return d;
}

std::uint64_t count(const json& j, const char* key, const std::string& file) {
  const json& v = field(j, key, file);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
    fail(file, std::string("field \"") + key + "\" is not a non-negative integer");
  return v.get<std::uint64_t>();
}

std::string text(const json& j, const char* key, const std::string& file) {
  const json& v = field(j, key, file);
  if (!v.is_string()) fail(file, std::string("field \"") + key + "\" is not a string");
  return v.get<std::string>();
}

glm::dvec3 read_dvec3(const json& j, const char* key, const std::string& file) {
  const json& v = field(j, key, file);
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
    fail(file, std::string("field \"") + key + "\" is not a 3-vector");
  const glm::dvec3 r(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.z))
    fail(file, std::string("field \"") + key + "\" is not finite");
  return r;
}

std::uint64_t parse_hex64(const std::string& s, const std::string& file, const char* key) {
  if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
    fail(file, std::string("field \"") + key + "\" is not a 16-digit hex checksum");
  return std::stoull(s, nullptr, 16);
}

// The checks both binary files get before their contents are read: the size the
// manifest promised, the magic, the format version; then their index (header included)
// against the manifest's checksum.
template <class Header>
Header read_header(Reader& r, const std::string& path, const json& m, const std::string& mpath,
                   const char* magic, const char* what) {
  if (r.size() != count(m, "bytes", mpath))
    fail(path, "is " + std::to_string(r.size()) + " bytes, the manifest says " +
                   std::to_string(count(m, "bytes", mpath)) + " (truncated or replaced)");
  Header h;
  r.read(&h, sizeof h, "the header");
  if (std::memcmp(h.magic, magic, 8) != 0) fail(path, std::string("is not a ") + what);
  if (h.version != std::uint32_t(kLightFieldStoreVersion))
    fail(path, "has format version " + std::to_string(h.version) + ", this build reads " +
                   std::to_string(kLightFieldStoreVersion));
  return h;
}

template <class Header>
std::vector<std::uint8_t> read_checked_index(Reader& r, const Header& h, std::uint64_t meta_bytes,
                                             const std::string& path, const json& m,
                                             const std::string& mpath, const char* what) {
  std::vector<std::uint8_t> meta(meta_bytes);
  std::memcpy(meta.data(), &h, sizeof h);
  r.read(meta.data() + sizeof h, meta_bytes - sizeof h, (std::string("the ") + what).c_str());
  if (checksum64(meta.data(), meta.size()) !=
      parse_hex64(text(m, "index_checksum", mpath), mpath, "index_checksum"))
    fail(path, std::string(what) + " checksum mismatch (corrupt)");
  return meta;
}

void read_pages(const std::string& path, const json& m, const std::string& mpath,
                PageStore& store) {
  const PageLayout& layout = store.layout();
  Reader r(path);
  const auto h = read_header<PagesHeader>(r, path, m, mpath, kPagesMagic, "light-field page file");
  if (h.page_size != layout.page_size() || h.page_count != layout.page_count())
    fail(path, "holds " + std::to_string(h.page_count) + " pages of " +
                   std::to_string(h.page_size) + " texels, the manifest's cameras make " +
                   std::to_string(layout.page_count()) + " of " +
                   std::to_string(layout.page_size()));
  const std::uint64_t page_bytes = store.page_bytes();
  const std::uint64_t meta_bytes =
      sizeof h + std::uint64_t(h.page_count) * 4u + std::uint64_t(h.stored) * 8u;
  if (h.data_offset != meta_bytes || h.stored > h.page_count ||
      r.size() != meta_bytes + std::uint64_t(h.stored) * page_bytes)
    fail(path, "header does not match the file size (truncated or corrupt)");
  const std::vector<std::uint8_t> meta =
      read_checked_index(r, h, meta_bytes, path, m, mpath, "page index");
  std::vector<std::int32_t> index(h.page_count);
  std::memcpy(index.data(), meta.data() + sizeof h, std::size_t(h.page_count) * 4u);
  std::vector<std::uint64_t> sums(h.stored);
  std::memcpy(sums.data(), meta.data() + sizeof h + std::size_t(h.page_count) * 4u,
              sums.size() * 8u);
  // Every slot used exactly once, in page order (as written).
  std::vector<PageIndex> page_of_slot(h.stored, kNoPage);
  std::uint32_t empty = 0;
  for (PageIndex p = 0; p < h.page_count; ++p) {
    const std::int32_t s = index[p];
    if (s == kEmptyPage) {
      ++empty;
    } else if (s >= 0) {
      if (std::uint32_t(s) >= h.stored || page_of_slot[std::size_t(s)] != kNoPage)
        fail(path, "page index entry of page " + std::to_string(p) + " is invalid (corrupt)");
      page_of_slot[std::size_t(s)] = p;
    } else if (s != kNotResident) {
      fail(path, "page index entry of page " + std::to_string(p) + " is invalid (corrupt)");
    }
  }
  if (empty != h.empty) fail(path, "EMPTY page count does not match its index (corrupt)");
  for (std::uint32_t s = 0; s < h.stored; ++s)
    if (page_of_slot[s] == kNoPage)
      fail(path, "stored page " + std::to_string(s) + " has no index entry (corrupt)");
  for (PageIndex p = 0; p < h.page_count; ++p)
    if (index[p] == kEmptyPage) store.put_empty(p);
  store.reserve(h.stored);
  std::vector<std::uint8_t> page(page_bytes);
  for (std::uint32_t s = 0; s < h.stored; ++s) {
    r.read(page.data(), page.size(), "page texels");
    if (checksum64(page.data(), page.size()) != sums[s]) {
      const PageId id = layout.id(page_of_slot[s]);
      fail(path, "checksum mismatch in page " + std::to_string(page_of_slot[s]) + " (camera " +
                     std::to_string(id.camera) + ", tile " + std::to_string(id.tile_x) + "," +
                     std::to_string(id.tile_y) + "): corrupt");
    }
    store.put(page_of_slot[s], page.data());
  }
}

void read_fallback(const std::string& path, const json& m, const std::string& mpath,
                   FallbackLightField& fb) {
  Reader r(path);
  const auto h =
      read_header<ImageFileHeader>(r, path, m, mpath, kFallbackMagic, "fallback light-field file");
  if (h.camera_count != fb.camera_count() || h.factor != fb.factor())
    fail(path, "holds " + std::to_string(h.camera_count) + " cameras at factor " +
                   std::to_string(h.factor) + ", the manifest says " +
                   std::to_string(fb.camera_count()) + " at " + std::to_string(fb.factor()));
  const std::uint64_t meta_bytes = sizeof h + std::uint64_t(h.camera_count) * sizeof(FallbackEntry);
  if (h.data_offset != meta_bytes || r.size() != meta_bytes + fb.bytes())
    fail(path, "header does not match the file size (truncated or corrupt)");
  const std::vector<std::uint8_t> meta =
      read_checked_index(r, h, meta_bytes, path, m, mpath, "image table");
  std::vector<FallbackEntry> entries(h.camera_count);
  std::memcpy(entries.data(), meta.data() + sizeof h, entries.size() * sizeof(FallbackEntry));
  for (std::uint32_t k = 0; k < h.camera_count; ++k) {
    const FallbackImageInfo& im = fb.info(k);
    if (entries[k].width != im.width || entries[k].height != im.height)
      fail(path, "fallback image of camera " + std::to_string(k) + " is " +
                     std::to_string(entries[k].width) + " x " + std::to_string(entries[k].height) +
                     ", its camera makes " + std::to_string(im.width) + " x " +
                     std::to_string(im.height));
    const std::size_t n = std::size_t(im.width) * im.height * 4u;
    r.read(fb.image(k), n, "fallback texels");
    if (checksum64(fb.image(k), n) != entries[k].checksum)
      fail(path,
           "checksum mismatch in the fallback image of camera " + std::to_string(k) + ": corrupt");
    if (entries[k].filled) fb.mark_filled(k);
  }
}

void read_depth(const std::string& path, const json& m, const std::string& mpath,
                const LightField& lf, DepthField& d) {
  Reader r(path);
  const auto h = read_header<ImageFileHeader>(r, path, m, mpath, kDepthMagic, "depth-layer file");
  if (h.camera_count != lf.image_count() || h.factor < 1 || h.factor > 64)
    fail(path, "holds " + std::to_string(h.camera_count) + " images at factor " +
                   std::to_string(h.factor) + ", the light field has " +
                   std::to_string(lf.image_count()) + " images");
  const std::uint32_t planes = h.reserved == 0 ? 1u : h.reserved;
  if (planes != 1 && planes != DepthField::kPlanesWithQuartiles)
    fail(path, "holds " + std::to_string(planes) + " depth planes per camera (1 or " +
                   std::to_string(DepthField::kPlanesWithQuartiles) + " expected): corrupt");
  d = DepthField(lf, h.factor, planes);
  const std::uint64_t meta_bytes = sizeof h + std::uint64_t(h.camera_count) * sizeof(DepthEntry);
  if (h.data_offset != meta_bytes || r.size() != meta_bytes + d.texels().size() * 2u)
    fail(path, "header does not match the file size (truncated or corrupt)");
  const std::vector<std::uint8_t> meta =
      read_checked_index(r, h, meta_bytes, path, m, mpath, "depth-layer table");
  std::vector<DepthEntry> entries(h.camera_count);
  std::memcpy(entries.data(), meta.data() + sizeof h, entries.size() * sizeof(DepthEntry));
  std::vector<std::uint16_t> codes;
  for (std::uint32_t k = 0; k < h.camera_count; ++k) {
    if (entries[k].width != d.width(k) || entries[k].height != d.height(k))
      fail(path, "depth layer of camera " + std::to_string(k) + " is " +
                     std::to_string(entries[k].width) + " x " + std::to_string(entries[k].height) +
                     ", its camera makes " + std::to_string(d.width(k)) + " x " +
                     std::to_string(d.height(k)));
    codes.resize(d.image_codes(k));
    r.read(codes.data(), codes.size() * 2u, "depth texels");
    if (checksum64(reinterpret_cast<const std::uint8_t*>(codes.data()), codes.size() * 2u) !=
        entries[k].checksum)
      fail(path, "checksum mismatch in the depth layer of camera " + std::to_string(k) + ": corrupt");
    try {
      d.set_codes(k, entries[k].z0, entries[k].zscale, codes.data());
    } catch (const Error& e) {
      fail(path, e.what());
    }
  }
}

bool same_box(const Box& a, const Box& b) {
  const double scale = std::max(
      {glm::length(a.lo), glm::length(a.hi), glm::length(b.lo), glm::length(b.hi), 1e-300});
  return glm::length(a.lo - b.lo) <= 1e-9 * scale && glm::length(a.hi - b.hi) <= 1e-9 * scale;
}

std::string box_text(const Box& b) {
  std::ostringstream s;
  s << "[" << b.lo.x << "," << b.lo.y << "," << b.lo.z << "]-[" << b.hi.x << "," << b.hi.y << ","
    << b.hi.z << "]";
  return s.str();
}

}  // namespace

void write_light_field_store(const std::string& dir, const LightField& lf, const PageStore& pages,
                             const FallbackLightField& fallback, const LightFieldMetadata& meta,
                             bool overwrite) {
  LFC_CHECK_MSG(!dir.empty(), "empty light-field store path");
  LFC_CHECK_MSG(pages.layout().page_count() == lf.layout().page_count() &&
                    pages.page_size() == lf.page_size(),
                "page store does not belong to this light field");
  LFC_CHECK_MSG(
      fallback.camera_count() == lf.image_count() && fallback.factor() == lf.fallback_factor(),
      "fallback light field does not belong to this light field");
  fs::path target = fs::path(dir);
  while (!target.empty() && !target.has_filename()) target = target.parent_path();  // "a/b/"
  std::error_code ec;
  const bool exists = fs::exists(target, ec);
  if (exists && !overwrite)
    throw Error(target.string() + ": light-field store exists (not overwriting)");
  if (exists && !fs::exists(target / kManifest, ec))
    throw Error(target.string() + ": exists and is not a light-field store; not replacing it");
  const std::string tmp = target.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                          std::to_string(temp_counter.fetch_add(1));
  if (!fs::create_directory(tmp, ec)) throw Error(tmp + ": cannot create folder: " + ec.message());
  try {
    std::uint64_t pages_bytes = 0, fallback_bytes = 0;
    const std::uint64_t pages_sum = write_pages(tmp + "/" + kPagesFile, pages, pages_bytes);
    const std::uint64_t fallback_sum =
        write_fallback(tmp + "/" + kFallbackFile, fallback, fallback_bytes);
    // Depth layers only when complete (a partial set is rendered again where it is used).
    const bool depth = !fallback.depth().empty() && fallback.depth().complete();
    std::uint64_t depth_bytes = 0, depth_sum = 0;
    if (depth) depth_sum = write_depth(tmp + "/" + kDepthFile, fallback.depth(), depth_bytes);
    json cams = json::array();  // the cameras (a slab's image has its camera's geometry)
    for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
      const LFCamera& c = lf.camera(k);
      cams.push_back({{"centre", vec3(c.centre)},
                      {"origin", vec3(c.origin)},
                      {"ex", vec3(c.ex)},
                      {"ey", vec3(c.ey)},
                      {"normal", vec3(c.normal)},
                      {"texel", double(c.texel)},
                      {"width", c.width},
                      {"height", c.height}});
    }
    const SurfaceU& s = lf.surface();
    json m = {
        {"format", kFormatName},
        {"format_version", kLightFieldStoreVersion},
        {"parameterization", to_string(lf.parameterization())},
        {"surface",
         {{"centre", vec3(s.centre)}, {"radius", double(s.radius)}, {"normal", vec3(s.normal)}}},
        {"volume_bounds", {{"lo", dvec3(lf.bounds().lo)}, {"hi", dvec3(lf.bounds().hi)}}},
        {"texel_size", lf.texel_size()},
        {"page_size", lf.page_size()},
        {"fallback_factor", lf.fallback_factor()},
        {"covering_radius_bound", lf.covering_radius_bound()},
        {"mean_spacing", lf.mean_spacing()},
        {"transfer_function",
         {{"id", meta.transfer_function_id}, {"hash", meta.transfer_function_hash}}},
        {"camera_count", lf.camera_count()},
        {"depth_slabs", lf.slab_count()},
        {"cameras", cams},
        {"pages",
         {{"file", kPagesFile},
          {"bytes", pages_bytes},
          {"page_count", lf.layout().page_count()},
          {"stored", pages.stored_count()},
          {"empty", pages.empty_count()},
          {"index_checksum", hex64(pages_sum)}}},
        {"fallback",
         {{"file", kFallbackFile},
          {"bytes", fallback_bytes},
          {"complete", fallback.complete()},
          {"index_checksum", hex64(fallback_sum)}}},
    };
    if (depth)
      m["depth"] = {{"file", kDepthFile},
                    {"bytes", depth_bytes},
                    {"factor", fallback.depth().factor()},
                    {"index_checksum", hex64(depth_sum)}};
    if (depth && fallback.depth().planes() > 1) m["depth"]["planes"] = fallback.depth().planes();
    const std::string text = m.dump(1) + "\n";
    Writer w(tmp + "/" + kManifest);
    w.write(text.data(), text.size());
    w.close();
    fsync_dir(tmp);
    if (!exists) {
      if (std::rename(tmp.c_str(), target.c_str()) != 0)
        throw Error(target.string() + ": cannot rename the new store into place: " + errno_text());
    } else if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(tmp, ec);  // the old store, now under the temporary name
    } else {
      // No atomic exchange (old kernel or file system): move the old store aside first.
      const std::string old = tmp + ".old";
      if (std::rename(target.c_str(), old.c_str()) != 0)
        throw Error(target.string() + ": cannot move the old store aside: " + errno_text());
      if (std::rename(tmp.c_str(), target.c_str()) != 0) {
        const std::string why = errno_text();
        std::rename(old.c_str(), target.c_str());
        throw Error(target.string() + ": cannot rename the new store into place: " + why);
      }
      fs::remove_all(old, ec);
    }
    fsync_dir(target.parent_path().empty() ? "." : target.parent_path().string());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

StoredLightField read_light_field_store(const std::string& dir,
                                        const LightFieldExpectation& expect) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error(dir + ": no light-field store here (not a folder)");
  const std::string mpath = (root / kManifest).string();
  json m;
  {
    std::ifstream in(mpath);
    if (!in) fail(mpath, "cannot open: " + errno_text());
    try {
      in >> m;
    } catch (const json::exception& e) {
      fail(mpath, std::string("is not valid JSON: ") + e.what());
    }
  }
  if (!m.is_object() || !m.contains("format") || !m["format"].is_string() ||
      m["format"] != kFormatName)
    fail(mpath, "is not a light-field store manifest");
  const std::uint64_t version = count(m, "format_version", mpath);
  if (version != std::uint64_t(kLightFieldStoreVersion))
    fail(mpath, "has format version " + std::to_string(version) + ", this build reads " +
                    std::to_string(kLightFieldStoreVersion));
  StoredLightField out;
  Parameterization kind;
  try {
    kind = parse_parameterization(text(m, "parameterization", mpath));
  } catch (const Error& e) {
    fail(mpath, e.what());
  }
  const json& sj = field(m, "surface", mpath);
  SurfaceU surface;
  surface.kind = kind;
  surface.centre = glm::vec3(read_dvec3(sj, "centre", mpath));
  surface.radius = float(number(sj, "radius", mpath));
  surface.normal = glm::vec3(read_dvec3(sj, "normal", mpath));
  const json& bj = field(m, "volume_bounds", mpath);
  Box bounds{read_dvec3(bj, "lo", mpath), read_dvec3(bj, "hi", mpath)};
  const json& tf = field(m, "transfer_function", mpath);
  out.metadata.transfer_function_id = text(tf, "id", mpath);
  out.metadata.transfer_function_hash = text(tf, "hash", mpath);
  if (expect.parameterization && *expect.parameterization != kind)
    fail(mpath, std::string("is a ") + to_string(kind) + " light field, expected " +
                    to_string(*expect.parameterization));
  if (expect.volume_bounds && !same_box(*expect.volume_bounds, bounds))
    fail(mpath, "was built for volume bounds " + box_text(bounds) + ", this volume has " +
                    box_text(*expect.volume_bounds));
  if (expect.transfer_function_hash &&
      *expect.transfer_function_hash != out.metadata.transfer_function_hash)
    fail(mpath, "was rendered with transfer function \"" + out.metadata.transfer_function_id +
                    "\" (hash " + out.metadata.transfer_function_hash +
                    "), the current one has hash " + *expect.transfer_function_hash);
  const json& cj = field(m, "cameras", mpath);
  if (!cj.is_array()) fail(mpath, "field \"cameras\" is not an array");
  if (cj.size() != count(m, "camera_count", mpath))
    fail(mpath, "lists " + std::to_string(cj.size()) + " cameras, camera_count says " +
                    std::to_string(count(m, "camera_count", mpath)));
  std::vector<LFCamera> cams;
  cams.reserve(cj.size());
  for (const json& c : cj) {
    LFCamera cam;
    cam.centre = glm::vec3(read_dvec3(c, "centre", mpath));
    cam.origin = glm::vec3(read_dvec3(c, "origin", mpath));
    cam.ex = glm::vec3(read_dvec3(c, "ex", mpath));
    cam.ey = glm::vec3(read_dvec3(c, "ey", mpath));
    cam.normal = glm::vec3(read_dvec3(c, "normal", mpath));
    cam.texel = float(number(c, "texel", mpath));
    const std::uint64_t w = count(c, "width", mpath), h = count(c, "height", mpath);
    if (w > 65536 || h > 65536) fail(mpath, "camera image size out of range");
    cam.width = std::uint32_t(w);
    cam.height = std::uint32_t(h);
    cams.push_back(cam);
  }
  const std::uint64_t page_size = count(m, "page_size", mpath);
  const std::uint64_t factor = count(m, "fallback_factor", mpath);
  if (page_size < 1 || page_size > 4096 || factor < 1 || factor > 256)
    fail(mpath, "page size or fallback factor out of range");
  const double texel = number(m, "texel_size", mpath);
  const double covering = number(m, "covering_radius_bound", mpath);
  if (covering < 0.0) fail(mpath, "covering_radius_bound is negative");
  // Stores written before depth slabs have none: whole images.
  const std::uint64_t slabs = m.contains("depth_slabs") ? count(m, "depth_slabs", mpath) : 1;
  if (slabs < 1 || slabs > kMaxDepthSlabs)
    fail(mpath, "depth_slabs " + std::to_string(slabs) + " out of range (1 to " +
                    std::to_string(kMaxDepthSlabs) + ")");
  try {
    out.light_field = LightField(kind, surface, bounds, std::move(cams), texel,
                                 std::uint32_t(page_size), std::uint32_t(factor), covering,
                                 std::uint32_t(slabs));
  } catch (const Error& e) {
    fail(mpath, std::string("describes an invalid light field: ") + e.what());
  }
  const json& pj = field(m, "pages", mpath);
  if (count(pj, "page_count", mpath) != out.light_field.layout().page_count())
    fail(mpath, "says " + std::to_string(count(pj, "page_count", mpath)) +
                    " pages, its cameras make " +
                    std::to_string(out.light_field.layout().page_count()));
  // The binary files have fixed names: a manifest cannot point outside its folder.
  if (text(pj, "file", mpath) != kPagesFile)
    fail(mpath, std::string("page file must be ") + kPagesFile);
  const json& fj = field(m, "fallback", mpath);
  if (text(fj, "file", mpath) != kFallbackFile)
    fail(mpath, std::string("fallback file must be ") + kFallbackFile);
  out.pages = PageStore(out.light_field.layout());
  read_pages((root / kPagesFile).string(), pj, mpath, out.pages);
  if (out.pages.stored_count() != count(pj, "stored", mpath) ||
      out.pages.empty_count() != count(pj, "empty", mpath))
    fail(mpath, "page counts differ from the page file");
  out.fallback = FallbackLightField(out.light_field);
  read_fallback((root / kFallbackFile).string(), fj, mpath, out.fallback);
  if (m.contains("depth")) {
    const json& dj = field(m, "depth", mpath);
    if (text(dj, "file", mpath) != kDepthFile)
      fail(mpath, std::string("depth file must be ") + kDepthFile);
    DepthField d;
    read_depth((root / kDepthFile).string(), dj, mpath, out.light_field, d);
    try {
      set_depth_ranges(d, out.light_field);
    } catch (const Error& e) {
      fail((root / kDepthFile).string(), e.what());
    }
    out.fallback.set_depth(std::move(d));
  }
  return out;
}

}  // namespace lfc::io
