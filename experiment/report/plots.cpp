// The report's figures with PLplot's cairo drivers: PNG (pngcairo), SVG (svgcairo), PDF
// (pdfcairo), at a size in mm. One plstream per file; its destructor writes it.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "analysis/stats.hpp"
#include "report/plot_stream.hpp"
#include "report/report.hpp"

namespace ceac::report {

namespace detail {

constexpr double kMmPerInch = 25.4;

// Page in mm: pixels at the style's dpi for PNG, points (1/72 in) for the vector formats (what
// the cairo drivers take).
std::unique_ptr<plstream> open(const std::string& file, const std::string& format, double width_mm,
                               double height_mm, const FigureStyle& style, int cols, int rows) {
  auto pls = std::make_unique<plstream>();
  if (cols * rows > 1) pls->ssub(cols, rows);
  const bool raster = format == "png";
  const double unit_per_mm = (raster ? style.dpi : 72.0) / kMmPerInch;
  pls->sdev((format + "cairo").c_str());
  pls->sfnam(file.c_str());
  pls->spage(raster ? style.dpi : 72.0, raster ? style.dpi : 72.0,
             static_cast<PLINT>(std::lround(width_mm * unit_per_mm)),
             static_cast<PLINT>(std::lround(height_mm * unit_per_mm)), 0, 0);
  pls->scolbg(255, 255, 255);
  pls->init();
  // Character height in mm: PLplot's size is roughly the capital height, ~0.7 of the em. The
  // cairo drivers take PLplot's mm at 72 per inch (checked: SVG glyphs come out at the size
  // asked); a PNG at `dpi` needs its text, ticks and lines scaled by dpi / 72 to print the same.
  const double scale = raster ? style.dpi / 72.0 : 1.0;
  pls->schr(style.font_pt / 72.0 * kMmPerInch * 0.7 * scale, 1.0);
  pls->smaj(1.5 * scale, 1.0);
  pls->smin(0.8 * scale, 1.0);
  pls->width(0.75 * scale);
  pls->scol0(1, 0, 0, 0);
  pls->scol0(2, 220, 30, 30);
  pls->scol0(3, 30, 150, 30);
  pls->scol0(4, 240, 150, 0);
  pls->scol0(5, 30, 80, 220);
  pls->scol0(6, 150, 150, 150);
  pls->scol0(7, 190, 235, 190);
  pls->scol0(8, 245, 190, 190);
  pls->scol0(9, 130, 60, 170);
  pls->scol0(10, 215, 215, 215);
  pls->scol0(11, 170, 0, 40);
  pls->col0(1);
  return pls;
}

void bounds(const std::vector<double>& v, double& lo, double& hi) {
  for (double x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
}

void pad(double& lo, double& hi) {
  if (!(hi > lo)) lo -= 1, hi += 1;
  const double m = 0.05 * (hi - lo);
  lo -= m;
  hi += m;
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

void annotate_svg(const std::string& file, const Words& words) {
  std::string svg;
  {
    std::ifstream in(file, std::ios::binary);
    svg.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const size_t root = svg.find("<svg");
  const size_t end = root == std::string::npos ? root : svg.find('>', root);
  if (end == std::string::npos) throw std::runtime_error(file + ": no <svg> element written");
  std::string text = "\n<title>" + xml_escape(words.title) + "</title>\n<desc>";
  for (size_t i = 0; i < words.labels.size(); ++i)
    text += (i ? "\n" : "") + xml_escape(words.labels[i]);
  text += "</desc>";
  svg.insert(end + 1, text);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << svg;
  if (!out) throw std::runtime_error(file + ": write failed");
}

}  // namespace detail

namespace {

using detail::bounds;
using detail::each_format;
using detail::pad;

// One bar panel in the current subpage / viewport, on a page `page_width_mm` wide.
void draw_bars(plstream& pls, const BarPanel& panel, const std::string names[2],
               double page_width_mm, const FigureStyle& style) {
  double lo = 0, hi = 0;
  for (const auto& g : panel.groups)
    for (int i = 0; i < 2; ++i)
      if (std::isfinite(g.mean[i])) {
        const double sd = std::isfinite(g.sd[i]) ? g.sd[i] : 0.0;
        lo = std::min(lo, g.mean[i] - sd);
        hi = std::max(hi, g.mean[i] + sd);
      }
  pad(lo, hi);
  hi += 0.12 * (hi - lo);  // room for the stars
  const double n = std::max<double>(1, static_cast<double>(panel.groups.size()));
  pls.vsta();
  pls.wind(0, n, lo, hi);
  pls.col0(1);
  pls.box("bc", 0, 0, "bcnstv", 0, 0);  // the x axis carries condition labels, not numbers
  // The legend words side by side above the frame if they fit (the sans font's glyphs advance
  // ~0.55 em on average), else on two lines with the title above both: a narrow panel of a
  // three-column grid (Fig. 9) wrote them over each other.
  const std::string left = names[0] + " (grey)", right = names[1] + " (red)";
  PLFLT vx0 = 0, vx1 = 1, vy0 = 0, vy1 = 1;
  pls.gvpd(vx0, vx1, vy0, vy1);
  const double panel_mm = (vx1 - vx0) * page_width_mm;
  const double words_mm = static_cast<double>(left.size() + right.size() + 2) * 0.55 *
                          style.font_pt / 72.0 * detail::kMmPerInch;
  const bool stacked = words_mm > panel_mm;
  pls.lab("", panel.ylabel.c_str(), stacked ? "" : panel.title.c_str());
  if (stacked) pls.mtex("t", 3.4, 0.5, 0.5, panel.title.c_str());
  for (size_t k = 0; k < panel.groups.size(); ++k) {
    const auto& g = panel.groups[k];
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(g.mean[i])) continue;
      const double x0 = k + 0.15 + 0.35 * i, x1 = x0 + 0.3;
      const double x[4] = {x0, x1, x1, x0}, y[4] = {0, 0, g.mean[i], g.mean[i]};
      pls.col0(i == 0 ? 6 : 2);
      pls.fill(4, x, y);
      pls.col0(1);
      if (std::isfinite(g.sd[i])) {
        const double xm[1] = {(x0 + x1) / 2}, ym[1] = {g.mean[i] - g.sd[i]},
                     yp[1] = {g.mean[i] + g.sd[i]};
        pls.erry(1, xm, ym, yp);
      }
    }
    pls.col0(1);
    double top = 0;
    for (int i = 0; i < 2; ++i)
      if (std::isfinite(g.mean[i]))
        top = std::max(top, g.mean[i] + (std::isfinite(g.sd[i]) ? g.sd[i] : 0));
    pls.ptex(k + 0.5, top + 0.04 * (hi - lo), 1, 0, 0.5, g.stars.c_str());
    // Two lines under each pair (e.g. speed, then size): no label runs into the next.
    pls.mtex("b", 1.2, (k + 0.5) / n, 0.5, g.label.c_str());
    if (!g.sublabel.empty()) pls.mtex("b", 2.4, (k + 0.5) / n, 0.5, g.sublabel.c_str());
  }
  pls.col0(6);
  pls.mtex("t", stacked ? 2.2 : 0.9, 0.0, 0.0, left.c_str());
  pls.col0(2);
  pls.mtex("t", 0.9, 1.0, 1.0, right.c_str());
  pls.col0(1);
}

detail::Words bar_words(const std::string& title, const std::vector<BarPanel>& panels,
                        const std::string names[2]) {
  detail::Words w{title, {names[0], names[1]}};
  for (const auto& p : panels) {
    w.labels.push_back(p.title);
    w.labels.push_back(p.ylabel);
    for (const auto& g : p.groups)
      w.labels.push_back(g.label + (g.sublabel.empty() ? "" : " " + g.sublabel) + ": " + g.stars);
  }
  return w;
}

}  // namespace

std::vector<std::pair<double, double>> spans_where(const std::vector<double>& x,
                                                   const std::vector<bool>& flag) {
  if (x.size() != flag.size())
    throw std::invalid_argument("spans_where: " + std::to_string(x.size()) + " x values for " +
                                std::to_string(flag.size()) + " flags");
  std::vector<std::pair<double, double>> spans;
  for (size_t i = 0; i < flag.size();) {
    if (!flag[i]) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < flag.size() && flag[j]) ++j;
    spans.emplace_back(x[i], x[std::min(j, x.size() - 1)]);
    i = j;
  }
  return spans;
}

void plot_joint_angles(const std::string& base, const FigureStyle& style, const std::string& title,
                       const analysis::Trial& t, const std::vector<bool>& active) {
  std::vector<double> rel[3];
  const std::vector<double>* src[3] = {&t.trunk_deg, &t.shoulder_deg, &t.elbow_deg};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int j = 0; j < 3; ++j) {
    for (double v : *src[j]) rel[j].push_back(v - src[j]->front());  // relative to the start
    bounds(rel[j], lo, hi);
  }
  pad(lo, hi);
  const double ribbon = (hi - lo) * 0.06;
  const double top = hi + ribbon * 1.5;
  const detail::Words words{title,
                            {"time (s)", "joint angle from its start (deg)", "trunk", "shoulder",
                             "elbow", "ribbon: elbow active"}};
  const auto active_spans = spans_where(t.t_s, active);
  each_format(
      base, style.column_mm, style.column_mm * 0.6, style,
      [&](plstream& pls) {
        pls.env(t.t_s.front(), t.t_s.back(), lo, top, 0, 0);
        pls.lab("time (s)", "joint angle from its start (deg)", title.c_str());
        // Elbow-active ribbon along the top: filled boxes over the active intervals.
        pls.col0(7);
        for (const auto& [x0, x1] : active_spans) {
          const double x[4] = {x0, x1, x1, x0};
          const double y[4] = {hi + 0.25 * ribbon, hi + 0.25 * ribbon, hi + 1.25 * ribbon,
                               hi + 1.25 * ribbon};
          pls.fill(4, x, y);
        }
        const int colours[3] = {2, 4, 3};
        const char* names[3] = {"trunk", "shoulder", "elbow"};
        for (int j = 0; j < 3; ++j) {
          pls.col0(colours[j]);
          pls.line(static_cast<int>(t.size()), t.t_s.data(), rel[j].data());
          pls.mtex("t", -1.5 - 1.2 * j, 0.02, 0.0, names[j]);
        }
        pls.col0(3);
        pls.mtex("t", -1.5, 0.98, 1.0, "ribbon: elbow active");
      },
      1, 1, words);
}

