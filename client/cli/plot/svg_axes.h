// The axes of an SVG chart (svg_plot.h): a domain mapped to pixels, its
// ticks and their labels, laid out freely (linear or log, thinned until the
// x labels do not crowd) or at one scale on both axes (trajectories).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace sigmad::cli::svg {

constexpr double kTickFont = 11;     // tick labels, pixels
constexpr double kXTickPixels = 80;  // wanted spacing of x ticks
constexpr double kYTickPixels = 50;  // wanted spacing of y ticks

struct Axis {
  bool log = false;
  double lo = 0, hi = 1;              // domain
  double pixel_lo = 0, pixel_hi = 1;  // where lo and hi land
  std::vector<double> ticks;
  std::vector<std::string> labels;

  double Map(double v) const {
    const double t = log ? (std::log10(v) - std::log10(lo)) /
                               (std::log10(hi) - std::log10(lo))
                         : (v - lo) / (hi - lo);
    return pixel_lo + t * (pixel_hi - pixel_lo);
  }
};

// The range of the data drawn; empty() while no point was added.
struct Extent {
  double x_lo = std::numeric_limits<double>::infinity();
  double x_hi = -std::numeric_limits<double>::infinity();
  double y_lo = std::numeric_limits<double>::infinity();
  double y_hi = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(x_lo <= x_hi); }
};

// The plot area of a panel, pixels from its top-left corner.
struct Frame {
  double left, top, right, bottom;
};

// The width of the axis' longest tick label, pixels.
double WidestLabel(const Axis& axis);

// An axis of data range [lo, hi] (lo > hi when there is no data) drawn on
// `pixels`, ticks thinned until x labels do not crowd.
Axis FreeAxis(double lo, double hi, bool log, double pixels,
              double pixels_per_tick, bool check_crowding);

// Both axes at the same pixels per unit, ticks of one common step.
std::pair<Axis, Axis> EqualAxes(const Extent& ext, double w, double h);

}  // namespace sigmad::cli::svg
