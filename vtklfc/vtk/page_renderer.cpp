#include "vtklfc/vtk/page_renderer.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <unordered_set>

#include "vtklfc/core/error.h"

namespace lfc::scene {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool same_layout(const PageLayout& a, const PageLayout& b) {
  if (a.page_size() != b.page_size() || a.page_count() != b.page_count() ||
      a.camera_count() != b.camera_count())
    return false;
  for (std::uint32_t k = 0; k < a.camera_count(); ++k)
    if (a.camera(k).width != b.camera(k).width || a.camera(k).height != b.camera(k).height)
      return false;
  return true;
}

// Copies texels [x0, x1) x [y0, y1) of `src` (whose texel (0, 0) is image texel (sx, sy))
// to `dst` at image texel positions (dst's texel (0, 0) is image texel (dx, dy)).
void blit(const ImageRGBA8& src, std::uint32_t sx, std::uint32_t sy, ImageRGBA8& dst,
          std::uint32_t dx, std::uint32_t dy, std::uint32_t x0, std::uint32_t y0, std::uint32_t x1,
          std::uint32_t y1) {
  for (std::uint32_t y = y0; y < y1; ++y)
    std::memcpy(dst.at(int(x0 - dx), int(y - dy)), src.at(int(x0 - sx), int(y - sy)),
                std::size_t(x1 - x0) * 4u);
}

}  // namespace

PageRenderResult& PageRenderResult::operator+=(const PageRenderResult& o) {
  pages += o.pages;
  stored += o.stored;
  empty += o.empty;
  renders += o.renders;
  texels += o.texels;
  seconds += o.seconds;
  render_seconds += o.render_seconds;
  cancelled = cancelled || o.cancelled;
  return *this;
}

PageRenderer::PageRenderer(std::shared_ptr<VolumeScene> scene, const LightField& lf,
                           MapperKind mapper, const PageRenderOptions& options)
    : lf_(lf), options_(options), renderer_(std::move(scene), mapper) {
  LFC_CHECK_MSG(lf.camera_count() > 0, "page renderer: light field without cameras");
  LFC_CHECK_MSG(options.max_render_side >= 1 && options.max_render_side <= kMaxRenderSize,
                "page renderer: max render side " << options.max_render_side << " (1 to "
                                                  << kMaxRenderSize << ")");
  LFC_CHECK_MSG(options.min_fill >= 0.0 && options.min_fill <= 1.0,
                "page renderer: min fill " << options.min_fill << " (0 to 1)");
  LFC_CHECK_MSG(lf.page_size() <= std::uint32_t(kMaxRenderSize),
                "page renderer: page size " << lf.page_size() << " above the largest render side "
                                            << kMaxRenderSize);
}

ImageRGBA8 PageRenderer::render_rect(std::uint32_t k, const LFCamera& cam, std::uint32_t x0,
                                     std::uint32_t y0,
                                     std::uint32_t x1, std::uint32_t y1, PageRenderResult& stats) {
  x1 = std::min(x1, cam.width);
  y1 = std::min(y1, cam.height);
  LFC_CHECK_MSG(x0 < x1 && y0 < y1, "page renderer: empty texel rectangle ["
                                        << x0 << ", " << x1 << ") x [" << y0 << ", " << y1 << ")");
  const TexelRect rect{int(x0), int(y0), int(x1), int(y1)};
  // A slab light field's image k is one slab of its camera; otherwise the options say.
  const DepthSlab slab = lf_.slab_count() > 1 ? lf_.slab_of_image(k) : options_.slab;
  OffscreenRenderer& r = slab.whole() ? renderer_ : clipped_renderer();
  // A slab's bounding planes (each keeping the side toward the slab) for this render only:
  // the renderer also serves unclipped frames, so they go again even when the render throws.
  struct SlabClip {
    OffscreenRenderer& r;
    ~SlabClip() { r.set_clip_planes({}); }
  } clip{r};
  if (!slab.whole()) {
    double near, far;
    slab_depths(cam, lf_.bounds(), slab, near, far);
    const glm::dvec3 u(cam.centre), n(cam.normal);
    std::vector<ClipPlane> planes;
    if (near > -1e299) planes.push_back({u + near * n, n});
    if (far < 1e299) planes.push_back({u + far * n, -n});
    r.set_clip_planes(std::move(planes));
  }
  ImageRGBA8 img = r.render(from_lf_camera(cam), rect, options_.quality);
  stats.renders += 1;
  stats.texels += std::uint64_t(rect.width()) * std::uint64_t(rect.height());
  stats.render_seconds += r.last_render_seconds();
  return img;
}

