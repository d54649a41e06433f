#include "cli/plot/svg_series.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cli/plot/svg_format.h"

namespace sigmad::cli::svg {
namespace {

// A <g> of one <circle> per point; each point a segment of length 0.
void DrawPoints(const std::vector<Run>& runs, const Axis& x, const Axis& y,
                const std::string& color, double sw,
                std::vector<Segment>& segments, std::string& out) {
  if (runs.empty()) return;
  out += "<g fill=\"" + color + "\" stroke=\"none\">\n";
  for (const auto& run : runs) {
    for (const Point& p : run) {
      const Point q{x.Map(p.x), y.Map(p.y)};
      segments.push_back({q, q});
      out += "<circle cx=\"" + Num(q.x) + "\" cy=\"" + Num(q.y) + "\" r=\"" +
             Num(sw + 1) + "\"/>\n";
    }
  }
  out += "</g>\n";
}

// A <polyline> of the run, points on the pixel of the one before dropped.
void DrawPolyline(const Run& run, const Axis& x, const Axis& y,
                  const std::string& color, double sw,
                  std::vector<Segment>& segments, std::string& out) {
  std::string points, last;
  int count = 0;
  for (std::size_t k = 0; k < run.size(); ++k) {
    const Point q{x.Map(run[k].x), y.Map(run[k].y)};
    const Point& prev = k == 0 ? q : segments.back().b;
    segments.push_back({prev, q});
    std::string pair = Num(q.x) + "," + Num(q.y);
    if (pair == last) continue;  // same pixel as the previous point
    if (!points.empty()) points += ' ';
    points += pair;
    last = std::move(pair);
    ++count;
  }
  if (count == 1) points += " " + last;  // a dot (round caps)
  out += "<polyline fill=\"none\" stroke=\"" + color + "\" stroke-width=\"" +
         Num(sw) +
         "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" "
         "points=\"" +
         points + "\"/>\n";
}

}  // namespace

std::vector<Run> Runs(const Series& s, bool log_x, bool log_y) {
  std::vector<Run> runs(1);
  const std::size_t n =
      s.x.empty() ? s.y.size() : std::min(s.x.size(), s.y.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double x = s.x.empty() ? static_cast<double>(i) : s.x[i];
    const double y = s.y[i];
    const bool ok = std::isfinite(x) && std::isfinite(y) && (!log_x || x > 0) &&
                    (!log_y || y > 0);
    if (ok) {
      runs.back().push_back({x, y});
    } else if (!runs.back().empty()) {
      runs.emplace_back();
    }
  }
  if (runs.back().empty()) runs.pop_back();
  return runs;
}

std::string SeriesColor(const Series& s, std::size_t index) {
  return s.color.empty() ? std::string(PaletteColor(index)) : s.color;
}

double SeriesWidth(const Series& s) {
  return std::isfinite(s.width) && s.width > 0 ? std::min(s.width, 50.0) : 1.5;
}

std::vector<Segment> DrawSeries(const LineChart& chart,
                                const std::vector<std::vector<Run>>& runs,
                                const Axis& x, const Axis& y,
                                std::string& out) {
  std::vector<Segment> segments;
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    const std::string color = Escape(SeriesColor(s, i));
    const double sw = SeriesWidth(s);
    if (s.points) {
      DrawPoints(runs[i], x, y, color, sw, segments, out);
      continue;
    }
    for (const Run& run : runs[i]) {
      DrawPolyline(run, x, y, color, sw, segments, out);
    }
  }
  return segments;
}

}  // namespace sigmad::cli::svg
