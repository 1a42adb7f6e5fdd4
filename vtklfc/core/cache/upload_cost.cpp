#include "vtklfc/core/cache/upload_cost.h"

#include <cmath>
#include <cstdio>

#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/error.h"

namespace lfc {

UploadCostModel UploadCostModel::parse(const std::string& text) {
  const std::string what = "upload cost '" + text + "': ";
  if (text == "cpu") return {};
  if (text == "pcie") return {3.0, 55.0};
  if (text.rfind("pcie:", 0) == 0) {
    const std::string rest = text.substr(5);
    const std::size_t comma = rest.find(',');
    if (comma == std::string::npos) throw Error(what + "expected pcie:GBPS,LATENCY_US");
    UploadCostModel m;
    m.gbps = parse_decimal(rest.substr(0, comma), what + "bandwidth");
    m.latency_us = parse_decimal(rest.substr(comma + 1), what + "latency");
    if (!(m.gbps > 0.0) || m.gbps > 1e4) throw Error(what + "bandwidth must be in (0, 10000] GB/s");
    if (m.latency_us < 0.0 || m.latency_us > 1e6)
      throw Error(what + "latency must be in [0, 10^6] us");
    return m;
  }
  throw Error(what + "expected cpu, pcie or pcie:GBPS,LATENCY_US");
}

double UploadCostModel::batch_ms(std::size_t pages, std::uint64_t page_bytes) const {
  if (!modelled() || pages == 0) return 0.0;
  return latency_us * 1e-3 + double(pages) * double(page_bytes) / (gbps * 1e6);
}

std::string UploadCostModel::to_string() const {
  if (!modelled()) return "cpu";
  char buf[64];
  std::snprintf(buf, sizeof buf, "pcie:%g,%g", gbps, latency_us);
  return buf;
}

}  // namespace lfc
