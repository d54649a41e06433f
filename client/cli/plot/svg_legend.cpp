#include "cli/plot/svg_legend.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>

#include "cli/plot/svg_format.h"

namespace sigmad::cli::svg {
namespace {

constexpr double kLegendFont = 11;
constexpr double kLegendRow = 16;

// Whether `seg` meets the box of corner `c` and size w x h (Liang-Barsky).
bool SegmentHitsBox(const Segment& seg, Point c, double w, double h) {
  const double dx = seg.b.x - seg.a.x, dy = seg.b.y - seg.a.y;
  const std::array<double, 4> p = {-dx, dx, -dy, dy};
  const std::array<double, 4> q = {seg.a.x - c.x, c.x + w - seg.a.x,
                                   seg.a.y - c.y, c.y + h - seg.a.y};
  double t0 = 0, t1 = 1;
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;  // parallel to this edge and outside
    } else {
      const double t = q[i] / p[i];
      if (p[i] < 0) {
        t0 = std::max(t0, t);
      } else {
        t1 = std::min(t1, t);
      }
      if (t0 > t1) return false;
    }
  }
  return true;
}

// Where the box of w x h goes: of its places 8 pixels in from the corners
// of `f`, the one the fewest segments cross (ties to the first of top right,
// top left, bottom right, bottom left).
Point LegendCorner(const Frame& f, double w, double h,
                   const std::vector<Segment>& segments) {
  const std::array<Point, 4> corners = {
      Point{f.right - 8 - w, f.top + 8}, Point{f.left + 8, f.top + 8},
      Point{f.right - 8 - w, f.bottom - 8 - h},
      Point{f.left + 8, f.bottom - 8 - h}};
  Point at = corners[0];
  std::size_t best = std::numeric_limits<std::size_t>::max();
  for (const Point& c : corners) {
    std::size_t covered = 0;
    for (const Segment& seg : segments) {
      if (SegmentHitsBox(seg, c, w, h)) ++covered;
    }
    if (covered < best) {
      best = covered;
      at = c;
    }
  }
  return at;
}

// The sample of series `index` at (sx, cy): a disc for a points series, a
// short line otherwise.
void DrawSwatch(const Series& s, std::size_t index, double sx, double cy,
                std::string& out) {
  const std::string color = Escape(SeriesColor(s, index));
  if (s.points) {  // a disc drawn as a path, so <circle> counts data only
    const double r = SeriesWidth(s) + 1;
    out += "<path d=\"M" + Num(sx + 11 - r) + " " + Num(cy) + "a" + Num(r) +
           " " + Num(r) + " 0 1 0 " + Num(2 * r) + " 0a" + Num(r) + " " +
           Num(r) + " 0 1 0 " + Num(-2 * r) + " 0z\" fill=\"" + color +
           "\"/>\n";
  } else {
    out += "<line x1=\"" + Num(sx) + "\" y1=\"" + Num(cy) + "\" x2=\"" +
           Num(sx + 22) + "\" y2=\"" + Num(cy) + "\" stroke=\"" + color +
           "\" stroke-width=\"" + Num(std::min(SeriesWidth(s), 6.0)) +
           "\" stroke-linecap=\"round\"/>\n";
  }
}

}  // namespace

void DrawLegend(const LineChart& chart, const Frame& frame,
                const std::vector<Segment>& segments, std::string& out) {
  std::vector<std::size_t> entries;
  double text_w = 0;
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    if (chart.series[i].label.empty()) continue;
    entries.push_back(i);
    text_w = std::max(text_w, TextWidth(chart.series[i].label, kLegendFont));
  }
  if (entries.empty()) return;
  const double lw = 8 + 22 + 6 + text_w + 8;
  const double lh = 6 + kLegendRow * entries.size() + 2;
  const Point at = LegendCorner(frame, lw, lh, segments);
  out += "<g font-size=\"" + Num(kLegendFont) + "\">\n";
  out += "<rect x=\"" + Num(at.x) + "\" y=\"" + Num(at.y) + "\" width=\"" +
         Num(lw) + "\" height=\"" + Num(lh) +
         "\" fill=\"#ffffff\" fill-opacity=\"0.85\" stroke=\"#999999\" "
         "stroke-width=\"1\"/>\n";
  for (std::size_t row = 0; row < entries.size(); ++row) {
    const Series& s = chart.series[entries[row]];
    const double cy = at.y + 6 + kLegendRow * row + kLegendRow / 2;
    const double sx = at.x + 8;
    DrawSwatch(s, entries[row], sx, cy, out);
    Text(out, sx + 28, cy + 4, "start", s.label, "fill=\"#222222\"");
  }
  out += "</g>\n";
}

}  // namespace sigmad::cli::svg
