#include "vtklfc/core/lightfield/page_ray_weights.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

#include "lf_test_scene.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_table.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

namespace lfc {
namespace {

using testing::RenderedLightField;

constexpr int kWidth = 40, kHeight = 30;
constexpr std::uint32_t kTile = 16;

RenderedLightField disc_light_field(std::uint32_t slabs) {
  RenderedLightField r;
  r.lf = testing::cube_light_field(Parameterization::Spherical, 50, 0.9, 8);
  if (slabs > 1) r.lf = r.lf.with_slabs(slabs);
  testing::DiscScene scene;
  scene.centre = r.lf.bounds().center();
  scene.radius = 0.45 * std::min(r.lf.bounds().size().x, r.lf.bounds().size().y);
  scene.period = 10.0;
  testing::render_all(r, scene);
  return r;
}

LightFieldFrame render_with(const RenderedLightField& r, const ViewParams& v,
                            const std::vector<std::int32_t>& slots) {
  const PageTableView table{slots.data(), r.store.slot_data().data(), r.lf.page_size()};
  LightFieldFrame frame;
  render_view_cpu(r.lf, v, kWidth, kHeight, table, r.fallback.view(), frame, kTile);
  return frame;
}

// Ground truth of the weights: with one image's pages all absent, a frame misses exactly the
// weight of the contributions that read that image (every tap of a sample lies in its own
// image; with depth slabs a contribution misses when any of its slabs does, and each slab's
// sample carries the contribution's weight). So the weights page_ray_weights credits to an
// image's pages, sampled at every pixel, sum to that frame's missing weight; and without
// slabs every page's weight together is the frame's required weight.
TEST(PageRayWeights, AnImagesPagesCarryTheWeightItsAbsenceMisses) {
  std::mt19937 rng(5);
  for (const std::uint32_t slabs : {1u, 2u}) {
    const RenderedLightField r = disc_light_field(slabs);
    std::vector<PageIndex> pages(r.lf.layout().page_count());
    std::iota(pages.begin(), pages.end(), PageIndex(0));
    int images_checked = 0;
    for (int view = 0; view < 12; ++view) {
      ViewParams v = testing::random_view(rng);
      v.distance = 4.0 + 2.0 * std::uniform_real_distribution<double>(0, 1)(rng);
      v.focus = 0.0;
      std::vector<float> weights;
      page_ray_weights(r.lf, v, kWidth, kHeight, kTile, pages, weights, kWidth * kHeight);
      ASSERT_EQ(weights.size(), pages.size());
      std::vector<double> per_image(r.lf.image_count(), 0.0);
      for (std::size_t i = 0; i < pages.size(); ++i)
        per_image[r.lf.layout().camera_of(pages[i])] += weights[i];
      const LightFieldFrame all = render_with(r, v, r.store.slots());
      ASSERT_EQ(all.weight_missing, 0.0);
      if (slabs == 1) {
        const double total = std::accumulate(per_image.begin(), per_image.end(), 0.0);
        EXPECT_NEAR(total, all.weight_required, 1e-4 * all.weight_required + 1e-3) << view;
      }
      // The two heaviest images and one random image.
      std::vector<std::uint32_t> order(per_image.size());
      std::iota(order.begin(), order.end(), 0u);
      std::sort(order.begin(), order.end(),
                [&](std::uint32_t a, std::uint32_t b) { return per_image[a] > per_image[b]; });
      const std::uint32_t other =
          std::uniform_int_distribution<std::uint32_t>(0, r.lf.image_count() - 1)(rng);
      for (const std::uint32_t j : {order[0], order[1], other}) {
        std::vector<std::int32_t> slots = r.store.slots();
        for (std::size_t p = 0; p < slots.size(); ++p)
          if (r.lf.layout().camera_of(PageIndex(p)) == j) slots[p] = kNotResident;
        const LightFieldFrame without = render_with(r, v, slots);
        EXPECT_NEAR(per_image[j], without.weight_missing, 1e-4 * without.weight_missing + 1e-3)
            << slabs << " slabs, view " << view << ", image " << j << " of "
            << r.lf.image_count() << ", aperture " << v.aperture;
        images_checked += without.weight_missing > 1.0;
      }
    }
    std::printf("%u slab(s): %d images with weight checked\n", slabs, images_checked);
    EXPECT_GT(images_checked, 12);
  }
}

}  // namespace
}  // namespace lfc
