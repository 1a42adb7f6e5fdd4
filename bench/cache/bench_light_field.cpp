#include "bench/cache/bench_light_field.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "bench/cache/spec_items.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

namespace lfc {

namespace {

constexpr std::uint32_t kPatterns = 16;

std::uint32_t median_width(const LightField& lf) {
  std::vector<std::uint32_t> w;
  for (const LFCamera& c : lf.cameras()) w.push_back(std::max(c.width, c.height));
  std::nth_element(w.begin(), w.begin() + std::ptrdiff_t(w.size() / 2), w.end());
  return w[w.size() / 2];
}

}  // namespace

BenchLightFieldSpec BenchLightFieldSpec::parse(const std::string& text) {
  BenchLightFieldSpec s;
  std::string rest;
  bool matched = false;
  const auto take = [&](const std::string& name, Parameterization kind) {
    if (matched || text.compare(0, name.size(), name) != 0) return;
    if (text.size() > name.size() && text[name.size()] != ':' && text[name.size()] != ',') return;
    s.parameterization = kind;
    matched = true;
    rest = text.size() > name.size() ? text.substr(name.size() + 1) : std::string();
  };
  take("spherical", Parameterization::Spherical);
  take("two-plane", Parameterization::TwoPlane);
  if (!matched)
    throw Error("benchmark light field '" + text +
                "': expected spherical:cameras=N,width=W,page=P or two-plane:...");
  const SpecItems items{"benchmark light field", text};
  items.for_each(rest, [&](const std::string& key, const std::string& value) {
    if (key == "cameras" || key == "N") {
      s.cameras = std::uint32_t(items.whole(key, value));
    } else if (key == "width" || key == "W") {
      s.width = std::uint32_t(items.whole(key, value));
    } else if (key == "page" || key == "P") {
      s.page_size = std::uint32_t(items.whole(key, value));
    } else if (key == "tile") {
      s.tile_size = std::uint32_t(items.whole(key, value));
    } else if (key == "viewport") {
      const std::size_t x = value.find('x');
      if (x == std::string::npos) items.fail("viewport must be WxH, got '" + value + "'");
      s.viewport_width = int(items.whole(key, value.substr(0, x)));
      s.viewport_height = int(items.whole(key, value.substr(x + 1)));
    } else {
      items.fail("unknown key '" + key + "' (cameras, width, page, viewport, tile)");
    }
  });
  const auto bad = [&](const std::string& why) {
    return Error("benchmark light field '" + text + "': " + why);
  };
  if (s.cameras < 1 || s.cameras > 1000000) throw bad("cameras must be 1..1000000");
  if (s.page_size < 1 || s.page_size > 4096) throw bad("page size must be 1..4096");
  if (s.width < s.page_size || s.width > 65536) throw bad("width must be page size..65536");
  if (s.viewport_width < 1 || s.viewport_height < 1 || s.viewport_width > 16384 ||
      s.viewport_height > 16384)
    throw bad("viewport must be 1..16384 on each side");
  if (s.tile_size < 1) throw bad("tile must be positive");
  return s;
}

std::string BenchLightFieldSpec::to_string() const {
  std::ostringstream s;
  s << lfc::to_string(parameterization) << ":cameras=" << cameras << ",width=" << width
    << ",page=" << page_size << ",viewport=" << viewport_width << "x" << viewport_height
    << ",tile=" << tile_size;
  return s.str();
}

PatternPageSource::PatternPageSource(const PageLayout& layout) : layout_(layout) {
  const std::size_t p = layout.page_size(), bytes = p * p * 4u;
  patterns_.resize(kPatterns * bytes);
  for (std::size_t i = 0; i < patterns_.size(); ++i)
    patterns_[i] = std::uint8_t((i * 2654435761u) >> 24);
}

void PatternPageSource::read_page(PageIndex page, std::uint8_t* dst) const {
  const std::size_t p = layout_.page_size(), bytes = p * p * 4u;
  if (page >= layout_.page_count())
    throw Error("pattern page source: page " + std::to_string(page) + " out of range");
  std::memcpy(dst, patterns_.data() + ((page * 2654435761u) >> 28) * bytes, bytes);
}

std::unique_ptr<BenchLightField> make_bench_light_field(const BenchLightFieldSpec& spec,
                                                        int page_test_threads) {
  VolumeGrid grid;
  grid.nx = grid.ny = grid.nz = 256;
  LightFieldSpec ls;
  ls.parameterization = spec.parameterization;
  ls.camera_count = spec.cameras;
  ls.viewport_width = spec.viewport_width;
  ls.viewport_height = spec.viewport_height;
  ls.page_size = spec.page_size;
  // The image side scales about inversely with the texel size (plus rounding and margins):
  // measure, rescale, and repeat a few times until the median side is W within 1 %.
  LightField lf = build_light_field(grid, ls);
  for (int i = 0; i < 4; ++i) {
    const double side = double(median_width(lf));
    if (std::abs(side - spec.width) <= 0.01 * spec.width) break;
    ls.texel_size = lf.texel_size() * side / double(spec.width);
    lf = build_light_field(grid, ls);
  }
  auto out = std::make_unique<BenchLightField>();
  out->spec = spec;
  out->light_field = std::move(lf);
  if (out->light_field.layout().page_count() == 0)
    throw Error("benchmark light field " + spec.to_string() + " has no pages");
  out->query = std::make_unique<LightFieldPageQuery>(out->light_field, spec.viewport_width,
                                                     spec.viewport_height, spec.tile_size,
                                                     page_test_threads);
  out->source = std::make_unique<PatternPageSource>(out->light_field.layout());
  return out;
}

RayContributionMeter::RayContributionMeter(const LightField& lf, int width, int height, int threads)
    : lf_(lf), width_(width), height_(height), threads_(threads) {
  LFC_CHECK_MSG(width > 0 && height > 0, "meter viewport " << width << " x " << height);
  zero_page_.assign(std::size_t(lf.page_size()) * lf.page_size() * 4u, 0);
}

double RayContributionMeter::measure(const ViewParams& view, const PageCache& cache,
                                     const CacheFrameDriver&) {
  const std::vector<std::int32_t>& t = cache.index_table();
  LFC_CHECK_MSG(t.size() == lf_.layout().page_count(), "meter: cache and light field differ");
  table_.resize(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) table_[i] = t[i] >= 0 ? 0 : t[i];
  const PageTableView table{table_.data(), zero_page_.data(), lf_.page_size()};
  CpuRenderOptions opt;
  opt.threads = threads_;
  LightFieldFrame frame;
  render_view_cpu(lf_, view, width_, height_, table, FallbackView{}, frame, 16, opt);
  return frame.missing_fraction();
}

}  // namespace lfc
