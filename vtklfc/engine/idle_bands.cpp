// Idle renders in bands of rows (EngineSettings::pages_in_bands): on a slow ray caster one
// page or fallback image can outlast a viewer's idle slice (a 64 x 64 page is 30-50 ms on
// Mesa's llvmpipe), so a render starts only when it is predicted to end by the deadline,
// and a page or fallback image that does not fit renders a band of rows at a time,
// continued at the next idle calls.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "vtklfc/engine/engine.h"

namespace lfc::engine {

namespace {

constexpr std::uint32_t kMinBandRows = 4;  // a render has a fixed cost
constexpr double kSlowDecay = 0.97;        // per render: the slowest recent one

// Ray-casting cost varies with what a render crosses (empty sky is cheap, the volume is
// not), so a prediction is the slowest recent render, decaying, not a mean.
void note_slow(double& slow, double ms) {
  if (ms > 0.0) slow = std::max(ms, kSlowDecay * slow);
}

// Bands of `rows_total` rows of `row_texels` each, from band.rows_done on, until the
// deadline. The first band of an image is sized to the time left at the predicted
// `slow_whole_ms` for all its rows (0: unknown, a quarter), later ones at the slower of that
// and the image's own last band (at most twice its rows: what a page crosses changes down
// the page); at least kMinBandRows, and none started once this idle call has rendered and
// that many rows do not fit. `render(y0, y1)` renders one band. True when every row is done.
template <typename RenderRows>
bool render_bands(WorkClock& clock, double deadline_ms, IdleResult& r, Engine::Bands& band,
                  std::uint32_t rows_total, std::uint32_t row_texels, double& slow_whole_ms,
                  RenderRows&& render) {
  while (band.rows_done < rows_total) {
    const double left_ms = deadline_ms - clock.now_ms();
    std::uint32_t fit = std::max<std::uint32_t>(1, rows_total / 4);
    if (const auto* model = dynamic_cast<const ModelClock*>(&clock)) {
      fit = std::uint32_t(std::max(
          0.0, (left_ms - model->ms_per_render()) * model->texels_per_ms() / double(row_texels)));
    } else if (band.last_rows > 0) {
      // The slower of the image's own last band and the slowest recent image: a band's time
      // swings 3x with what else runs on the cores, and the deadline must hold for the slow case.
      const double ms_per_row = std::max({band.last_ms / double(band.last_rows),
                                          slow_whole_ms / double(rows_total),
                                          0.05 / double(band.last_rows)});
      fit = std::min(std::uint32_t(std::max(0.0, left_ms / ms_per_row)), 2 * band.last_rows);
    } else if (slow_whole_ms > 0.0) {
      fit = std::uint32_t(std::max(0.0, left_ms * double(rows_total) / slow_whole_ms));
    }
    if (r.renders > 0 && fit < kMinBandRows) return false;  // the next call goes on
    const std::uint32_t rows = std::min(std::max(fit, kMinBandRows), rows_total - band.rows_done);
    const auto t0 = std::chrono::steady_clock::now();
    const RenderWork w = render(band.rows_done, band.rows_done + rows);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    clock.charge(w.renders, w.texels);
    r.renders += w.renders;
    note_slow(slow_whole_ms, ms * double(rows_total) / double(rows));
    band.rows_done += rows;
    band.last_rows = rows;
    band.last_ms = ms;
    if (band.rows_done < rows_total && !(clock.now_ms() < deadline_ms)) return false;
  }
  return true;
}

}  // namespace

bool Engine::bands_on() const { return settings_.pages_in_bands && renderer_.renders_bands(); }

double Engine::page_ms(WorkClock& clock) const {
  const double texels = double(lf_.page_size()) * lf_.page_size();
  if (const auto* model = dynamic_cast<const ModelClock*>(&clock))
    return model->ms_per_render() + texels / model->texels_per_ms();
  return slow_page_ms_;
}

void Engine::note_page_ms(double ms) { note_slow(slow_page_ms_, ms); }

void Engine::note_band_ms_per_texel(double ms) { note_slow(slow_band_ms_per_texel_, ms); }

double Engine::fallback_image_ms(WorkClock& clock, std::uint32_t k) const {
  if (const auto* model = dynamic_cast<const ModelClock*>(&clock))
    return model->ms_per_render() +
           double(lf_.fallback_width(k)) * lf_.fallback_height(k) / model->texels_per_ms();
  return slow_fallback_ms_;
}

std::size_t Engine::pages_that_fit(WorkClock& clock, double remaining_ms) const {
  const double one = page_ms(clock);
  if (!(one > 0.0) || !(remaining_ms > 0.0)) return 0;  // unknown: a first band measures it
  std::size_t n = std::size_t(std::floor(remaining_ms / one));
  if (!clock.modelled() && last_run_pages_ > 0) n = std::min(n, 2 * last_run_pages_);
  return std::min(n, settings_.max_batch_pages);
}

bool Engine::render_run_or_band(std::vector<PageIndex>& run, WorkClock& clock, double deadline_ms,
                                IdleResult& r) {
  if (run.empty()) return true;
  if (bands_on() && pages_that_fit(clock, deadline_ms - clock.now_ms()) == 0)
    return render_page_band(run.front(), clock, deadline_ms, r);
  render_run(run, clock, r);
  return true;
}

bool Engine::finish_page_band(WorkClock& clock, double deadline_ms, IdleResult& r) {
  if (!page_band_.active) return true;
  if (store_.state(page_band_.id) != PageState::Missing) {  // rendered meanwhile: drop it
    page_band_.active = false;
    return true;
  }
  if (!(clock.now_ms() < deadline_ms)) return false;
  return render_page_band(page_band_.id, clock, deadline_ms, r);
}

bool Engine::render_page_band(PageIndex p, WorkClock& clock, double deadline_ms, IdleResult& r) {
  const PageLayout& layout = lf_.layout();
  const std::uint32_t P = layout.page_size();
  std::uint32_t x0, y0, x1, y1;
  layout.texel_rect(p, x0, y0, x1, y1);
  if (!page_band_.active || page_band_.id != p) {
    page_band_ = {true, p};
    band_page_texels_.assign(std::size_t(P) * P * 4, 0);
  }
  // A page at the image's edge has fewer rows (the rest stay transparent).
  const bool done = render_bands(
      clock, deadline_ms, r, page_band_, y1 - y0, x1 - x0, slow_page_ms_,
      [&](std::uint32_t a, std::uint32_t b) {
        return renderer_.render_page_rows(p, a, b, band_page_texels_.data());
      });
  if (!done) return false;
  store_.put(p, band_page_texels_.data());
  page_band_.active = false;
  last_run_pages_ = 1;
  ++r.pages_rendered;
  after_pages_rendered({p}, r);
  return true;
}

bool Engine::render_fallback_colour(std::uint32_t k, WorkClock& clock, double deadline_ms,
                                    IdleResult& r) {
  const double whole_ms = fallback_image_ms(clock, k);
  const bool in_bands = bands_on() && ((fallback_band_.active && fallback_band_.id == k) ||
                                       !(whole_ms > 0.0) || clock.now_ms() + whole_ms > deadline_ms);
  if (!in_bands) {
    const auto t0 = std::chrono::steady_clock::now();
    const RenderWork w = renderer_.render_fallback_image(k, fallback_);
    note_slow(slow_fallback_ms_, std::chrono::duration<double, std::milli>(
                                     std::chrono::steady_clock::now() - t0).count());
    clock.charge(w.renders, w.texels);
    ++r.fallback_images;
    r.renders += w.renders;
    return true;
  }
  const std::uint32_t w = lf_.fallback_width(k), h = lf_.fallback_height(k);
  if (!fallback_band_.active || fallback_band_.id != k) {
    fallback_band_ = {true, k};
    band_fallback_ = ImageRGBA8(int(w), int(h));
  }
  const bool done = render_bands(
      clock, deadline_ms, r, fallback_band_, h, w, slow_fallback_ms_,
      [&](std::uint32_t a, std::uint32_t b) {
        const ImageRGBA8 rows = renderer_.render_fallback_rows(k, a, b);
        LFC_CHECK_MSG(rows.width == int(w) && rows.height == int(b - a),
                      "engine: the volume renderer returned " << rows.width << " x " << rows.height
                                                              << " fallback rows for " << w << " x "
                                                              << (b - a));
        std::copy(rows.pixels.begin(), rows.pixels.end(),
                  band_fallback_.pixels.begin() + std::ptrdiff_t(a) * w * 4);
        RenderWork work;
        work.renders = 1;
        work.texels = std::uint64_t(w) * (b - a);
        return work;
      });
  if (!done) return false;
  fallback_.set_image(k, band_fallback_);
  fallback_band_.active = false;
  ++r.fallback_images;
  return true;
}

}  // namespace lfc::engine
