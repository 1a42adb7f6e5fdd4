#include "vtklfc/io/chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vtklfc/core/error.h"
#include "vtklfc/io/image_io.h"

namespace lfc::io {

namespace {

const Rgb8 kWhite{255, 255, 255};
const Rgb8 kInk{40, 40, 40};
const Rgb8 kAxis{90, 90, 90};
const Rgb8 kGrid{228, 228, 228};
const Rgb8 kMuted{150, 150, 150};

struct Tick {
  double value;
  std::string label;
};

bool drawable(double x, double y, bool log_y) {
  return std::isfinite(x) && std::isfinite(y) && (!log_y || y > 0.0);
}

// 1, 2 or 5 times a power of ten, near range / target.
double nice_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  return (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
}

std::string format_tick(double v, double step, double magnitude) {
  char buf[48];
  if (std::abs(v) < step * 1e-9) v = 0.0;  // no "-0" or "1e-17" at zero
  if (magnitude >= 1e6 || step < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    const int decimals = std::max(0, int(-std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

std::string format_log_tick(double v) {
  char buf[48];
  const double k = std::log10(v);
  if (std::abs(k - std::round(k)) < 1e-9 && (k < -3.5 || k > 5.5))
    std::snprintf(buf, sizeof buf, "1e%d", int(std::lround(k)));
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Linear ticks over [lo, hi]; when `expand`, lo and hi move out to whole steps.
std::vector<Tick> linear_ticks(double& lo, double& hi, int target, bool expand) {
  const double step = nice_step(hi - lo, target);
  if (expand) {
    lo = std::floor(lo / step + 1e-9) * step;
    hi = std::ceil(hi / step - 1e-9) * step;
  }
  const double magnitude = std::max(std::abs(lo), std::abs(hi));
  std::vector<Tick> ticks;
  const long long k0 = (long long)std::ceil(lo / step - 1e-9);
  const long long k1 = (long long)std::floor(hi / step + 1e-9);
  for (long long k = k0; k <= k1 && ticks.size() < 64; ++k) {
    const double v = double(k) * step;
    ticks.push_back({v, format_tick(v, step, magnitude)});
  }
  return ticks;
}

// Decade ticks (with 2 and 5 when fewer than three decades show) over [lo, hi] > 0.
std::vector<Tick> log_ticks(double& lo, double& hi, int target, bool expand) {
  if (expand) {
    lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
    hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
    if (hi <= lo) hi = lo * 10.0;
  }
  const int d0 = int(std::floor(std::log10(lo) - 1e-9)), d1 = int(std::ceil(std::log10(hi) + 1e-9));
  const int decades = d1 - d0;
  const int every = std::max(1, (decades + target - 1) / std::max(1, target));
  std::vector<Tick> ticks;
  const bool minor = decades < 3;
  for (int d = d0; d <= d1; ++d) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !minor) continue;
      if (m == 1.0 && (d - d0) % every != 0) continue;
      const double v = m * std::pow(10.0, d);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) ticks.push_back({v, format_log_tick(v)});
    }
  }
  return ticks;
}

double max_label_width(const std::vector<Tick>& ticks, int scale) {
  int w = 0;
  for (const Tick& t : ticks) w = std::max(w, text_width(t.label, scale));
  return w;
}

// `text`, cut and ended with ".." if it is wider than max_width at `scale`.
std::string fit_text(const std::string& text, int scale, int max_width) {
  if (text_width(text, scale) <= max_width) return text;
  std::string t = text;
  while (!t.empty() && text_width(t + "..", scale) > max_width) {
    // Drop the last character: its UTF-8 continuation bytes, then its first byte.
    while (!t.empty() && (static_cast<unsigned char>(t.back()) & 0xC0) == 0x80) t.pop_back();
    if (!t.empty()) t.pop_back();
  }
  return t + "..";
}

void blend(ImageRGBA8& img, int x, int y, Rgb8 c, float a) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height || a <= 0.f) return;
  if (a > 1.f) a = 1.f;
  std::uint8_t* p = img.at(x, y);
  p[0] = std::uint8_t(std::lround(p[0] + (c.r - p[0]) * a));
  p[1] = std::uint8_t(std::lround(p[1] + (c.g - p[1]) * a));
  p[2] = std::uint8_t(std::lround(p[2] + (c.b - p[2]) * a));
  p[3] = 255;
}

void fill_rect(ImageRGBA8& img, int x0, int y0, int x1, int y1, Rgb8 c) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, img.width), y1 = std::min(y1, img.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) blend(img, x, y, c, 1.f);
}

