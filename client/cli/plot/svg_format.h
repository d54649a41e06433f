// How the SVG charts (svg_plot.h) write text and numbers: XML escaping, a
// rough text width for layout, coordinates and tick labels, and the two
// elements every part of a chart draws, <line> and <text>.
#pragma once

#include <string>
#include <string_view>

namespace sigmad::cli::svg {

// `text` escaped for XML content and attribute values; control characters
// that XML 1.0 forbids become spaces.
std::string Escape(std::string_view text);

// Rough advance width of `text` in a sans-serif font of `font_size` pixels.
double TextWidth(std::string_view text, double font_size);

// A coordinate: at most 2 decimals, no trailing zeros, never "-0".
std::string Num(double v);

// "1.5e+06" -> "1.5e6", "2e-05" -> "2e-5".
std::string Scientific(double v);

// Shortest decimal that reads back as `v` (|v| < 1e7).
std::string FixedShortest(double v);

// Appends <line x1 y1 x2 y2/>.
void Line(std::string& out, double x1, double y1, double x2, double y2);

// Appends <text x y text-anchor [extra]>text</text>, `extra` being further
// attributes written as they are and `text` escaped.
void Text(std::string& out, double x, double y, std::string_view anchor,
          std::string_view text, std::string_view extra = "");

}  // namespace sigmad::cli::svg
