#pragma once
// Internal to the report library: the PLplot stream every figure is drawn on (plots.cpp,
// paper_figures.cpp). One plstream per file; its destructor writes it.
#include <plstream.h>

#include <memory>
#include <string>
#include <vector>

#include "report/report.hpp"

namespace ceac::report::detail {

/// A white-background stream at `width_mm` x `height_mm` with the report's palette: 1 black,
/// 2 red, 3 green, 4 orange, 5 blue, 6 grey, 7 light green (ribbon), 8 light red (ribbon off),
/// 9 purple, 10 light grey, 11 dark red.
std::unique_ptr<plstream> open(const std::string& file, const std::string& format, double width_mm,
                               double height_mm, const FigureStyle& style, int cols, int rows);

/// The words of a figure for its SVG <title> and <desc> (cairo draws text as glyph outlines, so
/// without them an SVG names nothing a reader, a search or a test can find).
struct Words {
  std::string title;
  std::vector<std::string> labels;  ///< panel titles, axis labels, legend entries
};
/// `s` with < > & " as entities: safe in SVG/HTML text and in attribute values.
std::string xml_escape(const std::string& s);

/// Inserts <title> and <desc> (one label per line) after the root <svg> tag of `file`.
void annotate_svg(const std::string& file, const Words& words);

/// Draws `draw(pls)` once per format into base.<format>; SVGs get `words`.
template <typename Draw>
void each_format(const std::string& base, double width_mm, double height_mm,
                 const FigureStyle& style, Draw&& draw, int cols = 1, int rows = 1,
                 const Words& words = {}) {
  for (const auto& format : style.formats) {
    const std::string file = base + "." + format;
    {
      auto pls = open(file, format, width_mm, height_mm, style, cols, rows);
      draw(*pls);
    }
    if (format == "svg" && !words.title.empty()) annotate_svg(file, words);
  }
}

void bounds(const std::vector<double>& v, double& lo, double& hi);
void pad(double& lo, double& hi);

}  // namespace ceac::report::detail
