#include "cli/plot/svg_plot.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <system_error>
#include <tuple>
#include <utility>

namespace sigmad::cli {
namespace {

constexpr std::array<std::string_view, 8> kPalette = {
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
    "#9467bd", "#8c564b", "#e377c2", "#17becf"};

constexpr int kMaxTarget = 100;
constexpr int kMinSide = 100;  // smallest width or height drawn, pixels
constexpr double kTickFont = 11;
constexpr double kLabelFont = 12;
constexpr double kTitleFont = 14;
constexpr double kLegendFont = 11;
constexpr double kLegendRow = 16;
constexpr double kXTickPixels = 80;  // wanted spacing of x ticks
constexpr double kYTickPixels = 50;  // wanted spacing of y ticks
constexpr double kEqualPad = 1.08;   // data span / axis span, equal aspect

// ---------------------------------------------------------------- text

// `text` escaped for XML content and attribute values; control characters
// that XML 1.0 forbids become spaces.
std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' &&
            c != '\r') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

// Rough advance width of `text` in a sans-serif font of `font_size` pixels.
double TextWidth(std::string_view text, double font_size) {
  int glyphs = 0;
  for (const char c : text) {
    if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) ++glyphs;  // UTF-8
  }
  return glyphs * font_size * 0.62;
}

// A coordinate: at most 2 decimals, no trailing zeros, never "-0".
std::string Num(double v) {
  if (!std::isfinite(v)) return "0";
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, 2);
  if (ec != std::errc()) return "0";
  std::string s(buf, end);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

// "1.5e+06" -> "1.5e6", "2e-05" -> "2e-5".
std::string Scientific(double v) {
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::scientific);
  if (ec != std::errc()) return "?";
  std::string s(buf, end);
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mantissa = s.substr(0, e);
  std::string exponent = s.substr(e + 1);
  const bool negative = !exponent.empty() && exponent[0] == '-';
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) {
    exponent.erase(0, 1);
  }
  while (exponent.size() > 1 && exponent[0] == '0') exponent.erase(0, 1);
  return mantissa + "e" + (negative ? "-" : "") + exponent;
}

// Shortest decimal that reads back as `v` (|v| < 1e7).
std::string FixedShortest(double v) {
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed);
  if (ec != std::errc()) return Scientific(v);
  return std::string(buf, end);
}

// ---------------------------------------------------------------- ticks

double Pow10(int e) {
  if (e < -22 || e > 22) return std::pow(10.0, e);
  double p = 1.0;  // exact: every power of ten up to 1e22 is a double
  for (int i = 0; i < std::abs(e); ++i) p *= 10.0;
  return e < 0 ? 1.0 / p : p;
}

// mantissa * 10^exponent, mantissa in {1, 2, 5}.
struct Step {
  int mantissa = 1;
  int exponent = 0;
};

double StepValue(Step s) { return s.mantissa * Pow10(s.exponent); }

// k * step, correctly rounded from its exact decimal value so that labels
// print cleanly (0.3, not 0.30000000000000004).
double TickValue(std::int64_t k, Step s) {
  const double n = static_cast<double>(k) * s.mantissa;
  return s.exponent >= 0 ? n * Pow10(s.exponent) : n / Pow10(-s.exponent);
}

// The 1-2-5 step nearest (geometrically) to `raw` > 0.
Step NiceStep(double raw) {
  int e = static_cast<int>(std::floor(std::log10(raw)));
  double norm = raw / Pow10(e);
  if (norm >= 10) {
    ++e;
    norm /= 10;
  } else if (norm < 1) {
    --e;
    norm *= 10;
  }
  if (norm >= std::sqrt(50.0)) return {1, e + 1};
  if (norm >= std::sqrt(10.0)) return {5, e};
  if (norm >= std::sqrt(2.0)) return {2, e};
  return {1, e};
}

struct TickSet {
  std::vector<double> values;
  Step step;  // meaningful for linear ticks only
};

// Multiples of `step` within [lo, hi] (inside) or covering it (!inside).
TickSet Multiples(double lo, double hi, Step step, bool inside) {
  TickSet set;
  set.step = step;
  const double s = StepValue(step);
  constexpr double kSlack = 1e-9;  // absorbs rounding of lo / s
  double first =
      inside ? std::ceil(lo / s - kSlack) : std::floor(lo / s + kSlack);
  double last =
      inside ? std::floor(hi / s + kSlack) : std::ceil(hi / s - kSlack);
  if (!std::isfinite(first) || !std::isfinite(last) || last - first > 4096 ||
      std::abs(first) > 1e15 || std::abs(last) > 1e15) {
    return set;
  }
  for (auto k = static_cast<std::int64_t>(first);
       k <= static_cast<std::int64_t>(last); ++k) {
    set.values.push_back(TickValue(k, step));
  }
  return set;
}

