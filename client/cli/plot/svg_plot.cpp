#include "cli/plot/svg_plot.h"

#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "cli/plot/svg_axes.h"
#include "cli/plot/svg_format.h"
#include "cli/plot/svg_legend.h"
#include "cli/plot/svg_series.h"

namespace sigmad::cli {
namespace {

using svg::Axis;
using svg::EqualAxes;
using svg::Extent;
using svg::Frame;
using svg::FreeAxis;
using svg::kTickFont;
using svg::kXTickPixels;
using svg::kYTickPixels;
using svg::Line;
using svg::Num;
using svg::Run;
using svg::Text;
using svg::TextWidth;
using svg::WidestLabel;

constexpr std::array<std::string_view, 8> kPalette = {
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
    "#9467bd", "#8c564b", "#e377c2", "#17becf"};

constexpr int kMinSide = 100;  // smallest width or height drawn, pixels
constexpr double kLabelFont = 12;
constexpr double kTitleFont = 14;

// The drawable runs of every series, and the extent of their points.
std::vector<std::vector<Run>> AllRuns(const LineChart& chart, Extent& ext) {
  std::vector<std::vector<Run>> runs;
  for (const Series& s : chart.series) {
    runs.push_back(svg::Runs(s, chart.log_x, chart.log_y));
    for (const auto& run : runs.back()) {
      for (const svg::Point& p : run) {
        ext.x_lo = std::min(ext.x_lo, p.x);
        ext.x_hi = std::max(ext.x_hi, p.x);
        ext.y_lo = std::min(ext.y_lo, p.y);
        ext.y_hi = std::max(ext.y_hi, p.y);
      }
    }
  }
  return runs;
}

struct PanelLayout {
  Frame frame;
  Axis x, y;
};

// The plot area of a w x h panel and its axes, mapped to it. Margins hold
// the tick labels, which depend on the plot size: the axes are laid out
// three times, the last time in the final frame.
PanelLayout LayOutPanel(const LineChart& chart, const Extent& ext, double w,
                        double h) {
  const bool equal = chart.equal_aspect && !chart.log_x && !chart.log_y;
  Frame f{60, chart.title.empty() ? 12.0 : 34.0, w - 16,
          h - (chart.x_label.empty() ? 26.0 : 44.0)};
  if (f.bottom - f.top < 10) f.bottom = f.top + 10;
  Axis x, y;
  for (int pass = 0; pass < 3; ++pass) {
    const double pw = f.right - f.left, ph = f.bottom - f.top;
    if (equal) {
      std::tie(x, y) = EqualAxes(ext, pw, ph);
    } else {
      x = FreeAxis(ext.x_lo, ext.x_hi, chart.log_x, pw, kXTickPixels, true);
      y = FreeAxis(ext.y_lo, ext.y_hi, chart.log_y, ph, kYTickPixels, false);
    }
    if (pass == 2) break;
    const double first_x =
        x.labels.empty() ? 0 : TextWidth(x.labels.front(), kTickFont) / 2;
    const double last_x =
        x.labels.empty() ? 0 : TextWidth(x.labels.back(), kTickFont) / 2;
    f.left = std::max((chart.y_label.empty() ? 8.0 : 26.0) + WidestLabel(y) + 6,
                      first_x + 6);
    f.right = w - std::max(14.0, last_x + 6);
    if (f.right - f.left < 10) f.right = f.left + 10;
  }
  x.pixel_lo = f.left;
  x.pixel_hi = f.right;
  y.pixel_lo = f.bottom;
  y.pixel_hi = f.top;
  return {f, std::move(x), std::move(y)};
}

// The white background and the title.
void DrawBackground(const LineChart& chart, const Frame& f, double w, double h,
                    std::string& out) {
  out += "<rect x=\"0\" y=\"0\" width=\"" + Num(w) + "\" height=\"" + Num(h) +
         "\" fill=\"#ffffff\"/>\n";
  if (!chart.title.empty()) {
    Text(out, (f.left + f.right) / 2, 24, "middle", chart.title,
         "font-size=\"" + Num(kTitleFont) + "\" font-weight=\"bold\"");
  }
}

// Grid lines at the ticks inside the plot area.
void DrawGrid(const PanelLayout& l, std::string& out) {
  const Frame& f = l.frame;
  const Axis &x = l.x, &y = l.y;
  out +=
      "<g stroke=\"#e3e3e3\" stroke-width=\"1\" "
      "shape-rendering=\"crispEdges\">\n";
  for (const double t : x.ticks) {
    const double px = x.Map(t);
    if (px > f.left + 0.5 && px < f.right - 0.5)
      Line(out, px, f.top, px, f.bottom);
  }
  for (const double t : y.ticks) {
    const double py = y.Map(t);
    if (py > f.top + 0.5 && py < f.bottom - 0.5)
      Line(out, f.left, py, f.right, py);
  }
  out += "</g>\n";
}

// Frame, tick marks, tick labels.
void DrawFrameAndTicks(const PanelLayout& l, std::string& out) {
  const Frame& f = l.frame;
  const Axis &x = l.x, &y = l.y;
  out += "<rect x=\"" + Num(f.left) + "\" y=\"" + Num(f.top) + "\" width=\"" +
         Num(f.right - f.left) + "\" height=\"" + Num(f.bottom - f.top) +
         "\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1\" "
         "shape-rendering=\"crispEdges\"/>\n";
  out +=
      "<g stroke=\"#444444\" stroke-width=\"1\" "
      "shape-rendering=\"crispEdges\">\n";
  for (const double t : x.ticks)
    Line(out, x.Map(t), f.bottom, x.Map(t), f.bottom + 4);
  for (const double t : y.ticks)
    Line(out, f.left - 4, y.Map(t), f.left, y.Map(t));
  out += "</g>\n";
  out += "<g font-size=\"" + Num(kTickFont) + "\" fill=\"#333333\">\n";
  for (std::size_t i = 0; i < x.ticks.size(); ++i) {
    Text(out, x.Map(x.ticks[i]), f.bottom + 16, "middle", x.labels[i]);
  }
  for (std::size_t i = 0; i < y.ticks.size(); ++i) {
    Text(out, f.left - 6, y.Map(y.ticks[i]) + 4, "end", y.labels[i]);
  }
  out += "</g>\n";
}

// The x label under the plot area, the y label turned up along its left.
void DrawAxisLabels(const LineChart& chart, const Frame& f, std::string& out) {
  if (!chart.x_label.empty()) {
    Text(out, (f.left + f.right) / 2, f.bottom + 36, "middle", chart.x_label,
         "font-size=\"" + Num(kLabelFont) + "\"");
  }
  if (!chart.y_label.empty()) {
    const double lx = 20, ly = (f.top + f.bottom) / 2;
    Text(out, lx, ly, "middle", chart.y_label,
         "font-size=\"" + Num(kLabelFont) + "\" transform=\"rotate(-90 " +
             Num(lx) + " " + Num(ly) + ")\"");
  }
}

// Appends one chart of w x h pixels with its top-left corner at (0, 0).
void RenderPanel(const LineChart& chart, int width, int height,
                 std::string& out) {
  const double w = std::max(width, kMinSide), h = std::max(height, kMinSide);
  Extent ext;
  const std::vector<std::vector<Run>> runs = AllRuns(chart, ext);
  const PanelLayout l = LayOutPanel(chart, ext, w, h);
  DrawBackground(chart, l.frame, w, h, out);
  DrawGrid(l, out);
  const std::vector<svg::Segment> segments =
      svg::DrawSeries(chart, runs, l.x, l.y, out);
  DrawFrameAndTicks(l, out);
  DrawAxisLabels(chart, l.frame, out);
  svg::DrawLegend(chart, l.frame, segments, out);
}

std::string SvgOpen(double w, double h) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Num(w) +
         "\" height=\"" + Num(h) + "\" viewBox=\"0 0 " + Num(w) + " " + Num(h) +
         "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
}

}  // namespace

std::string_view PaletteColor(std::size_t index) {
  return kPalette[index % kPalette.size()];
}

std::string RenderSvg(const LineChart& chart, int width, int height) {
  width = std::max(width, kMinSide);
  height = std::max(height, kMinSide);
  std::string out = SvgOpen(width, height);
  RenderPanel(chart, width, height, out);
  out += "</svg>";
  return out;
}

std::string RenderSvgRow(const std::vector<LineChart>& charts, int panel_width,
                         int height) {
  panel_width = std::max(panel_width, kMinSide);
  height = std::max(height, kMinSide);
  std::string out =
      SvgOpen(static_cast<double>(panel_width) * charts.size(), height);
  for (std::size_t i = 0; i < charts.size(); ++i) {
    out += "<g transform=\"translate(" +
           Num(static_cast<double>(panel_width) * i) + " 0)\">\n";
    RenderPanel(charts[i], panel_width, height, out);
    out += "</g>\n";
  }
  out += "</svg>";
  return out;
}

}  // namespace sigmad::cli
