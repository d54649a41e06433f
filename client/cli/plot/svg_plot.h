// Dependency-free SVG line charts for sigmactl's plots (RMSE curves,
// trajectories): RenderSvg draws one chart, RenderSvgRow a row of panels.
// A panel is drawn in parts: its axes and ticks (svg_axes.h), the series
// (svg_series.h), the legend (svg_legend.h), all written as svg_format.h
// writes text and numbers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace sigmad::cli {

// One curve: y[i] against x[i] for i < min(x.size(), y.size()); when x is
// empty, y is plotted against its index 0, 1, 2, ...
struct Series {
  std::string label;  // legend text; "" = not in the legend
  std::vector<double> x, y;
  std::string color;    // any SVG colour; "" = the palette colour of its index
  bool points = false;  // circle markers at the points instead of a line
  double width = 1.5;   // line width in pixels (markers grow with it)
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool log_x = false, log_y = false;
  // Same pixels per unit on both axes (for trajectories); ignored when an
  // axis is logarithmic.
  bool equal_aspect = false;
};

// A standalone SVG document, width x height pixels (each at least 100): axes
// with "nice" ticks (1-2-5 steps; decades on log axes), grid lines, axis
// labels, title, a legend box of the labelled series, one <polyline> per
// unbroken run of a line series or one <circle> per point of a points series.
// Points that are not finite, or not positive on a log axis, are skipped and
// a line breaks there. Text is XML-escaped; coordinates have at most 2
// decimals; the output depends only on the arguments and ends with "</svg>"
// (no newline).
std::string RenderSvg(const LineChart& chart, int width = 720,
                      int height = 440);

// Several charts side by side in one SVG (a row of panels, each
// panel_width x height pixels), e.g. RMSE-t next to RMSE-r.
std::string RenderSvgRow(const std::vector<LineChart>& charts,
                         int panel_width = 480, int height = 400);

// About `target` evenly spaced ticks of step 1, 2 or 5 times a power of ten
// covering [lo, hi]: the first is <= lo and the last >= hi (up to rounding).
// A degenerate range is widened around its value; empty if lo or hi is not
// finite.
std::vector<double> NiceTicks(double lo, double hi, int target);

// Ticks of a log axis covering [lo, hi]: powers of ten (every k-th one when
// there are more than about `target` decades), or 1, 2, 5 times powers of ten
// when the range spans few decades. Empty unless lo and hi are finite and
// positive.
std::vector<double> LogTicks(double lo, double hi, int target);

// The colour of the series at `index` when it has none of its own: a fixed
// palette of 8 colours, repeated.
std::string_view PaletteColor(std::size_t index);

}  // namespace sigmad::cli