TickSet LinearTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (lo > hi) std::swap(lo, hi);
  const double scale = std::max(std::abs(lo), std::abs(hi));
  if (hi - lo <= scale * 1e-12) {  // a single value
    const double pad = scale > 0 ? scale * 0.1 : 1.0;
    lo -= pad;
    hi += pad;
  }
  const double range = hi - lo;
  if (!std::isfinite(range) || !(range > 0)) return {};
  target = std::clamp(target, 1, kMaxTarget);
  const double raw = range / target;
  if (!(raw > 1e-300) || !(raw < 1e300)) return {};
  return Multiples(lo, hi, NiceStep(raw), /*inside=*/false);
}

// ---------------------------------------------------------------- axes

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

std::string LinearLabel(double v, Step step, bool scientific) {
  if (v == 0) return "0";
  if (scientific) return Scientific(v);
  char buf[64];
  const int decimals = std::max(0, -step.exponent);
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), v,
                                       std::chars_format::fixed, decimals);
  if (ec != std::errc()) return Scientific(v);
  return std::string(buf, end);
}

std::string LogLabel(double v) {
  return v >= 1e-4 && v < 1e6 ? FixedShortest(v) : Scientific(v);
}

// Fills ticks and labels of a linear axis from a tick set; the domain is
// widened to cover the ticks unless `keep_domain`.
void SetLinearTicks(const TickSet& set, bool keep_domain, Axis& axis) {
  axis.ticks = set.values;
  axis.labels.clear();
  double largest = 0;
  for (const double v : set.values) largest = std::max(largest, std::abs(v));
  const bool scientific = largest >= 1e7 || (largest > 0 && largest < 1e-3);
  for (const double v : set.values) {
    axis.labels.push_back(LinearLabel(v, set.step, scientific));
  }
  if (!keep_domain && !set.values.empty()) {
    axis.lo = std::min(axis.lo, set.values.front());
    axis.hi = std::max(axis.hi, set.values.back());
  }
}

void SetLogTicks(const std::vector<double>& ticks, Axis& axis) {
  axis.ticks = ticks;
  axis.labels.clear();
  for (const double v : ticks) axis.labels.push_back(LogLabel(v));
  if (!ticks.empty()) {
    axis.lo = std::min(axis.lo, ticks.front());
    axis.hi = std::max(axis.hi, ticks.back());
  }
}

// m * 10^e, correctly rounded.
double Decade(int m, int e) { return e >= 0 ? m * Pow10(e) : m / Pow10(-e); }

// v > 0 rounded down (or up) to 1, 2 or 5 times a power of ten.
double Round125(double v, bool up) {
  const int e = static_cast<int>(std::floor(std::log10(v)));
  const std::array<double, 7> candidates = {
      Decade(1, e - 1), Decade(2, e - 1), Decade(5, e - 1), Decade(1, e),
      Decade(2, e),     Decade(5, e),     Decade(1, e + 1)};
  if (up) {
    for (const double c : candidates) {
      if (c >= v * (1 - 1e-12)) return c;
    }
    return candidates.back();
  }
  for (auto it = candidates.rbegin(); it != candidates.rend(); ++it) {
    if (*it <= v * (1 + 1e-12)) return *it;
  }
  return candidates.front();
}

// LogTicks within [lo, hi]; 1-2-5 ticks when fewer than two decades fall
// inside.
std::vector<double> InsideLogTicks(double lo, double hi, int target) {
  for (const int t : {target, kMaxTarget}) {
    std::vector<double> ticks;
    for (const double v : LogTicks(lo, hi, t)) {
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) ticks.push_back(v);
    }
    if (ticks.size() >= 2) return ticks;
  }
  return {lo, hi};
}

double WidestLabel(const Axis& axis) {
  double w = 0;
  for (const auto& label : axis.labels) {
    w = std::max(w, TextWidth(label, kTickFont));
  }
  return w;
}

// True if neighbouring x tick labels would touch on `pixels` of axis.
bool LabelsCrowd(const Axis& axis, double pixels) {
  if (axis.ticks.size() < 2) return false;
  Axis a = axis;
  a.pixel_lo = 0;
  a.pixel_hi = pixels;
  for (std::size_t i = 1; i < a.ticks.size(); ++i) {
    const double gap = a.Map(a.ticks[i]) - a.Map(a.ticks[i - 1]);
    const double need = (TextWidth(a.labels[i], kTickFont) +
                         TextWidth(a.labels[i - 1], kTickFont)) /
                            2 +
                        8;
    if (gap < need) return true;
  }
  return false;
}

struct Extent {
  double x_lo = std::numeric_limits<double>::infinity();
  double x_hi = -std::numeric_limits<double>::infinity();
  double y_lo = std::numeric_limits<double>::infinity();
  double y_hi = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(x_lo <= x_hi); }
};

