// What an upload costs on the backend a time budget is meant for (DESIGN.md §4: a
// wall-clock budget charges a strategy its own work and its uploads). On the CPU backend
// an upload is the memcpy into the slot pool, and the clock measures it. On the CUDA
// backend the page also crosses PCIe: `pcie` keeps the measured host copy (the staging
// copy a device upload makes too) and adds, per batch of pages copied together, a
// latency and the bytes over a bandwidth, so a CPU-only machine can study the budget a
// GPU frame would have. The device measures the real cost (lfcvr bench strategies
// --backend cuda).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace lfc {

struct UploadCostModel {
  /// Added per batch (one host-to-device copy), microseconds; 0 with no bandwidth: none.
  double latency_us = 0.0;
  /// Host-to-device bandwidth, GB/s (10^9 bytes); 0: no modelled transfer (the CPU backend).
  double gbps = 0.0;

  /// "cpu" (measured memcpy only), "pcie" (H200-measured defaults: 3 us + 55 GB/s, which
  /// gives 6.6 us for one 200 KB copy and 76 us for 4 MB, as BUILD-NOTES.md measured), or
  /// "pcie:GBPS,LATENCY_US". Throws lfc::Error naming the text otherwise.
  static UploadCostModel parse(const std::string& text);
  bool modelled() const { return gbps > 0.0; }
  /// Modelled milliseconds of one batch of `pages` pages of `page_bytes` bytes (0 for cpu).
  double batch_ms(std::size_t pages, std::uint64_t page_bytes) const;
  std::string to_string() const;
};

}  // namespace lfc
