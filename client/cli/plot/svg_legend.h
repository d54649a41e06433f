// The legend of an SVG chart (svg_plot.h): a box of the labelled series in
// the corner of the plot area that the fewest drawn segments cross.
#pragma once

#include <string>
#include <vector>

#include "cli/plot/svg_axes.h"
#include "cli/plot/svg_plot.h"
#include "cli/plot/svg_series.h"

namespace sigmad::cli::svg {

// Appends the legend of `chart`'s labelled series inside `frame`, placed
// clear of `segments` as far as a corner allows; nothing when no series
// has a label.
void DrawLegend(const LineChart& chart, const Frame& frame,
                const std::vector<Segment>& segments, std::string& out);

}  // namespace sigmad::cli::svg
