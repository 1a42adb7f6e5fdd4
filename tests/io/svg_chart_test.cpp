#include "vtklfc/io/svg_chart.h"

#include <cmath>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace {

using lfc::io::Chart;
using lfc::io::ChartSeries;
using lfc::io::SeriesStyle;

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

ChartSeries series(const std::string& name, std::vector<double> x, std::vector<double> y) {
  ChartSeries s;
  s.name = name;
  s.x = std::move(x);
  s.y = std::move(y);
  return s;
}

Chart two_lines() {
  Chart c;
  c.title = "Two <lines> & more";
  c.x_label = "frame";
  c.y_label = "SSIM";
  ChartSeries a = series("first", {0, 1, 2, 3}, {0.5, 0.6, 0.7, 0.8});
  ChartSeries b = series("second", {0, 1, 2, 3}, {0.9, 0.8, 0.7, 0.6});
  b.style = SeriesStyle::LineAndPoints;
  c.series = {a, b};
  return c;
}

TEST(SvgChart, IsOneSvgElementWithEscapedText) {
  const std::string svg = lfc::io::chart_svg(two_lines());
  EXPECT_EQ(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u);
  EXPECT_EQ(count(svg, "<svg"), 1u);
  EXPECT_EQ(count(svg, "</svg>"), 1u);
  EXPECT_NE(svg.find("Two &lt;lines&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(svg.find("<lines>"), std::string::npos);
  EXPECT_EQ(count(svg, "<path d=\"M"), 2u) << "one line per series";
  EXPECT_EQ(count(svg, "<circle"), 4u) << "points of the second series only";
  EXPECT_NE(svg.find(">first</text>"), std::string::npos) << "legend";
  EXPECT_NE(svg.find(">second</text>"), std::string::npos);
}

TEST(SvgChart, NonFiniteAndNonPositiveOnLogAxisBreakTheLine) {
  Chart c;
  c.log_x = true;
  ChartSeries s = series("s", {1, 10, 0, 1000, 1e4}, {1, 2, 3, std::nan(""), 5});
  c.series = {s};
  const std::string svg = lfc::io::chart_svg(c);
  // Points 1, 10 then a gap (x = 0 on a log axis, y = NaN), then 1e4 alone.
  const std::size_t d = svg.find("<path d=\"");
  ASSERT_NE(d, std::string::npos);
  const std::string path = svg.substr(d + 9, svg.find('"', d + 9) - d - 9);
  EXPECT_EQ(count(path, "M"), 2u) << path;
  EXPECT_EQ(count(path, "L"), 1u) << path;
  EXPECT_NE(svg.find(">1000</text>"), std::string::npos) << "decade ticks";
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(SvgChart, StackedAreasAreCumulativeAndBandsAreShaded) {
  Chart c;
  c.y_range = std::make_pair(0.0, 1.0);
  ChartSeries a = series("full", {0, 1, 2}, {0.5, 0.5, 0.5});
  ChartSeries b = series("preview", {0, 1, 2}, {0.5, 0.5, 0.5});
  a.style = b.style = SeriesStyle::StackedArea;
  c.series = {a, b};
  c.bands = {{0.5, 1.5, "#dddddd"}};
  c.band_label = "idle";
  const std::string svg = lfc::io::chart_svg(c);
  EXPECT_EQ(count(svg, "<polygon"), 2u);
  EXPECT_EQ(count(svg, "fill=\"#dddddd\""), 2u) << "the band and its legend entry";
  // The second area's top edge is at y = 1: the plot's top.
  const std::smatch m = [&] {
    std::smatch r;
    std::regex_search(svg, r,
                      std::regex("clipPath id=\"[^\"]+\"><rect x=\"[0-9.]+\" y=\"([0-9.]+)\""));
    return r;
  }();
  ASSERT_EQ(m.size(), 2u);
  const std::string top = m[1].str();
  const std::size_t second = svg.find("<polygon", svg.find("<polygon") + 1);
  EXPECT_NE(svg.find("," + top + " ", second), std::string::npos) << svg;
}

TEST(SvgChart, NoDataShowsAxesAndSaysSo) {
  Chart c;
  c.series = {series("empty", {}, {})};
  EXPECT_NE(lfc::io::chart_svg(c).find("no data"), std::string::npos);
  EXPECT_NE(lfc::io::chart_svg(Chart{}).find("no data"), std::string::npos);
}

TEST(SvgChart, BadInputThrowsNamingChartAndSeries) {
  Chart c = two_lines();
  c.series[1].y.pop_back();
  try {
    lfc::io::chart_svg(c);
    FAIL();
  } catch (const lfc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("series 'second'"), std::string::npos) << e.what();
  }
  Chart small = two_lines();
  small.width = 50;
  EXPECT_THROW(lfc::io::chart_svg(small), lfc::Error);
  Chart range = two_lines();
  range.y_range = std::make_pair(1.0, 1.0);
  EXPECT_THROW(lfc::io::chart_svg(range), lfc::Error);
  Chart areas = two_lines();
  areas.series[0].style = areas.series[1].style = SeriesStyle::StackedArea;
  areas.series[1].x = {0, 1, 2, 4};
  EXPECT_THROW(lfc::io::chart_svg(areas), lfc::Error);
}

}  // namespace
