#include "vtklfc/io/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"

namespace lfc::io {

namespace {

struct Tick {
  double value;  // in axis units (log10 of the value on a log axis)
  std::string label;
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// 1, 2 or 5 times a power of ten, near range / target.
double nice_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  return (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
}

std::string tick_label(double v, double step) {
  char buf[48];
  if (std::abs(v) < step * 1e-9) v = 0.0;  // no "-0" at zero
  const double mag = std::max(std::abs(v), step);
  if (mag >= 1e6 || step < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    const int decimals = std::max(0, int(-std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

// One axis: data range -> pixels, and its ticks. On a log axis the range is in log10.
struct Axis {
  bool log = false;
  double lo = 0, hi = 1;
  std::vector<Tick> ticks;

  bool drawable(double v) const { return std::isfinite(v) && (!log || v > 0.0); }
  double unit(double v) const { return log ? std::log10(v) : v; }

  void make(double data_lo, double data_hi, bool fixed) {
    if (log) {
      data_lo = std::log10(data_lo);
      data_hi = std::log10(data_hi);
    }
    if (!(data_hi > data_lo)) {
      const double pad = std::max(std::abs(data_lo) * 0.05, log ? 0.3 : 0.5);
      data_lo -= pad;
      data_hi += pad;
    }
    lo = data_lo;
    hi = data_hi;
    ticks.clear();
    if (log) {
      if (!fixed) {
        const double pad = 0.04 * (hi - lo);
        lo -= pad;
        hi += pad;
      }
      const bool fine = hi - lo < 2.5;  // few decades: 1, 2, 5 of each
      for (int k = int(std::floor(lo)); k <= int(std::ceil(hi)); ++k)
        for (double m : {1.0, 2.0, 5.0}) {
          if (m != 1.0 && !fine) continue;
          const double v = std::log10(m) + k;
          if (v < lo - 1e-9 || v > hi + 1e-9) continue;
          char buf[32];
          std::snprintf(buf, sizeof buf, "%g", m * std::pow(10.0, k));
          ticks.push_back({v, buf});
        }
      return;
    }
    if (!fixed) {  // a margin, so that no point sits on the plot's frame
      const double pad = 0.03 * (hi - lo);
      lo = data_lo == 0.0 ? lo : lo - pad;  // bars and areas keep their zero base
      hi += pad;
    }
    const double step = nice_step(hi - lo, 6);
    if (!fixed) {
      lo = std::floor(lo / step + 1e-9) * step;
      hi = std::ceil(hi / step - 1e-9) * step;
    }
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
      ticks.push_back({v, tick_label(v, step)});
  }
};

struct Frame {
  double x0, y0, x1, y1;  // plot area in pixels
  const Axis* ax;
  const Axis* ay;
  double px(double u) const { return x0 + (u - ax->lo) / (ax->hi - ax->lo) * (x1 - x0); }
  double py(double u) const { return y1 - (u - ay->lo) / (ay->hi - ay->lo) * (y1 - y0); }
};

void check_chart(const Chart& c) {
  const std::string who = "chart '" + c.title + "'";
  if (c.width < 160 || c.height < 120)
    throw Error(who + ": size " + std::to_string(c.width) + " x " + std::to_string(c.height) +
                " is below 160 x 120");
  const std::vector<double>* area_x = nullptr;
  for (const ChartSeries& s : c.series) {
    if (s.x.size() != s.y.size())
      throw Error(who + ", series '" + s.name + "': " + std::to_string(s.x.size()) +
                  " x values but " + std::to_string(s.y.size()) + " y values");
    if (!s.point_labels.empty() && s.point_labels.size() != s.x.size())
      throw Error(who + ", series '" + s.name + "': " + std::to_string(s.point_labels.size()) +
                  " point labels for " + std::to_string(s.x.size()) + " points");
    if (s.style == SeriesStyle::StackedArea) {
      if (area_x && *area_x != s.x)
        throw Error(who + ", series '" + s.name + "': stacked areas need the same x values");
      area_x = &s.x;
    }
  }
  for (const auto* r : {&c.x_range, &c.y_range})
    if (*r &&
        !(std::isfinite((*r)->first) && std::isfinite((*r)->second) && (*r)->second > (*r)->first))
      throw Error(who + ": a fixed axis range must be finite with max > min");
  if ((c.log_x && c.x_range && c.x_range->first <= 0) ||
      (c.log_y && c.y_range && c.y_range->first <= 0))
    throw Error(who + ": a fixed range of a log axis must be positive");
}

// The y values as drawn: stacked areas are cumulative.
std::vector<std::vector<double>> drawn_y(const Chart& c) {
  std::vector<std::vector<double>> out;
  std::vector<double> stack;
  for (const ChartSeries& s : c.series) {
    if (s.style != SeriesStyle::StackedArea) {
      out.push_back(s.y);
      continue;
    }
    if (stack.empty()) stack.assign(s.y.size(), 0.0);
    for (std::size_t i = 0; i < s.y.size(); ++i) stack[i] += std::isfinite(s.y[i]) ? s.y[i] : 0.0;
    out.push_back(stack);
  }
  return out;
}

std::string colour_of(const Chart& c, std::size_t i) {
  return c.series[i].color.empty() ? chart_color(int(i)) : c.series[i].color;
}

}  // namespace

std::string chart_color(int i) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                   "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return kColours[((i % 10) + 10) % 10];
}

std::string xml_escape(const std::string& t) {
  std::string out;
  out.reserve(t.size());
  for (char ch : t) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

std::string chart_svg(const Chart& c) {
  check_chart(c);
  const std::vector<std::vector<double>> ys = drawn_y(c);
  Axis ax, ay;
  ax.log = c.log_x;
  ay.log = c.log_y;
  // Data ranges over drawable points (bars and areas include zero).
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  bool has_data = false;
  for (std::size_t si = 0; si < c.series.size(); ++si) {
    const ChartSeries& s = c.series[si];
    const bool from_zero = s.style == SeriesStyle::Bars || s.style == SeriesStyle::StackedArea;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!ax.drawable(s.x[i]) || !ay.drawable(ys[si][i])) continue;
      has_data = true;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, from_zero && !ay.log ? std::min(0.0, ys[si][i]) : ys[si][i]);
      yhi = std::max(yhi, ys[si][i]);
    }
  }
  if (!has_data) xlo = ylo = ay.log || ax.log ? 1.0 : 0.0, xhi = yhi = xlo * 10.0 + 1.0;
  if (c.x_range) xlo = c.x_range->first, xhi = c.x_range->second;
  if (c.y_range) ylo = c.y_range->first, yhi = c.y_range->second;
  ax.make(xlo, xhi, bool(c.x_range));
  ay.make(ylo, yhi, bool(c.y_range));

  // Layout: title on top, legend on the right when there is one.
  std::vector<std::size_t> listed;
  for (std::size_t i = 0; i < c.series.size(); ++i)
    if (!c.series[i].name.empty()) listed.push_back(i);
  const bool has_bands_entry = !c.band_label.empty() && !c.bands.empty();
  const bool legend = c.legend && (!listed.empty() || has_bands_entry);
  std::size_t longest = c.band_label.size();
  for (std::size_t i : listed) longest = std::max(longest, c.series[i].name.size());
  const double legend_w = legend ? std::min(0.4 * c.width, 30.0 + 6.5 * double(longest)) : 0.0;
  Frame f{62.0, c.title.empty() ? 14.0 : 34.0, c.width - 16.0 - legend_w, c.height - 46.0, &ax,
          &ay};

  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << c.width << "\" height=\"" << c.height
    << "\" viewBox=\"0 0 " << c.width << ' ' << c.height
    << "\" font-family=\"sans-serif\" font-size=\"12\" role=\"img\">\n";
  o << "<title>" << xml_escape(c.title) << "</title>\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!c.title.empty())
    o << "<text x=\"" << c.width / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\" "
      << "font-weight=\"bold\">" << xml_escape(c.title) << "</text>\n";
  const std::string clip = "clip" + std::to_string(std::hash<std::string>()(c.title) % 1000000) +
                           "_" + std::to_string(c.width) + "x" + std::to_string(c.height);
  o << "<defs><clipPath id=\"" << clip << "\"><rect x=\"" << num(f.x0) << "\" y=\"" << num(f.y0)
    << "\" width=\"" << num(f.x1 - f.x0) << "\" height=\"" << num(f.y1 - f.y0)
    << "\"/></clipPath></defs>\n";

  // Bands under everything.
  for (const ChartBand& b : c.bands) {
    if (!ax.drawable(b.x0) || !ax.drawable(b.x1) || !(b.x1 > b.x0)) continue;
    const double a = std::clamp(f.px(ax.unit(b.x0)), f.x0, f.x1);
    const double e = std::clamp(f.px(ax.unit(b.x1)), f.x0, f.x1);
    if (e <= a) continue;
    o << "<rect x=\"" << num(a) << "\" y=\"" << num(f.y0) << "\" width=\"" << num(e - a)
      << "\" height=\"" << num(f.y1 - f.y0) << "\" fill=\"" << xml_escape(b.color) << "\"/>\n";
  }
  // Grid and ticks.
  for (const Tick& t : ax.ticks) {
    const double x = f.px(t.value);
    o << "<line x1=\"" << num(x) << "\" y1=\"" << num(f.y0) << "\" x2=\"" << num(x) << "\" y2=\""
      << num(f.y1) << "\" stroke=\"#e4e4e4\"/>\n"
      << "<text x=\"" << num(x) << "\" y=\"" << num(f.y1 + 16) << "\" text-anchor=\"middle\">"
      << xml_escape(t.label) << "</text>\n";
  }
  for (const Tick& t : ay.ticks) {
    const double y = f.py(t.value);
    o << "<line x1=\"" << num(f.x0) << "\" y1=\"" << num(y) << "\" x2=\"" << num(f.x1) << "\" y2=\""
      << num(y) << "\" stroke=\"#e4e4e4\"/>\n"
      << "<text x=\"" << num(f.x0 - 6) << "\" y=\"" << num(y + 4) << "\" text-anchor=\"end\">"
      << xml_escape(t.label) << "</text>\n";
  }
  o << "<rect x=\"" << num(f.x0) << "\" y=\"" << num(f.y0) << "\" width=\"" << num(f.x1 - f.x0)
    << "\" height=\"" << num(f.y1 - f.y0) << "\" fill=\"none\" stroke=\"#5a5a5a\"/>\n";
  o << "<text x=\"" << num((f.x0 + f.x1) / 2) << "\" y=\"" << c.height - 10
    << "\" text-anchor=\"middle\">" << xml_escape(c.x_label) << (c.log_x ? " (log scale)" : "")
    << "</text>\n";
  o << "<text transform=\"translate(14," << num((f.y0 + f.y1) / 2)
    << ") rotate(-90)\" text-anchor=\"middle\">" << xml_escape(c.y_label)
    << (c.log_y ? " (log scale)" : "") << "</text>\n";
  if (!has_data)
    o << "<text x=\"" << num((f.x0 + f.x1) / 2) << "\" y=\"" << num((f.y0 + f.y1) / 2)
      << "\" text-anchor=\"middle\" fill=\"#969696\" font-size=\"16\">no data</text>\n";

  // Series, clipped to the plot area: areas first (back to front), then bars, lines, points.
  o << "<g clip-path=\"url(#" << clip << ")\">\n";
  const double y_base = f.py(ay.log ? ay.lo : std::clamp(0.0, ay.lo, ay.hi));
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t si = 0; si < c.series.size(); ++si) {
      const ChartSeries& s = c.series[si];
      const std::vector<double>& y = ys[si];
      const std::string col = xml_escape(colour_of(c, si));
      if (pass == 0 && s.style == SeriesStyle::StackedArea) {
        // Polygon between this cumulative curve and the one below it.
        const std::vector<double>* below = nullptr;
        for (std::size_t k = si; k-- > 0;)
          if (c.series[k].style == SeriesStyle::StackedArea) {
            below = &ys[k];
            break;
          }
        std::ostringstream pts;
        for (std::size_t i = 0; i < s.x.size(); ++i)
          if (ax.drawable(s.x[i]))
            pts << num(f.px(ax.unit(s.x[i]))) << ',' << num(f.py(ay.unit(y[i]))) << ' ';
        for (std::size_t i = s.x.size(); i-- > 0;)
          if (ax.drawable(s.x[i]))
            pts << num(f.px(ax.unit(s.x[i]))) << ','
                << num(below ? f.py(ay.unit((*below)[i])) : y_base) << ' ';
        o << "<polygon points=\"" << pts.str() << "\" fill=\"" << col
          << "\" fill-opacity=\"0.85\" stroke=\"none\"/>\n";
      }
      if (pass == 0 && s.style == SeriesStyle::Bars) {
        double spacing = 1e300;
        std::vector<double> xs;
        for (double v : s.x)
          if (ax.drawable(v)) xs.push_back(ax.unit(v));
        std::sort(xs.begin(), xs.end());
        for (std::size_t i = 1; i < xs.size(); ++i)
          if (xs[i] > xs[i - 1]) spacing = std::min(spacing, xs[i] - xs[i - 1]);
        if (spacing > 1e299) spacing = (ax.hi - ax.lo) * 0.05;
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!ax.drawable(s.x[i]) || !ay.drawable(y[i])) continue;
          const double a = f.px(ax.unit(s.x[i]) - 0.45 * spacing);
          const double e = f.px(ax.unit(s.x[i]) + 0.45 * spacing);
          const double top = f.py(ay.unit(y[i]));
          o << "<rect x=\"" << num(a) << "\" y=\"" << num(std::min(top, y_base)) << "\" width=\""
            << num(std::max(0.5, e - a)) << "\" height=\"" << num(std::abs(y_base - top))
            << "\" fill=\"" << col << "\"/>\n";
        }
      }
      const bool line = s.style == SeriesStyle::Line || s.style == SeriesStyle::LineAndPoints;
      if (pass == 1 && line) {
        std::ostringstream d;
        bool pen_down = false;
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!ax.drawable(s.x[i]) || !ay.drawable(y[i])) {
            pen_down = false;  // a gap breaks the line
            continue;
          }
          d << (pen_down ? 'L' : 'M') << num(f.px(ax.unit(s.x[i]))) << ' '
            << num(f.py(ay.unit(y[i])));
          pen_down = true;
        }
        o << "<path d=\"" << d.str() << "\" fill=\"none\" stroke=\"" << col << "\" stroke-width=\""
          << num(s.line_width) << "\"" << (s.dashed ? " stroke-dasharray=\"6 4\"" : "")
          << " stroke-linejoin=\"round\"/>\n";
      }
      const bool points = s.style == SeriesStyle::Points || s.style == SeriesStyle::LineAndPoints;
      if (pass == 2 && points)
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!ax.drawable(s.x[i]) || !ay.drawable(y[i])) continue;
          o << "<circle cx=\"" << num(f.px(ax.unit(s.x[i]))) << "\" cy=\""
            << num(f.py(ay.unit(y[i]))) << "\" r=\"" << num(s.point_radius) << "\" fill=\"" << col
            << "\"><title>" << xml_escape(s.name) << ": " << s.x[i] << ", " << y[i]
            << "</title></circle>\n";
        }
    }
  }
  o << "</g>\n";
  // Point labels, not clipped (they may reach past the plot's edge). A label that would
  // overlap one drawn before is left out (its point keeps its tooltip).
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> drawn;
  for (std::size_t si = 0; si < c.series.size(); ++si) {
    const ChartSeries& s = c.series[si];
    for (std::size_t i = 0; i < s.point_labels.size(); ++i) {
      if (!ax.drawable(s.x[i]) || !ay.drawable(ys[si][i]) || s.point_labels[i].empty()) continue;
      const double x = f.px(ax.unit(s.x[i])) + 6, y = f.py(ay.unit(ys[si][i])) - 5;
      const Box b{x, y - 10, x + 5.6 * double(s.point_labels[i].size()), y + 2};
      const bool overlaps = std::any_of(drawn.begin(), drawn.end(), [&](const Box& d) {
        return b.x0 < d.x1 && d.x0 < b.x1 && b.y0 < d.y1 && d.y0 < b.y1;
      });
      if (overlaps) continue;
      drawn.push_back(b);
      o << "<text x=\"" << num(x) << "\" y=\"" << num(y) << "\" font-size=\"10\" fill=\"#333\">"
        << xml_escape(s.point_labels[i]) << "</text>\n";
    }
  }
  if (legend) {
    double y = f.y0 + 12;
    const double x = f.x1 + 12;
    const auto entry = [&](const std::string& colour, const std::string& name, bool box) {
      if (box)
        o << "<rect x=\"" << num(x) << "\" y=\"" << num(y - 8)
          << "\" width=\"14\" height=\"10\" fill=\"" << xml_escape(colour) << "\"/>\n";
      else
        o << "<line x1=\"" << num(x) << "\" y1=\"" << num(y - 3) << "\" x2=\"" << num(x + 14)
          << "\" y2=\"" << num(y - 3) << "\" stroke=\"" << xml_escape(colour)
          << "\" stroke-width=\"3\"/>\n";
      o << "<text x=\"" << num(x + 19) << "\" y=\"" << num(y + 1) << "\">" << xml_escape(name)
        << "</text>\n";
      y += 17;
    };
    for (std::size_t i : listed)
      entry(
          colour_of(c, i), c.series[i].name,
          c.series[i].style == SeriesStyle::Bars || c.series[i].style == SeriesStyle::StackedArea);
    if (has_bands_entry) entry(c.bands.front().color, c.band_label, true);
  }
  o << "</svg>\n";
  return o.str();
}

void write_chart_svg(const std::string& path, const Chart& chart) {
  const std::string svg = chart_svg(chart);
  AtomicFile f(path);
  f.write(svg.data(), svg.size());
  f.commit();
}

}  // namespace lfc::io
