// PNG line and scatter charts for reports and benchmarks, without VTK or X: axes with
// "nice" ticks and numeric labels, axis titles, a title, several coloured series (lines,
// points or both; optional point labels), a legend, optional log y. Series are drawn
// antialiased; text uses the bitmap font of chart_font.h.
//
// Bad data never crashes or silently misleads: a point with a non-finite coordinate (or
// y <= 0 on a log axis) is left out and breaks its line; a chart without any drawable point
// shows its axes and "no data"; mismatched x/y lengths, a bad size or a bad fixed range
// throw lfc::Error naming the chart and the series.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "vtklfc/core/image.h"
#include "vtklfc/io/chart_font.h"

namespace lfc::io {

enum class SeriesStyle { Line, Points, LineAndPoints };

struct ChartSeries {
  std::string name;  ///< legend entry (series without a name are not listed)
  std::vector<double> x;
  std::vector<double> y;
  std::optional<Rgb8> color;  ///< default: chart_color(index of the series)
  SeriesStyle style = SeriesStyle::Line;
  double line_width = 2.0;    ///< pixels at scale 1 (multiplied by the chart's text scale)
  double point_radius = 3.0;  ///< pixels at scale 1
  std::vector<std::string> point_labels;  ///< optional, drawn beside each point
};

enum class LegendPosition { Auto, TopRight, TopLeft, BottomRight, BottomLeft, None };

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<ChartSeries> series;
  bool log_y = false;
  std::optional<std::pair<double, double>> x_range;  ///< fixed [min, max], else from data
  std::optional<std::pair<double, double>> y_range;
  int width = 800;   ///< at least 160
  int height = 500;  ///< at least 120
  /// Text scale (glyph pixel size); 0 picks one from the size (2 for 800 x 500).
  int text_scale = 0;
  LegendPosition legend = LegendPosition::Auto;  ///< Auto: the corner covering least data
};

/// The default colour of series i (ten distinct colours, then repeating).
Rgb8 chart_color(int i);

/// Where the plot area and axes ended up, for tests and for callers that annotate.
struct ChartLayout {
  int plot_x0 = 0, plot_y0 = 0, plot_x1 = 0, plot_y1 = 0;  ///< plot area, pixels [x0, x1)
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;       ///< axis ranges (data units)
  bool log_y = false;
  bool has_data = false;
  int legend_x0 = 0, legend_y0 = 0, legend_x1 = 0, legend_y1 = 0;  ///< empty if no legend
  /// Pixel position of a data point (may lie outside the plot area).
  double px(double x) const;
  double py(double y) const;
};

/// Renders the chart as an opaque RGBA image; `layout`, when given, receives the layout.
ImageRGBA8 render_chart(const Chart& chart, ChartLayout* layout = nullptr);
/// Renders and writes a PNG atomically.
void write_chart_png(const std::string& path, const Chart& chart);

}  // namespace lfc::io