// An axis of data range [lo, hi] (lo > hi when there is no data) drawn on
// `pixels`, ticks thinned until x labels do not crowd.
Axis FreeAxis(double lo, double hi, bool log, double pixels,
              double pixels_per_tick, bool check_crowding) {
  Axis axis;
  axis.log = log;
  if (!(lo <= hi)) {
    lo = log ? 1 : 0;
    hi = log ? 10 : 1;
  }
  if (log) {  // tight 1-2-5 bounds, ticks inside
    const double v = lo;
    lo = Round125(lo, false);
    hi = Round125(hi, true);
    if (!(hi > lo)) {
      lo = Round125(v * 0.99, false);
      hi = Round125(v * 1.01, true);
    }
  }
  axis.lo = lo;
  axis.hi = hi;
  const int wanted = std::max(2, static_cast<int>(pixels / pixels_per_tick));
  for (int target = wanted; target >= 1; --target) {
    Axis a = axis;
    if (log) {
      SetLogTicks(InsideLogTicks(lo, hi, target), a);
    } else {
      SetLinearTicks(LinearTicks(lo, hi, target), false, a);
    }
    if (!(a.hi > a.lo)) {  // no ticks for a single value: widen
      if (log) {
        a.lo /= 10;
        a.hi *= 10;
      } else {
        a.lo -= 1;
        a.hi += 1;
      }
    }
    if (target == 1 || !check_crowding || !LabelsCrowd(a, pixels)) return a;
  }
  return axis;  // not reached
}

// Both axes at the same pixels per unit, ticks of one common step.
std::pair<Axis, Axis> EqualAxes(const Extent& ext, double w, double h) {
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (!ext.empty()) {
    x_lo = ext.x_lo;
    x_hi = ext.x_hi;
    y_lo = ext.y_lo;
    y_hi = ext.y_hi;
  }
  const double cx = x_lo / 2 + x_hi / 2, cy = y_lo / 2 + y_hi / 2;
  double span_x = (x_hi - x_lo) * kEqualPad, span_y = (y_hi - y_lo) * kEqualPad;
  if (!(span_x > 0) && !(span_y > 0)) {  // one point
    const double scale = std::max(std::abs(cx), std::abs(cy));
    span_x = span_y = scale > 0 ? scale * 0.2 : 1.0;
  }
  const double inf = std::numeric_limits<double>::infinity();
  const double ppu =
      std::min(span_x > 0 ? w / span_x : inf, span_y > 0 ? h / span_y : inf);
  Axis x, y;
  x.lo = cx - w / ppu / 2;
  x.hi = cx + w / ppu / 2;
  y.lo = cy - h / ppu / 2;
  y.hi = cy + h / ppu / 2;
  const int wanted = std::max(2, static_cast<int>(w / kXTickPixels));
  for (int target = wanted; target >= 1; --target) {
    const Step step = NiceStep((x.hi - x.lo) / target);
    SetLinearTicks(Multiples(x.lo, x.hi, step, /*inside=*/true), true, x);
    SetLinearTicks(Multiples(y.lo, y.hi, step, /*inside=*/true), true, y);
    if (!LabelsCrowd(x, w)) break;
  }
  return {x, y};
}

// ---------------------------------------------------------------- panel

struct Point {
  double x, y;
};

struct Segment {
  Point a, b;
};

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

