// Light fields for the strategy benchmark without pixels: the real camera geometry of
// core/lightfield (Fibonacci sphere or two-plane grid around a cube volume) sized by
// camera count N, image side W and page size P, so that page testing (LightFieldPageQuery)
// and the missing ray contribution (ray sampling weights) are the product's own, at
// millions of pages. Page texels come from a pattern source (real memcpy cost); no page is
// EMPTY, since no volume is rendered.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/cache/strategy_bench.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"

namespace lfc {

struct BenchLightFieldSpec {
  Parameterization parameterization = Parameterization::Spherical;
  std::uint32_t cameras = 1000;  ///< N (two-plane: rounded to a square grid)
  std::uint32_t width = 1024;    ///< W: texels across a typical camera image
  std::uint32_t page_size = 64;  ///< P
  int viewport_width = 320;      ///< rendering viewport of page testing and the meter
  int viewport_height = 180;
  std::uint32_t tile_size = 64;  ///< page-testing tile (pixels); any size is conservative

  /// "spherical:cameras=N,width=W,page=P[,viewport=WxH][,tile=T]" or "two-plane:...".
  /// Throws lfc::Error naming the bad part.
  static BenchLightFieldSpec parse(const std::string& text);
  std::string to_string() const;
};

/// Pages of P*P RGBA8 copied from a few prepared pattern pages: what a page store read
/// costs, without a page store.
class PatternPageSource : public PageSource {
 public:
  explicit PatternPageSource(const PageLayout& layout);
  const PageLayout& layout() const override { return layout_; }
  bool page_is_empty(PageIndex) const override { return false; }
  void read_page(PageIndex page, std::uint8_t* dst) const override;

 private:
  const PageLayout& layout_;
  std::vector<std::uint8_t> patterns_;
};

/// A benchmark light field: geometry, its page query and a texel source.
struct BenchLightField {
  LightField light_field;
  std::unique_ptr<LightFieldPageQuery> query;
  std::unique_ptr<PatternPageSource> source;
  BenchLightFieldSpec spec;
};

/// Builds the geometry around a 256^3 unit-spacing cube with the texel size chosen so the
/// median camera image is about W texels across. Throws lfc::Error for impossible specs.
/// page_test_threads: the query's threads for batches (LightFieldPageQuery; 0 = auto).
std::unique_ptr<BenchLightField> make_bench_light_field(const BenchLightFieldSpec& spec,
                                                        int page_test_threads = 0);

/// Missing ray contribution (DESIGN.md §3) by ray sampling the view at the light field's
/// viewport against the cache's committed index table: sum of the weights of rays whose
/// full-resolution page is not resident over the sum of all required weights. Texel
/// values do not matter for it, so the table is read with every slot mapped to one
/// zero page (works with or without a slot pool).
class RayContributionMeter : public DegradationMeter {
 public:
  RayContributionMeter(const LightField& lf, int width, int height, int threads = 0);
  const char* metric_name() const override { return "missing_ray_contribution"; }
  double measure(const ViewParams& view, const PageCache& cache,
                 const CacheFrameDriver& driver) override;

 private:
  const LightField& lf_;
  int width_, height_, threads_;
  std::vector<std::int32_t> table_;
  std::vector<std::uint8_t> zero_page_;
};

}  // namespace lfc