void plot_xy(const std::string& base, const FigureStyle& style, const std::string& title,
             const std::string& xlabel, const std::string& ylabel,
             const std::vector<Series>& series, bool equal_axes,
             const std::vector<Shading>& shading) {
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const auto& s : series) {
    bounds(s.x, xlo, xhi);
    bounds(s.y, ylo, yhi);
  }
  pad(xlo, xhi);
  pad(ylo, yhi);
  detail::Words words{title, {xlabel, ylabel}};
  for (const auto& s : series) words.labels.push_back(s.label);
  for (const auto& s : shading) words.labels.push_back(s.label);
  each_format(
      base, style.column_mm, style.column_mm * 0.9, style,
      [&](plstream& pls) {
        pls.env(xlo, xhi, ylo, yhi, equal_axes ? 1 : 0, 0);
        pls.lab(xlabel.c_str(), ylabel.c_str(), title.c_str());
        // Shading first, so the series are drawn over it; the frame again over the shading.
        for (size_t i = 0; i < shading.size(); ++i) {
          pls.col0(shading[i].colour);
          for (const auto& [x0, x1] : shading[i].spans) {
            const double x[4] = {std::max(x0, xlo), std::min(x1, xhi), std::min(x1, xhi),
                                 std::max(x0, xlo)};
            const double y[4] = {ylo, ylo, yhi, yhi};
            pls.fill(4, x, y);
          }
        }
        // The words under the series' own, in black (light grey text on white does not read).
        pls.col0(1);
        for (size_t i = 0; i < shading.size(); ++i)
          pls.mtex("t", -1.5 - 1.2 * static_cast<double>(series.size() + i), 0.03, 0.0,
                   shading[i].label.c_str());
        if (!shading.empty()) pls.box("bc", 0, 0, "bc", 0, 0);
        for (size_t i = 0; i < series.size(); ++i) {
          const auto& s = series[i];
          pls.col0(s.colour);
          if (!s.x.empty() && s.marker == 0)
            pls.line(static_cast<int>(s.x.size()), s.x.data(), s.y.data());
          else if (!s.x.empty())  // scatter (e.g. ceac tune's candidates)
            pls.poin(static_cast<int>(s.x.size()), s.x.data(), s.y.data(), s.marker);
          pls.mtex("t", -1.5 - 1.2 * static_cast<double>(i), 0.03, 0.0, s.label.c_str());
        }
      },
      1, 1, words);
}