void rect_outline(ImageRGBA8& img, int x0, int y0, int x1, int y1, Rgb8 c, int t) {
  fill_rect(img, x0, y0, x1, y0 + t, c);
  fill_rect(img, x0, y1 - t, x1, y1, c);
  fill_rect(img, x0, y0, x0 + t, y1, c);
  fill_rect(img, x1 - t, y0, x1, y1, c);
}

// Antialiased coverage of one series over a w x h area, combined by maximum, so that
// joints and overlapping points of one series are not drawn twice.
class Coverage {
 public:
  Coverage(int w, int h) : w_(w), h_(h), c_(std::size_t(w) * std::size_t(h), 0.f) {}
  float at(int x, int y) const { return c_[std::size_t(y) * w_ + x]; }

  void segment(double ax, double ay, double bx, double by, double half_width) {
    // Clip to the area grown by the line's reach (Liang-Barsky), so that far-away
    // coordinates neither overflow nor make the loops long.
    const double m = half_width + 2.0;
    double t0 = 0.0, t1 = 1.0;
    const double dx = bx - ax, dy = by - ay;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {ax + m, w_ + m - ax, ay + m, h_ + m - ay};
    for (int i = 0; i < 4; ++i) {
      if (p[i] == 0.0) {
        if (q[i] < 0.0) return;
        continue;
      }
      const double t = q[i] / p[i];
      if (p[i] < 0.0)
        t0 = std::max(t0, t);
      else
        t1 = std::min(t1, t);
      if (t0 > t1) return;
    }
    const double x0 = ax + t0 * dx, y0 = ay + t0 * dy, x1 = ax + t1 * dx, y1 = ay + t1 * dy;
    const double sx = x1 - x0, sy = y1 - y0, len2 = sx * sx + sy * sy;
    const int ix0 = std::max(0, int(std::floor(std::min(x0, x1) - m)));
    const int ix1 = std::min(w_ - 1, int(std::ceil(std::max(x0, x1) + m)));
    const int iy0 = std::max(0, int(std::floor(std::min(y0, y1) - m)));
    const int iy1 = std::min(h_ - 1, int(std::ceil(std::max(y0, y1) + m)));
    for (int y = iy0; y <= iy1; ++y)
      for (int x = ix0; x <= ix1; ++x) {
        const double cx = x + 0.5 - x0, cy = y + 0.5 - y0;
        double t = len2 > 0.0 ? (cx * sx + cy * sy) / len2 : 0.0;
        t = std::clamp(t, 0.0, 1.0);
        const double ex = cx - t * sx, ey = cy - t * sy;
        add(x, y, half_width + 0.5 - std::sqrt(ex * ex + ey * ey));
      }
  }

  void disc(double cx, double cy, double r) {
    if (!(cx > -r - 2 && cy > -r - 2 && cx < w_ + r + 2 && cy < h_ + r + 2)) return;
    const int x0 = std::max(0, int(std::floor(cx - r - 1))), x1 = std::min(w_ - 1, int(cx + r + 1));
    const int y0 = std::max(0, int(std::floor(cy - r - 1))), y1 = std::min(h_ - 1, int(cy + r + 1));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) add(x, y, r + 0.5 - std::hypot(x + 0.5 - cx, y + 0.5 - cy));
  }

 private:
  void add(int x, int y, double c) {
    if (c <= 0.0) return;
    float& v = c_[std::size_t(y) * w_ + x];
    v = std::max(v, float(std::min(c, 1.0)));
  }
  int w_, h_;
  std::vector<float> c_;
};

