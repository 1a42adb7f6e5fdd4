#include "vtklfc/io/chart.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"
#include "vtklfc/io/image_io.h"

namespace lfc::io {

namespace {

const Rgb8 kRed{220, 0, 0};
const Rgb8 kBlue{0, 0, 220};

Rgb8 pixel(const ImageRGBA8& img, int x, int y) {
  const std::uint8_t* p = img.at(x, y);
  return {p[0], p[1], p[2]};
}

Rgb8 pixel_at(const ImageRGBA8& img, double px, double py) {
  return pixel(img, int(std::floor(px)), int(std::floor(py)));
}

int count_color(const ImageRGBA8& img, Rgb8 c, int x0, int y0, int x1, int y1) {
  int n = 0;
  for (int y = std::max(0, y0); y < std::min(img.height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x1); ++x) n += pixel(img, x, y) == c;
  return n;
}

// Pixels that are neither white nor light grid grey: ink.
int count_ink(const ImageRGBA8& img, int x0, int y0, int x1, int y1) {
  int n = 0;
  for (int y = std::max(0, y0); y < std::min(img.height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x1); ++x) {
      const Rgb8 p = pixel(img, x, y);
      n += p.r < 200 || p.g < 200 || p.b < 200;
    }
  return n;
}

ChartSeries series(const std::string& name, std::vector<double> x, std::vector<double> y,
                   Rgb8 color, SeriesStyle style = SeriesStyle::Line) {
  ChartSeries s;
  s.name = name;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.style = style;
  s.line_width = 3.0;
  return s;
}

Chart two_lines() {
  Chart c;
  c.title = "Two lines";
  c.x_label = "frame";
  c.y_label = "SSIM";
  std::vector<double> x, lo, hi;
  for (int i = 0; i <= 20; ++i) {
    x.push_back(i);
    lo.push_back(0.2 + 0.01 * i);
    hi.push_back(0.8 - 0.005 * i);
  }
  c.series = {series("low", x, lo, kRed), series("high", x, hi, kBlue)};
  return c;
}

}  // namespace

TEST(Chart, RendersNonBlankWithTitleAxesAndTicks) {
  ChartLayout L;
  const ImageRGBA8 img = render_chart(two_lines(), &L);
  ASSERT_EQ(img.width, 800);
  ASSERT_EQ(img.height, 500);
  for (std::size_t i = 3; i < img.pixels.size(); i += 4) ASSERT_EQ(img.pixels[i], 255);  // opaque
  EXPECT_GT(count_ink(img, 0, 0, img.width, L.plot_y0), 100);                            // title
  EXPECT_GT(count_ink(img, 0, 0, L.plot_x0, img.height), 200);              // y ticks and title
  EXPECT_GT(count_ink(img, 0, L.plot_y1 + 1, img.width, img.height), 200);  // x ticks and title
  EXPECT_TRUE(L.has_data);
  EXPECT_LT(L.plot_x0, L.plot_x1);
  EXPECT_LT(L.plot_y0, L.plot_y1);
  // Axis ranges cover the data and end on whole ticks.
  EXPECT_LE(L.x_min, 0.0);
  EXPECT_GE(L.x_max, 20.0);
  EXPECT_LE(L.y_min, 0.2);
  EXPECT_GE(L.y_max, 0.8);
  EXPECT_EQ(L.x_min, 0.0);
  EXPECT_EQ(L.x_max, 20.0);
}

TEST(Chart, SeriesPixelsLandWhereTheDataSays) {
  const Chart c = two_lines();
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  for (int i = 1; i < 20; i += 3) {
    EXPECT_EQ(pixel_at(img, L.px(i), L.py(c.series[0].y[i])), kRed) << i;
    EXPECT_EQ(pixel_at(img, L.px(i), L.py(c.series[1].y[i])), kBlue) << i;
    // Halfway between the two lines there is neither colour.
    const double mid = 0.5 * (c.series[0].y[i] + c.series[1].y[i]);
    const Rgb8 p = pixel_at(img, L.px(i), L.py(mid));
    EXPECT_NE(p, kRed);
    EXPECT_NE(p, kBlue);
  }
  // Larger values are drawn higher up.
  EXPECT_LT(L.py(0.8), L.py(0.2));
  // Each colour appears only inside the plot area or the legend.
  const int red_total = count_color(img, kRed, 0, 0, img.width, img.height);
  const int red_plot = count_color(img, kRed, L.plot_x0, L.plot_y0, L.plot_x1, L.plot_y1);
  EXPECT_GT(red_plot, 500);
  EXPECT_EQ(red_total, red_plot);
}

TEST(Chart, LegendListsEverySeriesAwayFromTheData) {
  const Chart c = two_lines();
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  ASSERT_LT(L.legend_x0, L.legend_x1);
  ASSERT_LT(L.legend_y0, L.legend_y1);
  EXPECT_GT(count_color(img, kRed, L.legend_x0, L.legend_y0, L.legend_x1, L.legend_y1), 10);
  EXPECT_GT(count_color(img, kBlue, L.legend_x0, L.legend_y0, L.legend_x1, L.legend_y1), 10);
  EXPECT_GT(count_ink(img, L.legend_x0, L.legend_y0, L.legend_x1, L.legend_y1), 100);  // names
  // No data point hides under the legend.
  for (const ChartSeries& s : c.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double x = L.px(s.x[i]), y = L.py(s.y[i]);
      EXPECT_FALSE(x >= L.legend_x0 && x < L.legend_x1 && y >= L.legend_y0 && y < L.legend_y1);
    }
  Chart none = c;
  none.legend = LegendPosition::None;
  ChartLayout N;
  render_chart(none, &N);
  EXPECT_EQ(N.legend_x1 - N.legend_x0, 0);
  // Unnamed series are left out of the legend; with none named there is no legend.
  Chart unnamed = c;
  for (auto& s : unnamed.series) s.name.clear();
  ChartLayout U;
  render_chart(unnamed, &U);
  EXPECT_EQ(U.legend_x1 - U.legend_x0, 0);
}

TEST(Chart, ScatterPointsWithLabels) {
  Chart c;
  c.title = "Speed vs accuracy";
  ChartSeries s = series("settings", {10, 20, 40}, {0.9, 0.7, 0.5}, kRed, SeriesStyle::Points);
  s.point_labels = {"a", "b", "c"};
  c.series = {s};
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(pixel_at(img, L.px(s.x[i]), L.py(s.y[i])), kRed) << i;
    // Labels to the right of each point.
    const int x = int(L.px(s.x[i]));
    const int y = int(L.py(s.y[i]));
    EXPECT_GT(count_ink(img, x + 8, y - 10, x + 30, y + 10), 3) << i;
  }
  // Points are not joined.
  const double mx = 0.5 * (L.px(10) + L.px(20)), my = 0.5 * (L.py(0.9) + L.py(0.7));
  EXPECT_NE(pixel_at(img, mx, my), kRed);
  // Point discs stay inside the axes: the range is padded around the data.
  EXPECT_LT(L.x_min, 10.0);
  EXPECT_GT(L.x_max, 40.0);
}

