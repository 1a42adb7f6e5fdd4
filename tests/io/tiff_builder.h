// Test helper: writes small classic TIFFs byte by byte, without libtiff, so tests can make
// layouts libtiff's writer will not (ImageJ's ">4 GB" single-IFD files with planes stored
// back to back, OME descriptions, declared sizes far beyond the data) and check the reader
// against an encoder that shares no code with it. Uncompressed, one strip per page.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace lfc::io::testing {

struct BuilderPage {
  std::uint32_t width = 1, height = 1;
  std::uint16_t bits = 8, samples = 1, sample_format = 1, photometric = 1;
  std::string description;         ///< ImageDescription (empty: none)
  std::vector<std::uint8_t> data;  ///< stored samples in host order (swapped for big-endian)
  double x_resolution = 0.0;       ///< pixels per unit (0: no resolution tags)
  /// Lie about the strip: byte count written in the IFD (0: data.size()).
  std::uint32_t declared_bytes = 0;
};

class TiffBuilder {
 public:
  explicit TiffBuilder(bool big_endian = false) : be_(big_endian) {}

  /// Layout: header, every IFD (with its arrays), then each page's data in order, then
  /// `trailing` bytes (for ImageJ's contiguous planes after the first).
  std::vector<std::uint8_t> build(const std::vector<BuilderPage>& pages,
                                  const std::vector<std::uint8_t>& trailing = {}) {
    // Byte order mark, pushed one by one (GCC 12 misreports a range insert into a cleared
    // vector as an overflow).
    out_.clear();
    out_.push_back(be_ ? 'M' : 'I');
    out_.push_back(be_ ? 'M' : 'I');
    put16(42);
    put32(8);
    // First pass: sizes of IFDs and their external values.
    std::vector<std::uint32_t> ifd_at(pages.size()), data_at(pages.size());
    std::uint32_t pos = 8;
    for (std::size_t i = 0; i < pages.size(); ++i) {
      ifd_at[i] = pos;
      pos += ifd_size(pages[i]);
    }
    for (std::size_t i = 0; i < pages.size(); ++i) {
      data_at[i] = pos;
      pos += std::uint32_t(pages[i].data.size());
    }
    for (std::size_t i = 0; i < pages.size(); ++i)
      write_ifd(pages[i], ifd_at[i], data_at[i], i + 1 < pages.size() ? ifd_at[i + 1] : 0);
    for (const auto& p : pages) put_data(p);
    out_.insert(out_.end(), trailing.begin(), trailing.end());
    return out_;
  }

  /// Stored form of host-order samples of `bits` (byte-swapped for big-endian files).
  std::vector<std::uint8_t> stored(std::vector<std::uint8_t> host, int bits) const {
    if (be_ && (bits == 16 || bits == 32)) {
      const std::size_t w = std::size_t(bits / 8);
      for (std::size_t i = 0; i + w <= host.size(); i += w)
        for (std::size_t a = 0, b = w - 1; a < b; ++a, --b) std::swap(host[i + a], host[i + b]);
    }
    return host;
  }

  static void save(const std::string& path, const std::vector<std::uint8_t>& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }

 private:
  struct Entry {
    std::uint16_t tag, type;
    std::uint32_t count;
    std::vector<std::uint8_t> value;  // already in file byte order
  };

  std::vector<std::uint8_t> enc16(std::uint16_t v) const {
    return be_ ? std::vector<std::uint8_t>{std::uint8_t(v >> 8), std::uint8_t(v)}
               : std::vector<std::uint8_t>{std::uint8_t(v), std::uint8_t(v >> 8)};
  }
  std::vector<std::uint8_t> enc32(std::uint32_t v) const {
    std::vector<std::uint8_t> b(4);
    for (int i = 0; i < 4; ++i) b[std::size_t(be_ ? 3 - i : i)] = std::uint8_t(v >> (8 * i));
    return b;
  }

  std::vector<Entry> entries(const BuilderPage& p, std::uint32_t data_at) const {
    std::vector<Entry> e;
    auto shorts = [&](std::uint16_t tag, std::uint16_t v, std::uint32_t n) {
      std::vector<std::uint8_t> b;
      for (std::uint32_t i = 0; i < n; ++i) {
        auto x = enc16(v);
        b.insert(b.end(), x.begin(), x.end());
      }
      e.push_back({tag, 3, n, b});
    };
    auto lng = [&](std::uint16_t tag, std::uint32_t v) { e.push_back({tag, 4, 1, enc32(v)}); };
    lng(256, p.width);
    lng(257, p.height);
    shorts(258, p.bits, p.samples);
    shorts(259, 1, 1);
    shorts(262, p.photometric, 1);
    if (!p.description.empty()) {
      std::vector<std::uint8_t> s(p.description.begin(), p.description.end());
      s.push_back(0);
      e.push_back({270, 2, std::uint32_t(s.size()), s});
    }
    lng(273, data_at);
    shorts(277, p.samples, 1);
    lng(278, p.height);
    lng(279, p.declared_bytes ? p.declared_bytes : std::uint32_t(p.data.size()));
    if (p.x_resolution > 0) {
      const std::uint32_t num = std::uint32_t(p.x_resolution * 1000000.0 + 0.5), den = 1000000;
      std::vector<std::uint8_t> r = enc32(num), d = enc32(den);
      r.insert(r.end(), d.begin(), d.end());
      e.push_back({282, 5, 1, r});
      e.push_back({283, 5, 1, r});
      shorts(296, 1, 1);
    }
    shorts(339, p.sample_format, p.samples);
    return e;
  }

  static std::uint32_t external_bytes(const std::vector<Entry>& es) {
    std::uint32_t n = 0;
    for (const auto& e : es)
      if (e.value.size() > 4) n += std::uint32_t(e.value.size() + (e.value.size() & 1));
    return n;
  }

  std::uint32_t ifd_size(const BuilderPage& p) const {
    const auto es = entries(p, 0);
    return 2 + 12 * std::uint32_t(es.size()) + 4 + external_bytes(es);
  }

  void write_ifd(const BuilderPage& p, std::uint32_t at, std::uint32_t data_at,
                 std::uint32_t next) {
    const auto es = entries(p, data_at);
    std::uint32_t ext = at + 2 + 12 * std::uint32_t(es.size()) + 4;
    put16(std::uint16_t(es.size()));
    std::vector<std::uint8_t> external;
    for (const auto& e : es) {
      put16(e.tag);
      put16(e.type);
      put32(e.count);
      if (e.value.size() <= 4) {
        std::vector<std::uint8_t> v = e.value;
        v.resize(4, 0);
        out_.insert(out_.end(), v.begin(), v.end());
      } else {
        put32(ext + std::uint32_t(external.size()));
        external.insert(external.end(), e.value.begin(), e.value.end());
        if (e.value.size() & 1) external.push_back(0);
      }
    }
    put32(next);
    out_.insert(out_.end(), external.begin(), external.end());
  }

  void put_data(const BuilderPage& p) { out_.insert(out_.end(), p.data.begin(), p.data.end()); }
  void put16(std::uint16_t v) {
    auto b = enc16(v);
    out_.insert(out_.end(), b.begin(), b.end());
  }
  void put32(std::uint32_t v) {
    auto b = enc32(v);
    out_.insert(out_.end(), b.begin(), b.end());
  }

  bool be_;
  std::vector<std::uint8_t> out_;
};

}  // namespace lfc::io::testing