void check_chart(const Chart& chart) {
  const std::string what = "chart '" + chart.title + "': ";
  if (chart.width < 160 || chart.height < 120 || chart.width > 16384 || chart.height > 16384)
    throw Error(what + "size " + std::to_string(chart.width) + "x" + std::to_string(chart.height) +
                " is outside 160x120 .. 16384x16384");
  if (chart.text_scale < 0 || chart.text_scale > 16)
    throw Error(what + "text scale " + std::to_string(chart.text_scale) + " is outside 0..16");
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const ChartSeries& s = chart.series[i];
    const std::string where = what + "series " + std::to_string(i) + " '" + s.name + "': ";
    if (s.x.size() != s.y.size())
      throw Error(where + std::to_string(s.x.size()) + " x values but " +
                  std::to_string(s.y.size()) + " y values");
    if (!s.point_labels.empty() && s.point_labels.size() != s.x.size())
      throw Error(where + std::to_string(s.point_labels.size()) + " point labels for " +
                  std::to_string(s.x.size()) + " points");
    if (!(s.line_width >= 0.0 && s.line_width <= 50.0) ||
        !(s.point_radius >= 0.0 && s.point_radius <= 50.0))
      throw Error(where + "line width and point radius must be in 0..50");
  }
  auto check_range = [&](const std::optional<std::pair<double, double>>& r, const char* axis,
                         bool log) {
    if (!r) return;
    if (!std::isfinite(r->first) || !std::isfinite(r->second) || !(r->first < r->second))
      throw Error(what + axis + " range must be finite with min < max");
    if (log && !(r->first > 0.0))
      throw Error(what + axis + " range must be positive on a log axis");
  };
  check_range(chart.x_range, "x", false);
  check_range(chart.y_range, "y", chart.log_y);
}

// Data extent over drawable points; false when there is none.
bool data_extent(const Chart& chart, double& x0, double& x1, double& y0, double& y1) {
  bool any = false;
  for (const ChartSeries& s : chart.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!drawable(s.x[i], s.y[i], chart.log_y)) continue;
      if (!any) {
        x0 = x1 = s.x[i];
        y0 = y1 = s.y[i];
        any = true;
      }
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
    }
  return any;
}

// Widens a degenerate range (one value, or all points equal).
void widen(double& lo, double& hi, bool log) {
  if (hi > lo && (hi - lo) > 1e-12 * std::max(std::abs(lo), std::abs(hi))) return;
  if (log) {
    lo /= 10.0, hi *= 10.0;
  } else if (lo == 0.0) {
    lo = -1.0, hi = 1.0;
  } else {
    const double pad = 0.1 * std::abs(lo);
    lo -= pad, hi += pad;
  }
}

}  // namespace

Rgb8 chart_color(int i) {
  static const Rgb8 palette[10] = {{31, 100, 180}, {232, 112, 18}, {40, 150, 60},   {204, 40, 40},
                                   {140, 90, 190}, {132, 86, 60},  {222, 100, 180}, {110, 110, 110},
                                   {170, 170, 30}, {20, 170, 192}};
  return palette[((i % 10) + 10) % 10];
}

double ChartLayout::px(double x) const {
  return plot_x0 + (x - x_min) / (x_max - x_min) * (plot_x1 - plot_x0);
}

double ChartLayout::py(double y) const {
  const double t =
      log_y ? (std::log10(y) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min))
            : (y - y_min) / (y_max - y_min);
  return plot_y1 - t * (plot_y1 - plot_y0);
}

