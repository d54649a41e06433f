#include "cli/plot/svg_axes.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <system_error>

#include "cli/plot/svg_format.h"
#include "cli/plot/svg_plot.h"

namespace sigmad::cli {
namespace {

using svg::Axis;
using svg::FixedShortest;
using svg::kTickFont;
using svg::Scientific;
using svg::TextWidth;

constexpr int kMaxTarget = 100;
constexpr double kEqualPad = 1.08;  // data span / axis span, equal aspect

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

}  // namespace

namespace svg {

double WidestLabel(const Axis& axis) {
  double w = 0;
  for (const auto& label : axis.labels) {
    w = std::max(w, TextWidth(label, kTickFont));
  }
  return w;
}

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

}  // namespace svg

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

}  // namespace sigmad::cli
