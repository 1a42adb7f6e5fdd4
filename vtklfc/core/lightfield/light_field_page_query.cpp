#include "vtklfc/core/lightfield/light_field_page_query.h"

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfc {

LightFieldPageQuery::LightFieldPageQuery(const LightField& lf, int width, int height,
                                         std::uint32_t tile_size)
    : lf_(lf), width_(width), height_(height), tile_size_(tile_size) {
  LFC_CHECK_MSG(width > 0 && height > 0, "viewport " << width << " x " << height);
  LFC_CHECK_MSG(tile_size >= 1, "tile size " << tile_size);
}

void LightFieldPageQuery::pages_for_view(const ViewParams& view,
                                         std::vector<PageIndex>& out) const {
  thread_local PageTester tester;
  tester.run(lf_, make_render_params(view, lf_, width_, height_), tile_size_, out);
}

}  // namespace lfc