ImageRGBA8 render_chart(const Chart& chart, ChartLayout* layout_out) {
  check_chart(chart);
  const int W = chart.width, H = chart.height;
  const int s = chart.text_scale > 0 ? chart.text_scale : std::max(1, std::min(W / 400, H / 250));
  int title_scale = s + std::max(1, s / 2);
  while (title_scale > s && text_width(chart.title, title_scale) > W - 2 * 6 * s) --title_scale;
  const int pad = 6 * s, gap = 3 * s, tick_len = 3 * s, th = text_height(s);

  ChartLayout L;
  L.log_y = chart.log_y;
  double dx0 = 0, dx1 = 1, dy0 = chart.log_y ? 1 : 0, dy1 = chart.log_y ? 10 : 1;
  L.has_data = data_extent(chart, dx0, dx1, dy0, dy1);
  widen(dx0, dx1, false);
  widen(dy0, dy1, chart.log_y);
  // Points drawn as discs (and their labels) need room inside the axes; lines do not.
  const bool has_points =
      std::any_of(chart.series.begin(), chart.series.end(),
                  [](const ChartSeries& ser) { return ser.style != SeriesStyle::Line; });
  if (has_points && L.has_data) {
    const double px = 0.04 * (dx1 - dx0);
    dx0 -= px, dx1 += px;
    if (chart.log_y) {
      const double f = std::pow(dy1 / dy0, 0.04);
      dy0 /= f, dy1 *= f;
    } else {
      const double py = 0.04 * (dy1 - dy0);
      dy0 -= py, dy1 += py;
    }
  }
  if (chart.x_range) dx0 = chart.x_range->first, dx1 = chart.x_range->second;
  if (chart.y_range) dy0 = chart.y_range->first, dy1 = chart.y_range->second;

  // Vertical layout first (it does not depend on the labels' widths).
  const int top = pad + (chart.title.empty() ? 0 : text_height(title_scale) + pad);
  const int bottom = pad + tick_len + gap + th + (chart.x_label.empty() ? 0 : gap + th);
  L.plot_y0 = top;
  L.plot_y1 = H - bottom;
  const int plot_h = L.plot_y1 - L.plot_y0;
  const int y_target = std::clamp(plot_h / (4 * th), 2, 10);
  std::vector<Tick> yt = chart.log_y ? log_ticks(dy0, dy1, y_target, !chart.y_range)
                                     : linear_ticks(dy0, dy1, y_target, !chart.y_range);
  L.y_min = dy0, L.y_max = dy1;
  const int left =
      pad + (chart.y_label.empty() ? 0 : th + gap) + int(max_label_width(yt, s)) + gap + tick_len;
  L.plot_x0 = left;
  // X ticks: as many as fit without their labels touching.
  std::vector<Tick> xt;
  double xlo = dx0, xhi = dx1;
  for (int target = 10; target >= 2; --target) {
    xlo = dx0, xhi = dx1;
    xt = linear_ticks(xlo, xhi, target, !chart.x_range);
    const int right = pad + int(max_label_width(xt, s)) / 2;
    const int plot_w = W - right - left;
    const double spacing =
        xt.size() > 1 ? plot_w * (xt[1].value - xt[0].value) / (xhi - xlo) : plot_w;
    L.plot_x1 = W - right;
    if (max_label_width(xt, s) + 2 * kGlyphAdvance * s <= spacing) break;
  }
  L.x_min = xlo, L.x_max = xhi;
  if (L.plot_x1 - L.plot_x0 < 20 || plot_h < 20)
    throw Error("chart '" + chart.title + "': " + std::to_string(W) + "x" + std::to_string(H) +
                " leaves no room for the plot at text scale " + std::to_string(s));

  ImageRGBA8 img(W, H);
  fill_rect(img, 0, 0, W, H, kWhite);

  // Grid.
  for (const Tick& t : yt) {
    const int y = int(std::lround(L.py(t.value)));
    fill_rect(img, L.plot_x0, y, L.plot_x1, y + 1, kGrid);
  }
  for (const Tick& t : xt) {
    const int x = int(std::lround(L.px(t.value)));
    fill_rect(img, x, L.plot_y0, x + 1, L.plot_y1, kGrid);
  }

  // Series, clipped to the plot area.
  const int pw = L.plot_x1 - L.plot_x0, ph = L.plot_y1 - L.plot_y0;
  const double line_scale = (s + 1) / 2.0;
  for (std::size_t si = 0; si < chart.series.size(); ++si) {
    const ChartSeries& ser = chart.series[si];
    const Rgb8 color = ser.color ? *ser.color : chart_color(int(si));
    Coverage cov(pw, ph);
    const bool lines = ser.style != SeriesStyle::Points;
    const bool points = ser.style != SeriesStyle::Line;
    bool have_prev = false;
    double prev_x = 0, prev_y = 0;
    for (std::size_t i = 0; i < ser.x.size(); ++i) {
      if (!drawable(ser.x[i], ser.y[i], chart.log_y)) {
        have_prev = false;  // a gap in the line
        continue;
      }
      const double x = L.px(ser.x[i]) - L.plot_x0, y = L.py(ser.y[i]) - L.plot_y0;
      if (lines && have_prev) cov.segment(prev_x, prev_y, x, y, 0.5 * ser.line_width * line_scale);
      if (lines && !have_prev) cov.disc(x, y, 0.5 * ser.line_width * line_scale);  // lone point
      if (points) cov.disc(x, y, ser.point_radius * line_scale);
      prev_x = x, prev_y = y, have_prev = true;
    }
    for (int y = 0; y < ph; ++y)
      for (int x = 0; x < pw; ++x) blend(img, L.plot_x0 + x, L.plot_y0 + y, color, cov.at(x, y));
    if (!ser.point_labels.empty())
      for (std::size_t i = 0; i < ser.x.size(); ++i)
        if (drawable(ser.x[i], ser.y[i], chart.log_y) && !ser.point_labels[i].empty())
          draw_text(img, int(L.px(ser.x[i]) + ser.point_radius * line_scale + gap),
                    int(L.py(ser.y[i])) - th / 2, ser.point_labels[i], kInk, s);
  }

  // Axes, ticks and labels.
  rect_outline(img, L.plot_x0 - 1, L.plot_y0 - 1, L.plot_x1 + 1, L.plot_y1 + 1, kAxis, 1);
  for (const Tick& t : yt) {
    const int y = int(std::lround(L.py(t.value)));
    fill_rect(img, L.plot_x0 - 1 - tick_len, y, L.plot_x0 - 1, y + 1, kAxis);
    draw_text(img, L.plot_x0 - 1 - tick_len - gap - text_width(t.label, s),
              y - kGlyphHeight * s / 2, t.label, kInk, s);
  }
  for (const Tick& t : xt) {
    const int x = int(std::lround(L.px(t.value)));
    fill_rect(img, x, L.plot_y1 + 1, x + 1, L.plot_y1 + 1 + tick_len, kAxis);
    draw_text(img, x - text_width(t.label, s) / 2, L.plot_y1 + 1 + tick_len + gap, t.label, kInk,
              s);
  }
  if (!chart.x_label.empty()) {
    const std::string text = fit_text(chart.x_label, s, W - 2 * pad);
    draw_text(img, std::max(pad, (L.plot_x0 + L.plot_x1 - text_width(text, s)) / 2), H - pad - th,
              text, kInk, s);
  }
  if (!chart.y_label.empty()) {
    const std::string text = fit_text(chart.y_label, s, H - 2 * pad);
    draw_text(img, pad, std::max(pad, (L.plot_y0 + L.plot_y1 - text_width(text, s)) / 2), text,
              kInk, s, /*vertical=*/true);
  }
  if (!chart.title.empty()) {
    const std::string text = fit_text(chart.title, title_scale, W - 2 * pad);
    draw_text(img, (W - text_width(text, title_scale)) / 2, pad, text, kInk, title_scale);
  }
  if (!L.has_data) {
    const std::string msg = "no data";
    draw_text(img, (L.plot_x0 + L.plot_x1 - text_width(msg, 2 * s)) / 2,
              (L.plot_y0 + L.plot_y1 - text_height(2 * s)) / 2, msg, kMuted, 2 * s);
  }

  // Legend: named series, in the corner that covers the fewest data samples.
  std::vector<std::size_t> named;
  for (std::size_t i = 0; i < chart.series.size(); ++i)
    if (!chart.series[i].name.empty()) named.push_back(i);
  if (!named.empty() && chart.legend != LegendPosition::None) {
    int text_w = 0;
    for (std::size_t i : named) text_w = std::max(text_w, text_width(chart.series[i].name, s));
    const int swatch = 16 * s, row = kLineHeight * s + s;
    const int lw = gap * 2 + swatch + gap + text_w + gap, lh = gap * 2 + int(named.size()) * row;
    const int m = 4 * s;
    auto corner_rect = [&](LegendPosition p, int r[4]) {
      const bool right = p == LegendPosition::TopRight || p == LegendPosition::BottomRight;
      const bool top_side = p == LegendPosition::TopRight || p == LegendPosition::TopLeft;
      r[0] = right ? L.plot_x1 - m - lw : L.plot_x0 + m;
      r[1] = top_side ? L.plot_y0 + m : L.plot_y1 - m - lh;
      r[2] = r[0] + lw, r[3] = r[1] + lh;
    };
    LegendPosition where = chart.legend;
    if (where == LegendPosition::Auto) {
      long best = -1;
      for (LegendPosition p : {LegendPosition::TopRight, LegendPosition::TopLeft,
                               LegendPosition::BottomRight, LegendPosition::BottomLeft}) {
        int r[4];
        corner_rect(p, r);
        long hits = 0;
        for (const ChartSeries& ser : chart.series) {
          const std::size_t n = ser.x.size();
          for (std::size_t i = 0; i < n; ++i) {
            if (!drawable(ser.x[i], ser.y[i], chart.log_y)) continue;
            // The point, and for lines samples along the segment to the next point.
            const bool seg = ser.style != SeriesStyle::Points && i + 1 < n &&
                             drawable(ser.x[i + 1], ser.y[i + 1], chart.log_y);
            const int samples = seg ? 16 : 1;
            for (int k = 0; k < samples; ++k) {
              const double f = double(k) / samples;
              const double x =
                  L.px(ser.x[i]) + (seg ? f * (L.px(ser.x[i + 1]) - L.px(ser.x[i])) : 0);
              const double y =
                  L.py(ser.y[i]) + (seg ? f * (L.py(ser.y[i + 1]) - L.py(ser.y[i])) : 0);
              hits += x >= r[0] && x < r[2] && y >= r[1] && y < r[3];
            }
          }
        }
        if (best < 0 || hits < best) best = hits, where = p;
      }
    }
    int r[4];
    corner_rect(where, r);
    fill_rect(img, r[0], r[1], r[2], r[3], kWhite);
    rect_outline(img, r[0], r[1], r[2], r[3], kMuted, 1);
    for (std::size_t k = 0; k < named.size(); ++k) {
      const ChartSeries& ser = chart.series[named[k]];
      const Rgb8 color = ser.color ? *ser.color : chart_color(int(named[k]));
      const int y = r[1] + gap + int(k) * row;
      const int cy = y + kGlyphHeight * s / 2;
      const int sx = r[0] + gap;
      Coverage cov(swatch + 2 * s, row);
      if (ser.style != SeriesStyle::Points)
        cov.segment(s, cy - y + 0.5, swatch + s, cy - y + 0.5, 0.5 * ser.line_width * line_scale);
      if (ser.style != SeriesStyle::Line)
        cov.disc(s + swatch / 2.0, cy - y + 0.5, ser.point_radius * line_scale);
      for (int yy = 0; yy < row; ++yy)
        for (int xx = 0; xx < swatch + 2 * s; ++xx)
          blend(img, sx + xx - s, y + yy, color, cov.at(xx, yy));
      draw_text(img, sx + swatch + gap, y, ser.name, kInk, s);
    }
    L.legend_x0 = r[0], L.legend_y0 = r[1], L.legend_x1 = r[2], L.legend_y1 = r[3];
  }
  if (layout_out) *layout_out = L;
  return img;
}

void write_chart_png(const std::string& path, const Chart& chart) {
  write_png(path, render_chart(chart));
}

}  // namespace lfc::io
