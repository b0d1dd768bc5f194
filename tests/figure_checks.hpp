#pragma once
// Checks of written figures (issue 19): a real PNG / PDF / SVG, and what an SVG names and draws.
// Link tinyxml2::tinyxml2.
#include <tinyxml2.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support.hpp"

namespace ceac::test {

inline bool is_png(const std::string& file) {
  return read_file(file).rfind("\x89PNG\r\n\x1a\n", 0) == 0;
}

inline bool is_pdf(const std::string& file) {
  const std::string b = read_file(file);
  return b.rfind("%PDF-", 0) == 0 && b.find("%%EOF") != std::string::npos;
}

/// The SVG's <title> and <desc> texts ("title\ndesc"); "" with `error` set if it does not parse
/// as XML or its root is not <svg>.
inline std::string svg_words(const std::string& file, std::string* error = nullptr) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) {
    if (error) *error = doc.ErrorStr();
    return "";
  }
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "svg") {
    if (error) *error = "root element is not <svg>";
    return "";
  }
  std::string out;
  for (const char* tag : {"title", "desc"}) {
    const tinyxml2::XMLElement* e = root->FirstChildElement(tag);
    if (e && e->GetText()) out += std::string(e->GetText()) + "\n";
  }
  return out;
}

/// Whether the SVG strokes a line in this colour (cairo writes stroke:rgb(R%,G%,B%)).
inline bool svg_strokes_colour(const std::string& file, int r, int g, int b) {
  const std::string svg = read_file(file);
  const int want[3] = {r, g, b};
  for (size_t pos = 0; (pos = svg.find("stroke:rgb(", pos)) != std::string::npos; ++pos) {
    double c[3];
    if (std::sscanf(svg.c_str() + pos, "stroke:rgb(%lf%%,%lf%%,%lf%%)", &c[0], &c[1], &c[2]) != 3)
      continue;
    bool same = true;
    for (int i = 0; i < 3; ++i) same = same && std::fabs(c[i] * 2.55 - want[i]) < 0.6;
    if (same) return true;
  }
  return false;
}

}  // namespace ceac::test