bool PageRenderer::texels_independent_of_window() const {
  return renderer_.mapper() == MapperKind::Gpu && lf_.slab_count() == 1 && options_.slab.whole();
}

OffscreenRenderer& PageRenderer::clipped_renderer() {
  if (renderer_.mapper() == MapperKind::Cpu) return renderer_;
  if (!cpu_for_slabs_)
    cpu_for_slabs_ = std::make_unique<OffscreenRenderer>(renderer_.shared_scene(), MapperKind::Cpu);
  return *cpu_for_slabs_;
}

ImageRGBA8 PageRenderer::render_texels(std::uint32_t k, std::uint32_t x0, std::uint32_t y0,
                                       std::uint32_t x1, std::uint32_t y1) {
  LFC_CHECK_MSG(k < lf_.image_count(), "image " << k << " of " << lf_.image_count());
  PageRenderResult unused;
  return render_rect(k, lf_.camera(k), x0, y0, x1, y1, unused);
}

PageRenderResult PageRenderer::render_page_rows(PageIndex p, std::uint32_t y0, std::uint32_t y1,
                                                std::uint8_t* texels) {
  const PageLayout& layout = lf_.layout();
  const std::uint32_t P = layout.page_size();
  LFC_CHECK_MSG(p < layout.page_count(), "page renderer: page " << p << " of " << layout.page_count());
  LFC_CHECK_MSG(y0 < y1 && y1 <= P, "page renderer: rows [" << y0 << ", " << y1 << ") of a page of " << P);
  std::uint32_t x0, ty0, x1, ty1;
  layout.texel_rect(p, x0, ty0, x1, ty1);
  PageRenderResult res;
  const std::uint32_t r0 = ty0 + y0, r1 = std::min(ty0 + y1, ty1);
  if (r0 >= r1) return res;  // below the image: nothing to render
  const auto t0 = Clock::now();
  const ImageRGBA8 img = render_rect(layout.camera_of(p), lf_.camera(layout.camera_of(p)), x0, r0,
                                     x1, r1, res);
  for (std::uint32_t y = r0; y < r1; ++y)
    std::memcpy(texels + std::size_t(y - ty0) * P * 4u, img.at(0, int(y - r0)),
                std::size_t(x1 - x0) * 4u);
  res.seconds = since(t0);
  return res;
}

namespace {

// Renders all of `cam`'s image in tiles of at most `side` texels (a multiple of `align`).
template <typename RenderFn>
ImageRGBA8 render_tiled(const LFCamera& cam, std::uint32_t side, std::uint32_t align,
                        RenderFn&& render) {
  const std::uint32_t step = std::max(align, side / align * align);
  ImageRGBA8 out(int(cam.width), int(cam.height));
  for (std::uint32_t y0 = 0; y0 < cam.height; y0 += step)
    for (std::uint32_t x0 = 0; x0 < cam.width; x0 += step) {
      const std::uint32_t x1 = std::min(cam.width, x0 + step), y1 = std::min(cam.height, y0 + step);
      const ImageRGBA8 tile = render(x0, y0, x1, y1);
      blit(tile, x0, y0, out, 0, 0, x0, y0, x1, y1);
    }
  return out;
}

}  // namespace

ImageRGBA8 PageRenderer::render_camera_image(std::uint32_t k) {
  LFC_CHECK_MSG(k < lf_.image_count(), "image " << k << " of " << lf_.image_count());
  const LFCamera& cam = lf_.camera(k);
  PageRenderResult unused;
  return render_tiled(cam, std::uint32_t(options_.max_render_side), lf_.page_size(),
                      [&](std::uint32_t x0, std::uint32_t y0, std::uint32_t x1, std::uint32_t y1) {
                        return render_rect(k, cam, x0, y0, x1, y1, unused);
                      });
}

ImageRGBA8 PageRenderer::render_fallback_image(std::uint32_t k) {
  LFC_CHECK_MSG(k < lf_.image_count(), "image " << k << " of " << lf_.image_count());
  const LFCamera cam = lf_.fallback_camera(k);
  PageRenderResult unused;
  return render_tiled(cam, std::uint32_t(options_.max_render_side), 1,
                      [&](std::uint32_t x0, std::uint32_t y0, std::uint32_t x1, std::uint32_t y1) {
                        return render_rect(k, cam, x0, y0, x1, y1, unused);
                      });
}

