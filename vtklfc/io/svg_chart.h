// Charts as SVG text, the one chart code path of every command (`bench strategies`,
// `bench pipeline`, `lightfield curve`, `report`): a report embeds the SVG inline in its
// HTML, the other commands write it as a .svg file that any browser shows. Axes with
// "nice" ticks (linear, or decades on a log axis), a title, axis titles, several coloured
// series (lines, points, both, bars, or stacked areas), shaded x intervals (idle gaps), point
// labels and a legend. Pure text generation: no VTK, no X, no font of its own.
//
// Bad data never crashes or silently misleads: a point with a non-finite coordinate (or a
// coordinate <= 0 on a log axis) is left out and breaks its line; a chart without any
// drawable point shows its axes and "no data"; mismatched lengths or a bad size throw
// lfc::Error naming the chart and the series.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace lfc::io {

enum class SeriesStyle {
  Line,
  Points,
  LineAndPoints,
  Bars,         ///< one bar per x, as wide as the smallest x spacing
  StackedArea,  ///< stacked on the stacked-area series before it (same x for all of them)
};

struct ChartSeries {
  std::string name;  ///< legend entry (series without a name are not listed)
  std::vector<double> x;
  std::vector<double> y;
  std::string color;  ///< CSS colour; empty: chart_color(index of the series)
  SeriesStyle style = SeriesStyle::Line;
  double line_width = 1.5;
  double point_radius = 3.5;
  bool dashed = false;
  std::vector<std::string> point_labels;  ///< optional, drawn beside each point
};

/// A shaded interval of x (e.g. the idle gaps of a trace).
struct ChartBand {
  double x0 = 0, x1 = 0;
  std::string color = "#e8e8e8";
};

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<ChartSeries> series;
  std::vector<ChartBand> bands;
  std::string band_label;  ///< legend entry of the bands (empty: none)
  bool log_x = false;
  bool log_y = false;
  std::optional<std::pair<double, double>> x_range;  ///< fixed [min, max], else from data
  std::optional<std::pair<double, double>> y_range;
  int width = 800;   ///< at least 160
  int height = 450;  ///< at least 120
  bool legend = true;
};

/// The default colour of series i (ten distinct colours, then repeating).
std::string chart_color(int i);

/// The chart as one <svg> element (with xmlns, so it is also a valid .svg file).
std::string chart_svg(const Chart& chart);
/// Writes the chart as an .svg file atomically.
void write_chart_svg(const std::string& path, const Chart& chart);

/// `text` with &, <, >, " and ' escaped for XML and HTML.
std::string xml_escape(const std::string& text);

}  // namespace lfc::io
