// The report's figures with PLplot (pngcairo). One plstream per figure; its destructor writes it.
#include <plstream.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "report/report.hpp"

namespace ceac::report {

namespace {
/// A white-background stream with a readable palette: 1 black, 2 red, 3 green, 4 orange, 5 blue,
/// 6 grey, 7 light green (ribbon).
plstream* open(const std::string& png, int width, int height) {
  auto* pls = new plstream();
  pls->sdev("pngcairo");
  pls->sfnam(png.c_str());
  pls->spage(0, 0, width, height, 0, 0);
  pls->scolbg(255, 255, 255);
  pls->init();
  pls->scol0(1, 0, 0, 0);
  pls->scol0(2, 220, 30, 30);
  pls->scol0(3, 30, 150, 30);
  pls->scol0(4, 240, 150, 0);
  pls->scol0(5, 30, 80, 220);
  pls->scol0(6, 150, 150, 150);
  pls->scol0(7, 190, 235, 190);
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
}  // namespace

void plot_joint_angles(const std::string& png, const std::string& title, const analysis::Trial& t,
                       const std::vector<bool>& active) {
  std::unique_ptr<plstream> pls(open(png, 900, 450));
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
  pls->env(t.t_s.front(), t.t_s.back(), lo, top, 0, 0);
  pls->lab("time (s)", "angle from start (deg)", title.c_str());
  // Elbow-active ribbon along the top: filled boxes over the active intervals.
  pls->col0(7);
  for (size_t i = 0; i < active.size();) {
    if (!active[i]) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < active.size() && active[j]) ++j;
    const double x[4] = {t.t_s[i], t.t_s[j - 1], t.t_s[j - 1], t.t_s[i]};
    const double y[4] = {hi + 0.25 * ribbon, hi + 0.25 * ribbon, hi + 1.25 * ribbon,
                         hi + 1.25 * ribbon};
    pls->fill(4, x, y);
    i = j;
  }
  const int colours[3] = {2, 4, 3};
  const char* names[3] = {"trunk", "shoulder", "elbow"};
  for (int j = 0; j < 3; ++j) {
    pls->col0(colours[j]);
    pls->line(static_cast<int>(t.size()), t.t_s.data(), rel[j].data());
    pls->mtex("t", -1.5 - 1.2 * j, 0.02, 0.0, names[j]);
  }
  pls->col0(3);
  pls->mtex("t", -1.5, 0.98, 1.0, "ribbon: elbow active");
}

void plot_xy(const std::string& png, const std::string& title, const std::string& xlabel,
             const std::string& ylabel, const std::vector<Series>& series, bool equal_axes) {
  std::unique_ptr<plstream> pls(open(png, 600, 560));
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const auto& s : series) {
    bounds(s.x, xlo, xhi);
    bounds(s.y, ylo, yhi);
  }
  pad(xlo, xhi);
  pad(ylo, yhi);
  pls->env(xlo, xhi, ylo, yhi, equal_axes ? 1 : 0, 0);
  pls->lab(xlabel.c_str(), ylabel.c_str(), title.c_str());
  for (size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    pls->col0(s.colour);
    if (!s.x.empty() && s.marker == 0)
      pls->line(static_cast<int>(s.x.size()), s.x.data(), s.y.data());
    else if (!s.x.empty())  // scatter (e.g. ceac tune's candidates)
      pls->poin(static_cast<int>(s.x.size()), s.x.data(), s.y.data(), s.marker);
    pls->mtex("t", -1.5 - 1.2 * static_cast<double>(i), 0.03, 0.0, s.label.c_str());
  }
}

void plot_bars(const std::string& png, const std::string& title, const std::string& ylabel,
               const std::string names[2], const std::vector<BarGroup>& groups) {
  std::unique_ptr<plstream> pls(open(png, 160 + 110 * static_cast<int>(groups.size()), 420));
  double lo = 0, hi = 0;
  for (const auto& g : groups)
    for (int i = 0; i < 2; ++i)
      if (std::isfinite(g.mean[i])) {
        const double sd = std::isfinite(g.sd[i]) ? g.sd[i] : 0.0;
        lo = std::min(lo, g.mean[i] - sd);
        hi = std::max(hi, g.mean[i] + sd);
      }
  pad(lo, hi);
  hi += 0.1 * (hi - lo);  // room for the stars
  const double n = static_cast<double>(groups.size());
  pls->env(0, n, lo, hi, 0, -2);  // no axes: the x axis carries condition labels, not numbers
  pls->box("bc", 0, 0, "bcnstv", 0, 0);
  pls->lab("", ylabel.c_str(), title.c_str());
  const int colours[2] = {1, 2};
  for (size_t k = 0; k < groups.size(); ++k) {
    const auto& g = groups[k];
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(g.mean[i])) continue;
      const double x0 = k + 0.15 + 0.35 * i, x1 = x0 + 0.3;
      const double x[4] = {x0, x1, x1, x0}, y[4] = {0, 0, g.mean[i], g.mean[i]};
      pls->col0(i == 0 ? 6 : 2);
      pls->fill(4, x, y);
      pls->col0(colours[i]);
      if (std::isfinite(g.sd[i])) {
        const double xm[1] = {(x0 + x1) / 2}, ym[1] = {g.mean[i] - g.sd[i]},
                     yp[1] = {g.mean[i] + g.sd[i]};
        pls->erry(1, xm, ym, yp);
      }
    }
    pls->col0(1);
    const double top = std::max(g.mean[0] + (std::isfinite(g.sd[0]) ? g.sd[0] : 0),
                                g.mean[1] + (std::isfinite(g.sd[1]) ? g.sd[1] : 0));
    pls->ptex(k + 0.5, (std::isfinite(top) ? top : 0) + 0.04 * (hi - lo), 1, 0, 0.5,
              g.stars.c_str());
    pls->mtex("b", 1.2, (k + 0.5) / n, 0.5, g.label.c_str());
  }
  pls->col0(6);
  pls->mtex("t", 0.6, 0.0, 0.0, (names[0] + " (grey)").c_str());
  pls->col0(2);
  pls->mtex("t", 0.6, 1.0, 1.0, (names[1] + " (red)").c_str());
}

}  // namespace ceac::report
