#include "cli/plot/svg_plot.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace sigmad::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size())) {
    ++n;
  }
  return n;
}

// A minimal XML check: one root element, every start tag closed in order.
// Returns "" when well formed, else what went wrong.
std::string CheckTags(const std::string& svg) {
  std::vector<std::string> open;
  int roots = 0;
  std::size_t i = 0;
  while ((i = svg.find('<', i)) != std::string::npos) {
    const std::size_t end = svg.find('>', i);
    if (end == std::string::npos) return "unterminated tag";
    const std::string tag = svg.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty()) return "empty tag";
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name) return "unexpected </" + name;
      open.pop_back();
      continue;
    }
    std::size_t n = 0;
    while (n < tag.size() &&
           (std::isalnum(static_cast<unsigned char>(tag[n])) || tag[n] == '-' ||
            tag[n] == ':')) {
      ++n;
    }
    if (n == 0) return "bad tag <" + tag;
    if (open.empty()) ++roots;
    if (tag.back() != '/') open.push_back(tag.substr(0, n));
  }
  if (!open.empty()) return "unclosed <" + open.back();
  if (roots != 1) return "root elements: " + std::to_string(roots);
  return "";
}

// The points="..." lists of every polyline, as pixel pairs.
std::vector<std::vector<std::pair<double, double>>> Polylines(
    const std::string& svg) {
  std::vector<std::vector<std::pair<double, double>>> lines;
  const std::string key = "points=\"";
  for (std::size_t at = svg.find(key); at != std::string::npos;
       at = svg.find(key, at + 1)) {
    const std::size_t begin = at + key.size();
    const std::string list = svg.substr(begin, svg.find('"', begin) - begin);
    std::vector<std::pair<double, double>> pts;
    std::size_t p = 0;
    while (p < list.size()) {
      std::size_t used = 0;
      const double x = std::stod(list.substr(p), &used);
      p += used + 1;  // ','
      const double y = std::stod(list.substr(p), &used);
      p += used + 1;  // ' '
      pts.emplace_back(x, y);
    }
    lines.push_back(pts);
  }
  return lines;
}

Series Line(std::vector<double> x, std::vector<double> y,
            std::string label = "") {
  Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  return s;
}

Series Dots(std::vector<double> x, std::vector<double> y) {
  Series s = Line(std::move(x), std::move(y), "dots");
  s.points = true;
  return s;
}

LineChart SampleChart() {
  LineChart chart;
  chart.title = "RMSE over time";
  chart.x_label = "step";
  chart.y_label = "RMSE [m]";
  std::vector<double> t, a, b;
  for (int i = 0; i <= 50; ++i) {
    t.push_back(i);
    a.push_back(0.003 + 0.067 * i / 50.0);
    b.push_back(0.05 * std::exp(-i / 20.0) + 0.004);
  }
  chart.series.push_back(Line(t, a, "isam2"));
  chart.series.push_back(Line(t, b, "batch"));
  return chart;
}

TEST(SvgPlot, IsOneWellFormedSvgElement) {
  const std::string svg = RenderSvg(SampleChart());
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  ASSERT_GE(svg.size(), 6u);
  EXPECT_EQ(svg.substr(svg.size() - 6), "</svg>");
  EXPECT_EQ(CheckTags(svg), "");
  EXPECT_NE(svg.find("width=\"720\""), std::string::npos);
  EXPECT_NE(svg.find("height=\"440\""), std::string::npos);
  EXPECT_NE(svg.find("xmlns=\"http://www.w3.org/2000/svg\""),
            std::string::npos);
}

TEST(SvgPlot, OnePolylinePerLineSeriesAndOneCirclePerPoint) {
  LineChart chart = SampleChart();
  chart.series.push_back(Line({}, {}, "empty"));
  chart.series.push_back(Dots({1, 2, 3, 4, 5}, {0.01, 0.02, 0.03, 0.02, 0.01}));
  const std::string svg = RenderSvg(chart);
  EXPECT_EQ(Count(svg, "<polyline"), 2);
  EXPECT_EQ(Count(svg, "<circle"), 5);
  EXPECT_EQ(CheckTags(svg), "");
  for (const auto& line : Polylines(svg)) EXPECT_EQ(line.size(), 51u);
}