ImageRGBA8 PageRenderer::render_fallback_rows(std::uint32_t k, std::uint32_t y0, std::uint32_t y1) {
  LFC_CHECK_MSG(k < lf_.image_count(), "image " << k << " of " << lf_.image_count());
  const LFCamera cam = lf_.fallback_camera(k);
  LFC_CHECK_MSG(y0 < y1 && y1 <= cam.height,
                "page renderer: rows [" << y0 << ", " << y1 << ") of a fallback image of " << cam.height);
  PageRenderResult unused;
  return render_rect(k, cam, 0, y0, cam.width, y1, unused);
}

PageRenderResult PageRenderer::render_pages(const std::vector<PageIndex>& pages_in,
                                            PageStore& store, const PageProgressFn& progress) {
  const PageLayout& layout = lf_.layout();
  LFC_CHECK_MSG(same_layout(store.layout(), layout),
                "page renderer: the page store does not have the light field's layout");
  // Duplicates rendered once, at their first position.
  std::vector<PageIndex> pages;
  pages.reserve(pages_in.size());
  {
    std::unordered_set<PageIndex> seen;
    seen.reserve(pages_in.size() * 2);
    for (PageIndex p : pages_in) {
      LFC_CHECK_MSG(p < layout.page_count(),
                    "page renderer: page " << p << " of " << layout.page_count());
      if (seen.insert(p).second) pages.push_back(p);
    }
  }

  const auto t0 = Clock::now();
  PageRenderResult res;
  PageRenderProgress prog;
  prog.pages_total = pages.size();
  const std::uint32_t P = layout.page_size();
  const std::uint32_t block_tiles =
      std::max<std::uint32_t>(1, std::uint32_t(options_.max_render_side) / P);
  std::vector<std::uint8_t> page(store.page_bytes());

  // Cuts the requested pages `tiles` out of `img` (texel (0, 0) = image texel (rx, ry)).
  auto store_pages = [&](const ImageRGBA8& img, std::uint32_t rx, std::uint32_t ry,
                         const std::vector<PageIndex>& which) {
    for (PageIndex p : which) {
      std::uint32_t x0, y0, x1, y1;
      layout.texel_rect(p, x0, y0, x1, y1);
      std::memset(page.data(), 0, page.size());
      for (std::uint32_t y = y0; y < y1; ++y)
        std::memcpy(page.data() + std::size_t(y - y0) * P * 4u, img.at(int(x0 - rx), int(y - ry)),
                    std::size_t(x1 - x0) * 4u);
      store.put(p, page.data());
      if (store.state(p) == PageState::Empty)
        ++res.empty;
      else
        ++res.stored;
      ++res.pages;
    }
  };
  auto report = [&]() -> bool {
    prog.pages_done = res.pages;
    prog.seconds = since(t0);
    if (progress && !progress(prog)) {
      res.cancelled = true;
      return false;
    }
    return true;
  };

  std::size_t i = 0;
  std::vector<PageIndex> run, block, one(1);
  while (i < pages.size()) {
    // A run of consecutive pages of one camera.
    const std::uint32_t k = layout.camera_of(pages[i]);
    run.clear();
    while (i < pages.size() && layout.camera_of(pages[i]) == k) run.push_back(pages[i++]);
    const LFCamera& cam = lf_.camera(k);
    const CameraPages& cp = layout.camera(k);

    // Blocks of block_tiles x block_tiles pages, taken in the order of their first page.
    std::vector<std::uint64_t> block_order;
    for (PageIndex p : run) {
      const PageId id = layout.id(p);
      const std::uint64_t b =
          std::uint64_t(id.tile_y / block_tiles) * ((cp.tiles_x + block_tiles - 1) / block_tiles) +
          id.tile_x / block_tiles;
      if (std::find(block_order.begin(), block_order.end(), b) == block_order.end())
        block_order.push_back(b);
    }
    const std::uint64_t blocks_x = (cp.tiles_x + block_tiles - 1) / block_tiles;
    for (std::uint64_t b : block_order) {
      block.clear();
      std::uint32_t tx0 = ~0u, ty0 = ~0u, tx1 = 0, ty1 = 0;
      for (PageIndex p : run) {
        const PageId id = layout.id(p);
        if (std::uint64_t(id.tile_y / block_tiles) * blocks_x + id.tile_x / block_tiles != b)
          continue;
        block.push_back(p);
        tx0 = std::min(tx0, id.tile_x);
        ty0 = std::min(ty0, id.tile_y);
        tx1 = std::max(tx1, id.tile_x + 1);
        ty1 = std::max(ty1, id.tile_y + 1);
      }
      const double fill = double(block.size()) / double(std::uint64_t(tx1 - tx0) * (ty1 - ty0));
      if (fill >= options_.min_fill) {
        // One render of the pages' bounding rectangle.
        const ImageRGBA8 img = render_rect(k, cam, tx0 * P, ty0 * P, tx1 * P, ty1 * P, res);
        store_pages(img, tx0 * P, ty0 * P, block);
        if (!report()) return res.seconds = since(t0), res;
      } else {
        for (PageIndex p : block) {
          std::uint32_t x0, y0, x1, y1;
          layout.texel_rect(p, x0, y0, x1, y1);
          const ImageRGBA8 img = render_rect(k, cam, x0, y0, x1, y1, res);
          one[0] = p;
          store_pages(img, x0, y0, one);
          if (!report()) return res.seconds = since(t0), res;
        }
      }
    }
  }
  res.seconds = since(t0);
  return res;
}