// The drawable points of a series, split where a point is dropped.
std::vector<std::vector<Point>> Runs(const Series& s, bool log_x, bool log_y) {
  std::vector<std::vector<Point>> runs(1);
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

void Line(std::string& out, double x1, double y1, double x2, double y2) {
  out += "<line x1=\"" + Num(x1) + "\" y1=\"" + Num(y1) + "\" x2=\"" + Num(x2) +
         "\" y2=\"" + Num(y2) + "\"/>\n";
}

void Text(std::string& out, double x, double y, std::string_view anchor,
          std::string_view text, std::string_view extra = "") {
  out += "<text x=\"" + Num(x) + "\" y=\"" + Num(y) + "\" text-anchor=\"";
  out += anchor;
  out += "\"";
  if (!extra.empty()) {
    out += ' ';
    out += extra;
  }
  out += ">" + Escape(text) + "</text>\n";
}

struct Frame {
  double left, top, right, bottom;
};

// Appends one chart of w x h pixels with its top-left corner at (0, 0).
void RenderPanel(const LineChart& chart, int width, int height,
                 std::string& out) {
  const double w = std::max(width, kMinSide), h = std::max(height, kMinSide);
  const bool equal = chart.equal_aspect && !chart.log_x && !chart.log_y;

  std::vector<std::vector<std::vector<Point>>> runs;
  Extent ext;
  for (const Series& s : chart.series) {
    runs.push_back(Runs(s, chart.log_x, chart.log_y));
    for (const auto& run : runs.back()) {
      for (const Point& p : run) {
        ext.x_lo = std::min(ext.x_lo, p.x);
        ext.x_hi = std::max(ext.x_hi, p.x);
        ext.y_lo = std::min(ext.y_lo, p.y);
        ext.y_hi = std::max(ext.y_hi, p.y);
      }
    }
  }

  // Margins hold the tick labels, which depend on the plot size: the axes
  // are laid out three times, the last time in the final frame.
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

  out += "<rect x=\"0\" y=\"0\" width=\"" + Num(w) + "\" height=\"" + Num(h) +
         "\" fill=\"#ffffff\"/>\n";
  if (!chart.title.empty()) {
    Text(out, (f.left + f.right) / 2, 24, "middle", chart.title,
         "font-size=\"" + Num(kTitleFont) + "\" font-weight=\"bold\"");
  }

  // Grid.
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

  // Series, keeping every segment (a point is a segment of length 0) for
  // the legend placement.
  std::vector<Segment> segments;
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    const std::string color = Escape(SeriesColor(s, i));
    const double sw = SeriesWidth(s);
    if (s.points) {
      if (runs[i].empty()) continue;
      out += "<g fill=\"" + color + "\" stroke=\"none\">\n";
      for (const auto& run : runs[i]) {
        for (const Point& p : run) {
          const Point q{x.Map(p.x), y.Map(p.y)};
          segments.push_back({q, q});
          out += "<circle cx=\"" + Num(q.x) + "\" cy=\"" + Num(q.y) +
                 "\" r=\"" + Num(sw + 1) + "\"/>\n";
        }
      }
      out += "</g>\n";
      continue;
    }
    for (const auto& run : runs[i]) {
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
      out += "<polyline fill=\"none\" stroke=\"" + color +
             "\" stroke-width=\"" + Num(sw) +
             "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" "
             "points=\"" +
             points + "\"/>\n";
    }
  }

  // Frame, tick marks, tick labels.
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

  // Axis labels.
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

  // Legend in the corner of the plot crossed by the fewest segments.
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
  const std::array<Point, 4> corners = {
      Point{f.right - 8 - lw, f.top + 8}, Point{f.left + 8, f.top + 8},
      Point{f.right - 8 - lw, f.bottom - 8 - lh},
      Point{f.left + 8, f.bottom - 8 - lh}};
  Point at = corners[0];
  std::size_t best = std::numeric_limits<std::size_t>::max();
  for (const Point& c : corners) {
    std::size_t covered = 0;
    for (const Segment& seg : segments) {
      if (SegmentHitsBox(seg, c, lw, lh)) ++covered;
    }
    if (covered < best) {
      best = covered;
      at = c;
    }
  }
  out += "<g font-size=\"" + Num(kLegendFont) + "\">\n";
  out += "<rect x=\"" + Num(at.x) + "\" y=\"" + Num(at.y) + "\" width=\"" +
         Num(lw) + "\" height=\"" + Num(lh) +
         "\" fill=\"#ffffff\" fill-opacity=\"0.85\" stroke=\"#999999\" "
         "stroke-width=\"1\"/>\n";
  for (std::size_t row = 0; row < entries.size(); ++row) {
    const Series& s = chart.series[entries[row]];
    const std::string color = Escape(SeriesColor(s, entries[row]));
    const double cy = at.y + 6 + kLegendRow * row + kLegendRow / 2;
    const double sx = at.x + 8;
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
    Text(out, sx + 28, cy + 4, "start", s.label, "fill=\"#222222\"");
  }
  out += "</g>\n";
}

std::string SvgOpen(double w, double h) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Num(w) +
         "\" height=\"" + Num(h) + "\" viewBox=\"0 0 " + Num(w) + " " + Num(h) +
         "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  return LinearTicks(lo, hi, target).values;
}

std::vector<double> LogTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo > 0) || !(hi > 0)) {
    return {};
  }
  if (lo > hi) std::swap(lo, hi);
  target = std::clamp(target, 1, kMaxTarget);
  int e0 = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  int e1 = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  e0 = std::max(e0, -307);
  e1 = std::min(e1, 308);
  if (e1 <= e0) {  // lo == hi == a power of ten
    --e0;
    ++e1;
  }
  const int decades = e1 - e0;
  std::vector<double> ticks;
  if (decades * 3 <= target) {
    for (int e = e0; e < e1; ++e) {
      for (const int m : {1, 2, 5}) {
        ticks.push_back(Decade(m, e));
      }
    }
    ticks.push_back(Pow10(e1));
    return ticks;
  }
  const int stride = (decades + target - 1) / target;
  for (int e = e0;; e += stride) {
    ticks.push_back(Pow10(std::min(e, 308)));
    if (e >= e1 || e >= 308) break;
  }
  return ticks;
}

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