TEST(SvgPlot, NonFinitePointsAreSkippedAndBreakTheLine) {
  LineChart chart;
  chart.series.push_back(Line({0, 1, 2, 3, 4, 5}, {1, 2, kNaN, 3, 4, 5}));
  chart.series.push_back(Dots({0, 1, 2, 3}, {1, kInf, 2, -kInf}));
  const std::string svg = RenderSvg(chart);
  const auto lines = Polylines(svg);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].size(), 2u);
  EXPECT_EQ(lines[1].size(), 3u);
  EXPECT_EQ(Count(svg, "<circle"), 2);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_EQ(CheckTags(svg), "");
}

TEST(SvgPlot, AnIsolatedPointIsDrawnAsADot) {
  LineChart chart;
  chart.series.push_back(Line({0, 1, 2}, {kNaN, 2, kNaN}));
  const auto lines = Polylines(RenderSvg(chart));
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].size(), 2u);
  EXPECT_EQ(lines[0][0], lines[0][1]);
}

TEST(SvgPlot, EmptyChartsAndSeriesRender) {
  for (const LineChart& chart :
       {LineChart{}, LineChart{"t", "x", "y", {Series{}}, true, true, false},
        LineChart{"t", "x", "y", {Series{}}, false, false, true}}) {
    const std::string svg = RenderSvg(chart);
    EXPECT_EQ(CheckTags(svg), "");
    EXPECT_EQ(Count(svg, "<polyline"), 0);
    EXPECT_EQ(Count(svg, "<circle"), 0);
    EXPECT_EQ(svg.find("nan"), std::string::npos);
  }
}

TEST(SvgPlot, TextIsPresentAndEscaped) {
  LineChart chart;
  chart.title = "RMSE <t> & r";
  chart.x_label = "x < 5 & \"y\"";
  chart.y_label = "err & <m>";
  chart.series.push_back(Line({0, 1}, {0, 1}, "a<b>&c"));
  chart.series[0].color = "#123456";
  const std::string svg = RenderSvg(chart);
  EXPECT_NE(svg.find(">RMSE &lt;t&gt; &amp; r</text>"), std::string::npos);
  EXPECT_NE(svg.find(">x &lt; 5 &amp; &quot;y&quot;</text>"),
            std::string::npos);
  EXPECT_NE(svg.find(">err &amp; &lt;m&gt;</text>"), std::string::npos);
  EXPECT_NE(svg.find(">a&lt;b&gt;&amp;c</text>"), std::string::npos);
  EXPECT_EQ(svg.find("<t>"), std::string::npos);
  EXPECT_EQ(svg.find("& r"), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#123456\""), std::string::npos);
  EXPECT_EQ(CheckTags(svg), "");
}

TEST(SvgPlot, LegendAvoidsTheData) {
  LineChart chart;
  chart.series.push_back(Line({0, 1}, {0, 1}, "rising"));  // crosses top-right
  const std::string svg = RenderSvg(chart);
  const std::size_t box = svg.find("fill-opacity=\"0.85\"");
  ASSERT_NE(box, std::string::npos);
  const std::size_t rect = svg.rfind("<rect x=\"", box);
  const double x = std::stod(svg.substr(rect + 9));
  const double y = std::stod(svg.substr(svg.find("y=\"", rect) + 3));
  EXPECT_LT(x, 360);  // top-left
  EXPECT_LT(y, 220);
  EXPECT_EQ(RenderSvg(LineChart{}).find("fill-opacity"), std::string::npos);
}

TEST(SvgPlot, SeriesWithoutColourCycleThroughEightPaletteColours) {
  std::vector<std::string> seen;
  for (std::size_t i = 0; i < 8; ++i) {
    const std::string c(PaletteColor(i));
    EXPECT_EQ(c.size(), 7u);
    for (const auto& s : seen) EXPECT_NE(s, c);
    seen.push_back(c);
  }
  EXPECT_EQ(PaletteColor(8), PaletteColor(0));
  LineChart chart;
  for (int i = 0; i < 9; ++i)
    chart.series.push_back(Line({0, 1}, {i + 0.0, i + 1.0}));
  const std::string svg = RenderSvg(chart);
  EXPECT_EQ(Count(svg, "stroke=\"" + seen[0] + "\""), 2);
  for (std::size_t i = 1; i < 8; ++i) {
    EXPECT_EQ(Count(svg, "stroke=\"" + seen[i] + "\""), 1);
  }
}

TEST(SvgPlot, LogAxesSkipNonPositiveValues) {
  LineChart chart;
  chart.log_x = true;
  chart.log_y = true;
  chart.series.push_back(Dots({1, 2, 3, 4, 5, 6}, {-1, 0, 1, 10, 100, 1e4}));
  chart.series.push_back(Line({0, 1, 10, 100}, {1, 2, 3, 4}));
  const std::string svg = RenderSvg(chart);
  EXPECT_EQ(Count(svg, "<circle"), 4);
  const auto lines = Polylines(svg);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].size(), 3u);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_NE(svg.find(">1000</text>"), std::string::npos);  // decade labels
  EXPECT_EQ(CheckTags(svg), "");

  LineChart nothing;
  nothing.log_y = true;
  nothing.series.push_back(Line({0, 1}, {-1, 0}));
  const std::string empty = RenderSvg(nothing);
  EXPECT_EQ(Count(empty, "<polyline"), 0);
  EXPECT_EQ(CheckTags(empty), "");
}