PageRenderResult PageRenderer::render_all_pages(PageStore& store, const PageProgressFn& progress) {
  std::vector<PageIndex> all(lf_.layout().page_count());
  for (PageIndex p = 0; p < all.size(); ++p) all[p] = p;
  return render_pages(all, store, progress);
}

PageRenderResult PageRenderer::render_fallback(FallbackLightField& fallback,
                                               const PageProgressFn& progress, bool only_missing) {
  std::vector<std::uint32_t> todo;
  for (std::uint32_t k = 0; k < std::min(fallback.camera_count(), lf_.image_count()); ++k)
    if (!only_missing || !fallback.filled(k)) todo.push_back(k);
  return render_fallback_images(fallback, todo, progress);
}

PageRenderResult PageRenderer::render_fallback_images(FallbackLightField& fallback,
                                                      const std::vector<std::uint32_t>& todo,
                                                      const PageProgressFn& progress) {
  LFC_CHECK_MSG(
      fallback.camera_count() == lf_.image_count() && fallback.factor() == lf_.fallback_factor(),
      "page renderer: the fallback light field does not belong to the light field");
  for (std::uint32_t k : todo)
    LFC_CHECK_MSG(k < lf_.image_count(), "image " << k << " of " << lf_.image_count());
  const auto t0 = Clock::now();
  PageRenderResult res;
  PageRenderProgress prog;
  prog.pages_total = todo.size();
  for (std::uint32_t k : todo) {
    const LFCamera cam = lf_.fallback_camera(k);
    const ImageRGBA8 img =
        render_tiled(cam, std::uint32_t(options_.max_render_side), 1,
                     [&](std::uint32_t x0, std::uint32_t y0, std::uint32_t x1, std::uint32_t y1) {
                       return render_rect(k, cam, x0, y0, x1, y1, res);
                     });
    fallback.set_image(k, img);
    ++res.pages;
    prog.pages_done = res.pages;
    prog.seconds = since(t0);
    if (progress && !progress(prog)) {
      res.cancelled = true;
      break;
    }
  }
  res.seconds = since(t0);
  return res;
}

std::string transfer_function_hash(const TransferFunction& tf) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s|%.17g|%.17g|%.17g|%.17g|%.17g|%.17g", to_string(tf.preset),
                tf.window.lo, tf.window.hi, tf.opacity_max, tf.opacity_start, tf.opacity_gamma,
                tf.opacity_unit_distance);
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64
  for (const char* c = buf; *c; ++c) h = (h ^ std::uint8_t(*c)) * 0x100000001b3ull;
  char out[17];
  std::snprintf(out, sizeof out, "%016" PRIx64, h);
  return out;
}

std::string describe(const TransferFunction& tf) {
  char buf[256];
  char unit[32];
  if (tf.opacity_unit_distance > 0.0)
    std::snprintf(unit, sizeof unit, "%g", tf.opacity_unit_distance);
  else
    std::snprintf(unit, sizeof unit, "auto");
  std::snprintf(buf, sizeof buf, "%s, window %g..%g, opacity %g (start %g, gamma %g, unit %s)",
                to_string(tf.preset), tf.window.lo, tf.window.hi, tf.opacity_max, tf.opacity_start,
                tf.opacity_gamma, unit);
  return buf;
}

}  // namespace lfc::scene