void plot_bars(const std::string& base, const FigureStyle& style, const std::string& title,
               const std::string& ylabel, const std::string names[2],
               const std::vector<BarGroup>& groups) {
  const double width_mm =
      std::max(style.column_mm, 30.0 + 14.0 * static_cast<double>(groups.size()));
  each_format(
      base, width_mm, style.column_mm * 0.75, style,
      [&](plstream& pls) {
        pls.adv(0);
        draw_bars(pls, {title, ylabel, groups}, names, width_mm, style);
      },
      1, 1, bar_words(title, {{title, ylabel, groups}}, names));
}

void plot_bar_panels(const std::string& base, const FigureStyle& style, int rows, int cols,
                     const std::vector<BarPanel>& panels, const std::string names[2]) {
  // A double column (2 x the column width) for grids wider than one panel.
  const double width_mm = cols > 1 ? 2 * style.column_mm : style.column_mm;
  const double height_mm = rows * style.column_mm * 0.55;
  each_format(
      base, width_mm, height_mm, style,
      [&](plstream& pls) {
        for (const auto& panel : panels) {
          pls.adv(0);
          draw_bars(pls, panel, names, width_mm, style);
        }
      },
      cols, rows, bar_words(std::filesystem::path(base).filename().string(), panels, names));
}

}  // namespace ceac::report