TEST(SvgPlot, LogAxisPlacesDecadesEvenly) {
  LineChart chart;
  chart.log_y = true;
  chart.series.push_back(Line({0, 1, 2}, {1, 10, 100}));
  const auto lines = Polylines(RenderSvg(chart));
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].size(), 3u);
  const double d1 = lines[0][0].second - lines[0][1].second;
  const double d2 = lines[0][1].second - lines[0][2].second;
  EXPECT_GT(d1, 50);
  EXPECT_NEAR(d1, d2, 0.02);
}

void ExpectTicks(const std::vector<double>& got,
                 const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_DOUBLE_EQ(got[i], want[i]) << "tick " << i;
  }
}

TEST(NiceTicks, UnitRange) {
  ExpectTicks(NiceTicks(0, 1, 5), {0, 0.2, 0.4, 0.6, 0.8, 1});
  ExpectTicks(NiceTicks(0, 1, 10),
              {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1});
  ExpectTicks(NiceTicks(1, 0, 2), {0, 0.5, 1});
}

TEST(NiceTicks, SmallRangeIsCoveredByCleanSteps) {
  const std::vector<double> t = NiceTicks(0.003, 0.07, 5);
  ExpectTicks(t, {0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07});
  EXPECT_EQ(t[3], 0.03);  // exactly the double nearest 0.03
  const std::vector<double> t2 = NiceTicks(0.003, 0.07, 3);
  ExpectTicks(t2, {0, 0.02, 0.04, 0.06, 0.08});
}