TEST(Chart, LogYSpacesDecadesEquallyAndSkipsNonPositiveValues) {
  Chart c;
  c.log_y = true;
  c.series = {series("decay", {0, 1, 2, 3, 4, 5}, {1000, 100, 10, 1, 0, -5}, kBlue)};
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  EXPECT_TRUE(L.has_data);
  EXPECT_LE(L.y_min, 1.0);
  EXPECT_GE(L.y_max, 1000.0);
  EXPECT_NEAR(L.py(10) - L.py(100), L.py(100) - L.py(1000), 1e-9);
  EXPECT_EQ(pixel_at(img, L.px(2), L.py(10)), kBlue);
  EXPECT_EQ(pixel_at(img, L.px(0.5), L.py(std::sqrt(1000.0 * 100.0))), kBlue);  // log midpoint
  // y = 0 and y = -5 are not drawn, so nothing blue past x = 3.
  EXPECT_EQ(count_color(img, kBlue, int(L.px(3.3)), L.plot_y0, L.plot_x1, L.plot_y1), 0);
}

TEST(Chart, NaNBreaksTheLineAndEmptyDataSaysSo) {
  Chart c;
  c.series = {series("gap", {0, 1, 2, 3, 4, 5, 6}, {1, 1, 1, NAN, 1, 1, 1}, kRed)};
  c.y_range = std::make_pair(0.0, 2.0);
  ChartLayout L;
  ImageRGBA8 img = render_chart(c, &L);
  EXPECT_EQ(pixel_at(img, L.px(1.5), L.py(1)), kRed);
  EXPECT_NE(pixel_at(img, L.px(3), L.py(1)), kRed);  // no segment through the NaN
  EXPECT_EQ(pixel_at(img, L.px(4.5), L.py(1)), kRed);
  c.series[0].x[5] = INFINITY;
  EXPECT_NO_THROW(render_chart(c));

  for (const auto& data : {std::vector<double>{}, std::vector<double>{NAN, NAN}}) {
    Chart e;
    e.title = "empty";
    e.series = {series("nothing", data, data, kRed)};
    ChartLayout EL;
    const ImageRGBA8 empty = render_chart(e, &EL);
    EXPECT_FALSE(EL.has_data);
    // "no data" is written in the middle of the plot.
    const int cx = (EL.plot_x0 + EL.plot_x1) / 2, cy = (EL.plot_y0 + EL.plot_y1) / 2;
    EXPECT_GT(count_ink(empty, cx - 60, cy - 15, cx + 60, cy + 15), 50);
  }
  Chart no_series;
  EXPECT_NO_THROW(render_chart(no_series));
}

