#include "vtklfc/core/lightfield/page_layout.h"

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc {

TEST(PageLayout, NumbersPagesCameraByCameraRowMajor) {
  const PageLayout layout({100, 64, 1}, {50, 64, 1}, 32);
  ASSERT_EQ(layout.camera_count(), 3u);
  EXPECT_EQ(layout.camera(0).tiles_x, 4u);
  EXPECT_EQ(layout.camera(0).tiles_y, 2u);
  EXPECT_EQ(layout.camera(1).first_page, 8u);
  EXPECT_EQ(layout.camera(2).first_page, 12u);
  EXPECT_EQ(layout.page_count(), 13u);
  for (PageIndex p = 0; p < layout.page_count(); ++p) EXPECT_EQ(layout.index(layout.id(p)), p);
  const PageId id = layout.id(6);
  EXPECT_EQ(id.camera, 0u);
  EXPECT_EQ(id.tile_x, 2u);
  EXPECT_EQ(id.tile_y, 1u);
  EXPECT_EQ(layout.view().page_of_texel(0, 99, 49), 7u);
}

TEST(PageLayout, TexelRectIsClippedToTheImage) {
  const PageLayout layout({100}, {50}, 32);
  std::uint32_t x0, y0, x1, y1;
  layout.texel_rect(7, x0, y0, x1, y1);
  EXPECT_EQ(x0, 96u);
  EXPECT_EQ(x1, 100u);
  EXPECT_EQ(y0, 32u);
  EXPECT_EQ(y1, 50u);
}

TEST(PageLayout, CamerasWithoutPagesAreSkipped) {
  const PageLayout layout({32, 0, 32}, {32, 0, 32}, 32);
  EXPECT_EQ(layout.page_count(), 2u);
  EXPECT_EQ(layout.id(1).camera, 2u);
  EXPECT_THROW(layout.id(2), Error);
}

}  // namespace lfc