TEST(NiceTicks, CoversTheRangeWithOneStepOf125) {
  const std::vector<std::pair<double, double>> ranges = {
      {-3, 7}, {1, 10000}, {-0.5, -0.49}, {123456, 123999}, {1e-9, 3e-9}};
  for (const auto& [lo, hi] : ranges) {
    for (int target = 2; target <= 10; ++target) {
      const std::vector<double> t = NiceTicks(lo, hi, target);
      ASSERT_GE(t.size(), 2u) << lo << " " << hi;
      EXPECT_LE(t.front(), lo + std::abs(lo) * 1e-12);
      EXPECT_GE(t.back(), hi - std::abs(hi) * 1e-12);
      EXPECT_LE(static_cast<int>(t.size()), 2 * target + 2);
      const double step = t[1] - t[0];
      for (std::size_t i = 1; i < t.size(); ++i) {
        EXPECT_NEAR(t[i] - t[i - 1], step, step * 1e-6);
      }
      const double mantissa = step / std::pow(10, std::floor(std::log10(step)));
      const bool nice = std::abs(mantissa - 1) < 1e-6 ||
                        std::abs(mantissa - 2) < 1e-6 ||
                        std::abs(mantissa - 5) < 1e-6;
      EXPECT_TRUE(nice) << "step " << step;
    }
  }
  ExpectTicks(NiceTicks(-3, 7, 5), {-4, -2, 0, 2, 4, 6, 8});
  ExpectTicks(NiceTicks(1, 10000, 5), {0, 2000, 4000, 6000, 8000, 10000});
}

TEST(NiceTicks, DegenerateAndInvalidRanges) {
  const std::vector<double> five = NiceTicks(5, 5, 5);
  ASSERT_GE(five.size(), 2u);
  EXPECT_LT(five.front(), 5);
  EXPECT_GT(five.back(), 5);
  const std::vector<double> zero = NiceTicks(0, 0, 4);
  ASSERT_GE(zero.size(), 2u);
  EXPECT_LT(zero.front(), 0);
  EXPECT_GT(zero.back(), 0);
  EXPECT_TRUE(NiceTicks(kNaN, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(0, kInf, 5).empty());
  EXPECT_FALSE(NiceTicks(0, 1, 0).empty());
}

TEST(LogTicks, Decades) {
  ExpectTicks(LogTicks(1, 10000, 5), {1, 10, 100, 1000, 10000});
  ExpectTicks(LogTicks(1.5, 9000, 5), {1, 10, 100, 1000, 10000});
  ExpectTicks(LogTicks(1e-6, 1e2, 4), {1e-6, 1e-4, 1e-2, 1, 1e2});
  EXPECT_EQ(LogTicks(0.001, 0.01, 1)[0], 0.001);
}

TEST(LogTicks, FewDecadesGetOneTwoFive) {
  ExpectTicks(LogTicks(2, 8, 5), {1, 2, 5, 10});
  ExpectTicks(LogTicks(0.02, 0.9, 6), {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1});
}

TEST(LogTicks, RejectsNonPositiveOrNonFinite) {
  EXPECT_TRUE(LogTicks(0, 10, 5).empty());
  EXPECT_TRUE(LogTicks(-1, 10, 5).empty());
  EXPECT_TRUE(LogTicks(1, kInf, 5).empty());
  EXPECT_TRUE(LogTicks(kNaN, 10, 5).empty());
  EXPECT_GE(LogTicks(100, 100, 5).size(), 2u);
}

TEST(SvgPlot, IsDeterministicWithShortNumbers) {
  LineChart chart = SampleChart();
  chart.series.push_back(Dots({1.23456789, 2.3456789}, {0.0123456, 0.0234567}));
  const std::string a = RenderSvg(chart);
  EXPECT_EQ(a, RenderSvg(chart));
  EXPECT_EQ(RenderSvgRow({chart, chart}), RenderSvgRow({chart, chart}));
  // No attribute value carries a number with more than 2 decimals.
  for (std::size_t at = a.find("=\""); at != std::string::npos;
       at = a.find("=\"", at + 1)) {
    const std::size_t end = a.find('"', at + 2);
    const std::string value = a.substr(at + 2, end - at - 2);
    for (std::size_t dot = value.find('.'); dot != std::string::npos;
         dot = value.find('.', dot + 1)) {
      std::size_t digits = 0;
      while (
          dot + 1 + digits < value.size() &&
          std::isdigit(static_cast<unsigned char>(value[dot + 1 + digits]))) {
        ++digits;
      }
      EXPECT_LE(digits, 2u) << value;
    }
  }
}

// Pixels per unit of the first polyline along x and y, from two vertices
// that differ in both coordinates by (dx, dy) data units.
std::pair<double, double> Scales(const std::string& svg, double dx, double dy) {
  const auto lines = Polylines(svg);
  EXPECT_EQ(lines.size(), 1u);
  EXPECT_GE(lines[0].size(), 2u);
  const auto& p = lines[0];
  return {std::abs(p.back().first - p.front().first) / dx,
          std::abs(p.back().second - p.front().second) / dy};
}

TEST(SvgPlot, EqualAspectKeepsOneScaleOnBothAxes) {
  LineChart chart;
  chart.series.push_back(Line({0, 10}, {0, 1}));
  const auto [free_x, free_y] = Scales(RenderSvg(chart), 10, 1);
  EXPECT_GT(free_y / free_x, 2);  // without it the y axis is stretched

  chart.equal_aspect = true;
  for (const auto& [w, h] : {std::pair{720, 440}, std::pair{300, 600}}) {
    const auto [sx, sy] = Scales(RenderSvg(chart, w, h), 10, 1);
    EXPECT_NEAR(sx, sy, 0.05) << w << "x" << h;
    EXPECT_GT(sx, 10);
  }
  LineChart tall;
  tall.equal_aspect = true;
  tall.series.push_back(Line({-1, 1}, {-50, 30}));
  const auto [sx, sy] = Scales(RenderSvg(tall), 2, 80);
  EXPECT_NEAR(sx, sy, 0.005);

  // A log axis turns it off rather than failing.
  chart.log_y = true;
  EXPECT_EQ(CheckTags(RenderSvg(chart)), "");
}

TEST(SvgPlot, EqualAspectGridIsSquare) {
  LineChart chart;
  chart.equal_aspect = true;
  chart.series.push_back(Line({0, 3, 3, 0}, {0, 0, 1, 1}));
  const std::string svg = RenderSvg(chart);
  EXPECT_EQ(CheckTags(svg), "");
  const auto lines = Polylines(svg);
  ASSERT_EQ(lines.size(), 1u);
  const auto& p = lines[0];
  EXPECT_NEAR(std::abs(p[1].first - p[0].first),
              3 * std::abs(p[2].second - p[1].second), 0.05);
}

TEST(SvgPlot, MissingXPlotsAgainstTheIndex) {
  LineChart chart;
  chart.series.push_back(Line({}, {5, 6, 7}));
  chart.series.push_back(Line({0, 1, 2, 3}, {1, 2}));  // extra x ignored
  const auto lines = Polylines(RenderSvg(chart));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].size(), 3u);
  EXPECT_EQ(lines[1].size(), 2u);
}