TEST(Chart, FixedRangesClipDataToThePlot) {
  Chart c;
  c.series = {series("wild", {0, 1, 2, 3}, {0.5, 1e300, -1e300, 0.5}, kRed)};
  c.x_range = std::make_pair(0.0, 3.0);
  c.y_range = std::make_pair(0.0, 1.0);
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  EXPECT_EQ(L.y_min, 0.0);
  EXPECT_EQ(L.y_max, 1.0);
  const int total = count_color(img, kRed, 0, 0, img.width, img.height);
  const int inside = count_color(img, kRed, L.plot_x0, L.plot_y0, L.plot_x1, L.plot_y1);
  const int legend = count_color(img, kRed, L.legend_x0, L.legend_y0, L.legend_x1, L.legend_y1);
  EXPECT_GT(inside, 0);
  EXPECT_EQ(total, inside);
  EXPECT_GT(legend, 0);
}

TEST(Chart, BadInputIsRejectedWithItsName) {
  Chart c = two_lines();
  c.series[1].y.pop_back();
  try {
    render_chart(c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'high'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Two lines"), std::string::npos) << e.what();
  }
  c = two_lines();
  c.series[0].point_labels = {"only one"};
  EXPECT_THROW(render_chart(c), Error);
  c = two_lines();
  c.width = 100;
  EXPECT_THROW(render_chart(c), Error);
  c = two_lines();
  c.height = 100000;
  EXPECT_THROW(render_chart(c), Error);
  c = two_lines();
  c.y_range = std::make_pair(1.0, 1.0);
  EXPECT_THROW(render_chart(c), Error);
  c.y_range = std::make_pair(0.0, double(NAN));
  EXPECT_THROW(render_chart(c), Error);
  c.y_range = std::make_pair(0.0, 10.0);
  c.log_y = true;
  EXPECT_THROW(render_chart(c), Error);  // log axis from 0
  c = two_lines();
  c.series[0].line_width = NAN;
  EXPECT_THROW(render_chart(c), Error);
  c = two_lines();
  c.text_scale = 12;  // too big a font for 800 x 500: no room for the plot
  EXPECT_THROW(render_chart(c), Error);
}

TEST(Chart, DegenerateDataStillGetsAnAxis) {
  Chart c;
  c.series = {series("one point", {5}, {7}, kRed, SeriesStyle::Points)};
  ChartLayout L;
  const ImageRGBA8 img = render_chart(c, &L);
  EXPECT_LT(L.x_min, 5.0);
  EXPECT_GT(L.x_max, 5.0);
  EXPECT_LT(L.y_min, 7.0);
  EXPECT_GT(L.y_max, 7.0);
  EXPECT_EQ(pixel_at(img, L.px(5), L.py(7)), kRed);
}

TEST(Chart, LongTitlesAreFittedToSmallCharts) {
  Chart c = two_lines();
  c.width = 200;
  c.height = 140;
  c.title = std::string(200, 'W');
  c.x_label = std::string(100, 'x');
  EXPECT_NO_THROW(render_chart(c));
}

TEST(Chart, WritesAPng) {
  const auto path = (std::filesystem::temp_directory_path() / "lfc_chart_test.png").string();
  const Chart c = two_lines();
  write_chart_png(path, c);
  const ImageRGBA8 back = read_png(path);
  EXPECT_EQ(back.pixels, render_chart(c).pixels);
  std::filesystem::remove(path);
}

TEST(ChartFont, GlyphsCoverPrintableAscii) {
  for (int c = 32; c <= 126; ++c) {
    const std::uint8_t* rows = glyph_rows(char(c));
    ASSERT_NE(rows, nullptr) << c;
    int bits = 0;
    for (int r = 0; r < kGlyphRows; ++r) {
      ASSERT_EQ(rows[r] & ~0x1f, 0) << c;  // five columns only
      bits += __builtin_popcount(rows[r]);
    }
    if (c == ' ')
      EXPECT_EQ(bits, 0);
    else
      EXPECT_GT(bits, 0) << char(c);
  }
  EXPECT_EQ(glyph_rows('\x7f'), nullptr);
  EXPECT_EQ(glyph_rows('\n'), nullptr);
  // Distinct glyphs for characters that are easy to confuse.
  for (auto [a, b] : {std::pair{'0', 'O'}, {'1', 'l'}, {'5', 'S'}, {'8', 'B'}, {'-', '_'}})
    EXPECT_NE(std::memcmp(glyph_rows(a), glyph_rows(b), kGlyphRows), 0) << a << b;
}

TEST(ChartFont, DrawsGlyphBitsAtScaleAndTurned) {
  EXPECT_EQ(text_width("", 2), 0);
  EXPECT_EQ(text_width("abc", 1), 17);
  EXPECT_EQ(text_width("abc", 2), 34);
  EXPECT_EQ(text_width("\xc2\xb5m", 1), 11);  // "µm": one box for the two-byte character
  ImageRGBA8 img(20, 20, 255);
  draw_text(img, 2, 3, "F", Rgb8{0, 0, 0}, 2);
  const std::uint8_t* f = glyph_rows('F');
  for (int r = 0; r < kGlyphRows; ++r)
    for (int col = 0; col < kGlyphWidth; ++col) {
      const bool set = f[r] & (0x10 >> col);
      for (int k = 0; k < 4; ++k) {
        const int x = 2 + 2 * col + (k & 1), y = 3 + 2 * r + (k >> 1);
        ASSERT_EQ(img.at(x, y)[0], set ? 0 : 255) << r << "," << col;
      }
    }
  // Turned counter-clockwise: the glyph's top row runs up the left column.
  ImageRGBA8 v(12, 12, 255);
  draw_text(v, 0, 0, "F", Rgb8{0, 0, 0}, 1, true);
  for (int r = 0; r < kGlyphRows; ++r)
    for (int col = 0; col < kGlyphWidth; ++col)
      ASSERT_EQ(v.at(r, kGlyphWidth - 1 - col)[0], (f[r] & (0x10 >> col)) ? 0 : 255);
  // Text partly outside the image is clipped, not a crash.
  draw_text(img, -7, 15, "clipped text", Rgb8{0, 0, 0}, 3);
}

}  // namespace lfc::io
