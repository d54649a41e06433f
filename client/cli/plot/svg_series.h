// The data of an SVG chart (svg_plot.h): the drawable runs of a series, its
// colour and width, and its drawing as polylines or circle markers.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cli/plot/svg_axes.h"
#include "cli/plot/svg_plot.h"

namespace sigmad::cli::svg {

struct Point {
  double x, y;
};

// A piece of drawn data in pixels (a marker is a segment of length 0).
struct Segment {
  Point a, b;
};

// An unbroken run of drawable points of a series, in data units.
using Run = std::vector<Point>;

// The drawable points of a series, split where a point is dropped (not
// finite, or not positive on a log axis).
std::vector<Run> Runs(const Series& s, bool log_x, bool log_y);

// The series' colour, or the palette's colour of its index.
std::string SeriesColor(const Series& s, std::size_t index);
// The series' width, or 1.5 when it is not a positive number; at most 50.
double SeriesWidth(const Series& s);

// Appends every series of `chart` (runs[i] those of series i) mapped by the
// axes: a <polyline> per run of a line series, a group of <circle> for a
// points series. Returns the segments drawn, for the legend to avoid.
std::vector<Segment> DrawSeries(const LineChart& chart,
                                const std::vector<std::vector<Run>>& runs,
                                const Axis& x, const Axis& y, std::string& out);

}  // namespace sigmad::cli::svg