TEST(SvgPlotRow, PanelsSideBySide) {
  LineChart a = SampleChart();
  a.title = "RMSE-t";
  LineChart b = SampleChart();
  b.title = "RMSE-r";
  b.log_y = true;
  const std::string svg = RenderSvgRow({a, b}, 400, 300);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 6), "</svg>");
  EXPECT_EQ(CheckTags(svg), "");
  EXPECT_NE(svg.find("width=\"800\""), std::string::npos);
  EXPECT_NE(svg.find("height=\"300\""), std::string::npos);
  EXPECT_NE(svg.find(">RMSE-t</text>"), std::string::npos);
  EXPECT_NE(svg.find(">RMSE-r</text>"), std::string::npos);
  EXPECT_NE(svg.find("translate(400 0)"), std::string::npos);
  EXPECT_EQ(Count(svg, "<polyline"), 4);
  // Every vertex of the second panel lies inside it.
  const auto lines = Polylines(svg);
  ASSERT_EQ(lines.size(), 4u);
  for (const auto& line : lines) {
    for (const auto& [x, y] : line) {
      EXPECT_GE(x, 0);
      EXPECT_LE(x, 400);
      EXPECT_GE(y, 0);
      EXPECT_LE(y, 300);
    }
  }
  EXPECT_EQ(CheckTags(RenderSvgRow({})), "");
}

}  // namespace
}  // namespace sigmad::cli
