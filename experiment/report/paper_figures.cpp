// The paper's trial figures: the line demonstration (Fig. 3) and the 3-D reaching paths (Fig. 8),
// on the report's PLplot stream (plot_stream.hpp), in every format of the style.
#include <plstream.h>  // before plstrm.h, which needs its types
#include <plstrm.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "report/plot_stream.hpp"
#include "report/report.hpp"
#include "util/csv.hpp"

namespace ceac::report {

namespace {

using detail::bounds;
using detail::each_format;
using detail::pad;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kCm = 100.0;

std::vector<double> scaled(const std::vector<double>& v, double k) {
  std::vector<double> o(v.size());
  for (size_t i = 0; i < v.size(); ++i) o[i] = v[i] * k;
  return o;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// At most kMaxPoints per line (every k-th sample and the last; ~7 per mm of a printed panel):
// a 120 s trial at 100 Hz would otherwise make a megabyte of SVG path.
constexpr size_t kMaxPoints = 400;
std::vector<double> thinned(const std::vector<double>& v) {
  if (v.size() <= kMaxPoints) return v;
  const size_t k = (v.size() + kMaxPoints - 1) / kMaxPoints;
  std::vector<double> o;
  for (size_t i = 0; i < v.size(); i += k) o.push_back(v[i]);
  if ((v.size() - 1) % k) o.push_back(v.back());
  return o;
}

void line(plstream& pls, const std::vector<double>& x, const std::vector<double>& y) {
  const auto tx = thinned(x), ty = thinned(y);
  if (tx.size() >= 2) pls.line(static_cast<int>(tx.size()), tx.data(), ty.data());
}

// The axis ranges shared by the columns, so that they compare at a glance.
struct Ranges {
  double y[2], z[2], t_end, v[2], angle[2];
};

// Filled boxes over the runs of `on` (true) or of !`on` between y0 and y1.
void ribbon(plstream& pls, const std::vector<double>& t, const std::vector<bool>& active, bool on,
            double y0, double y1) {
  for (size_t i = 0; i < active.size() && i < t.size();) {
    if (active[i] != on) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < active.size() && j < t.size() && active[j] == on) ++j;
    // A run ends where the next starts, so that single samples are visible too.
    const double t1 = j < t.size() ? t[j] : t.back();
    const double x[4] = {t[i], t1, t1, t[i]}, y[4] = {y0, y0, y1, y1};
    pls.fill(4, x, y);
    i = j;
  }
}

// Row 1: the pen in the y-z plane (forward, height) with A, B, B' on the surface.
void draw_path_panel(plstream& pls, const LineColumn& c, const LineMarks& marks, const Ranges& r,
                     const std::string& title) {
  const double ylo = r.y[0], yhi = r.y[1], zlo = r.z[0], zhi = r.z[1];
  pls.vpor(0.16, 0.80, 0.2, 0.77);  // room above the top row for the figure's title
  pls.wind(ylo, yhi, zlo, zhi);
  pls.col0(1);
  pls.box("bcnt", 0, 0, "bcntv", 0, 0);
  pls.lab("pen forward, y (cm)", "pen height, z (cm)", title.c_str());
  // Reference lines solid and light (a dashed PLplot line is one SVG path per dash).
  pls.col0(10);
  line(pls, {ylo, yhi}, {0.0, 0.0});  // the drawing surface
  if (c.extended) {                   // solid: PLplot draws a dashed line as one SVG path per dash
    pls.col0(6);
    line(pls, scaled(c.extended->y_m, kCm), scaled(c.extended->z_m, kCm));
  }
  pls.col0(c.colour);
  line(pls, scaled(c.line.y_m, kCm), scaled(c.line.z_m, kCm));
  pls.col0(1);
  const std::pair<double, const char*> points[] = {
      {marks.a_m, "A"}, {marks.b_m, "B"}, {marks.b_prime_m, "B'"}};
  for (const auto& [y, name] : points) {
    if (!std::isfinite(y)) continue;
    const double px[1] = {y * kCm}, pz[1] = {0.0};
    pls.poin(1, px, pz, 17);
    pls.ptex(y * kCm, zlo + 0.06 * (zhi - zlo), 0, 0, 0.5, name);
  }
  double farthest = -kInf, lift = 0;
  for (size_t i = 0; i < c.line.size(); ++i) {
    farthest = std::max(farthest, c.line.y_m[i]);
    lift = std::max(lift, c.line.z_m[i]);
  }
  pls.col0(c.colour);
  pls.mtex("t", -1.3, 0.03, 0.0,
           ("farthest " + fmt("%.1f cm", farthest * kCm) + ", up to " + fmt("%.1f mm", lift * 1000))
               .c_str());
  if (c.extended) {
    double reach = -kInf;
    for (double y : c.extended->y_m) reach = std::max(reach, y);
    pls.mtex("t", -2.5, 0.03, 0.0, ("to B' (grey): " + fmt("%.1f cm", reach * kCm)).c_str());
  }
  pls.col0(1);
}

// Row 2: pen position forward (left axis) and its velocity (right axis) against time.
void draw_position_panel(plstream& pls, const LineColumn& c, const LineMarks& marks,
                         const Ranges& r, const std::vector<double>& velocity) {
  const double t_end = r.t_end;
  pls.vpor(0.16, 0.80, 0.2, 0.92);
  pls.wind(0, t_end, r.y[0], r.y[1]);
  pls.col0(1);
  pls.box("bcnt", 0, 0, "bntv", 0, 0);
  pls.lab("time (s)", "pen forward, y (cm)", "");
  const std::pair<double, const char*> points[] = {
      {marks.a_m, "A"}, {marks.b_m, "B"}, {marks.b_prime_m, "B'"}};
  for (const auto& [y, name] : points) {
    if (!std::isfinite(y)) continue;
    pls.col0(10);
    line(pls, {0.0, t_end}, {y * kCm, y * kCm});
    pls.col0(6);
    pls.ptex(0.93 * t_end, y * kCm + 0.015 * (r.y[1] - r.y[0]), 0, 0, 1.0, name);
  }
  pls.col0(c.colour);
  line(pls, c.line.t_s, scaled(c.line.y_m, kCm));
  pls.mtex("t", -1.3, 0.03, 0.0, "position");
  // The velocity on its own axis, at the right.
  pls.wind(0, t_end, r.v[0], r.v[1]);
  pls.col0(1);
  pls.box("", 0, 0, "cmtv", 0, 0);
  pls.mtex("r", 3.2, 0.5, 0.5, "pen velocity forward (cm/s)");
  line(pls, c.line.t_s, scaled(velocity, kCm));
  pls.mtex("t", -1.3, 0.45, 0.0, "velocity (black)");
}

// Row 3: trunk, shoulder, elbow from their start against time, the motor ribbon beneath.
void draw_angles_panel(plstream& pls, const LineColumn& c, const Ranges& r) {
  const analysis::Trial& t = c.line;
  const double t_end = r.t_end, lo = r.angle[0], hi = r.angle[1];
  const double band = 0.07 * (hi - lo);
  const double bottom = lo - 1.6 * band;
  pls.vpor(0.16, 0.80, 0.2, 0.92);
  pls.wind(0, t_end, bottom, hi);
  pls.col0(1);
  pls.box("bcnt", 0, 0, "bcntv", 0, 0);
  pls.lab("time (s)", "joint angle from its start (deg)", "");
  pls.col0(10);
  line(pls, {0.0, t_end}, {0.0, 0.0});
  // The ribbon (the paper's: green = elbow motor active, red = inactive).
  if (c.motor_active.empty()) {
    pls.col0(6);
    pls.ptex(0.5 * t_end, bottom + 0.8 * band, 0, 0, 0.5, "no motor");
  } else {
    pls.col0(7);
    ribbon(pls, t.t_s, c.motor_active, true, bottom + 0.3 * band, bottom + 1.3 * band);
    pls.col0(8);
    ribbon(pls, t.t_s, c.motor_active, false, bottom + 0.3 * band, bottom + 1.3 * band);
  }
  const int colours[3] = {2, 4, 3};
  const char* names[3] = {"trunk", "shoulder", "elbow"};
  const double at[3] = {0.03, 0.25, 0.55};
  double trunk_min = 0;
  for (int j = 0; j < 3; ++j) {
    const std::vector<double>& src = j == 0 ? t.trunk_deg : j == 1 ? t.shoulder_deg : t.elbow_deg;
    std::vector<double> rel(src.size());
    for (size_t i = 0; i < src.size(); ++i) rel[i] = src[i] - src.front();
    if (j == 0)
      for (double v : rel) trunk_min = std::min(trunk_min, v);
    pls.col0(colours[j]);
    line(pls, t.t_s, rel);
    pls.mtex("t", -1.3, at[j], 0.0, names[j]);
  }
  pls.col0(2);
  pls.mtex("t", -2.5, 0.03, 0.0, ("trunk lowest " + fmt("%+.1f deg", trunk_min)).c_str());
  if (!c.motor_active.empty()) {
    pls.col0(3);
    pls.mtex("t", -3.7, 0.03, 0.0, "ribbon: motor on (green), off (red)");
  }
  pls.col0(1);
}

}  // namespace

std::vector<bool> motor_active(const analysis::Trial& t) {
  std::optional<size_t> omega, flag;
  for (size_t c = 0; c < t.extra_names.size(); ++c) {
    if (t.extra_names[c] == "omega_deg_s") omega = c;
    if (t.extra_names[c] == "elbow_active") flag = c;
  }
  std::vector<bool> active;
  if (!omega && !flag) return active;
  active.resize(t.size(), false);
  for (size_t i = 0; i < t.size(); ++i) {
    if (omega) {
      const auto v = util::parse_double(t.extra_cells[i][*omega]);
      active[i] = v && std::fabs(*v) > 0.0;
    } else {
      const auto v = util::parse_double(t.extra_cells[i][*flag]);
      active[i] = v && *v != 0.0;
    }
  }
  return active;
}

LineColumn line_column(const std::string& label, const analysis::Trial& raw, int colour,
                       const analysis::AnalysisConfig& cfg) {
  LineColumn c;
  c.label = label;
  c.line = analysis::filter_trial(raw, cfg);
  c.motor_active = motor_active(raw);
  c.colour = colour;
  return c;
}

void plot_line_demonstration(const std::string& base, const FigureStyle& style,
                             const std::string& title, const std::vector<LineColumn>& columns,
                             const LineMarks& marks, bool shared_time) {
  if (columns.empty()) return;
  Ranges r{{kInf, -kInf}, {-0.3, 1.0}, 0.0, {kInf, -kInf}, {kInf, -kInf}};  // z: a few mm of lift
  std::vector<std::vector<double>> velocity;
  for (double m : {marks.a_m, marks.b_m, marks.b_prime_m})
    if (std::isfinite(m)) bounds({m * kCm}, r.y[0], r.y[1]);
  bounds({0.0}, r.angle[0], r.angle[1]);
  for (const auto& c : columns) {
    if (!c.line.t_s.empty()) r.t_end = std::max(r.t_end, c.line.t_s.back());
    velocity.push_back(analysis::derivative(c.line.t_s, c.line.y_m));
    bounds(scaled(velocity.back(), kCm), r.v[0], r.v[1]);
    for (const analysis::Trial* t : {&c.line, c.extended ? &*c.extended : nullptr}) {
      if (!t) continue;
      bounds(scaled(t->y_m, kCm), r.y[0], r.y[1]);
      bounds(scaled(t->z_m, kCm), r.z[0], r.z[1]);
    }
    for (const auto* joint : {&c.line.trunk_deg, &c.line.shoulder_deg, &c.line.elbow_deg})
      for (double v : *joint) bounds({v - joint->front()}, r.angle[0], r.angle[1]);
  }
  if (!(r.t_end > 0)) r.t_end = 1;
  for (double* range : {r.y, r.z, r.v, r.angle}) pad(range[0], range[1]);
  // Room for the legends at the top.
  r.z[1] += 0.3 * (r.z[1] - r.z[0]);
  r.v[1] += 0.15 * (r.v[1] - r.v[0]);
  r.angle[1] += 0.6 * (r.angle[1] - r.angle[0]);
  const double ypos_hi = r.y[1] + 0.15 * (r.y[1] - r.y[0]);
  detail::Words words{title, {}};
  for (const auto& c : columns) words.labels.push_back(c.label);
  for (const char* l :
       {"pen forward, y (cm)", "pen height, z (cm)", "time (s)", "pen velocity forward (cm/s)",
        "joint angle from its start (deg)", "trunk", "shoulder", "elbow"})
    words.labels.push_back(l);
  const std::pair<double, const char*> points[] = {
      {marks.a_m, "A"}, {marks.b_m, "B"}, {marks.b_prime_m, "B'"}};
  for (const auto& [y, name] : points)
    if (std::isfinite(y))
      words.labels.push_back(std::string(name) + " at " + fmt("%.1f cm", y * kCm));
  const int n = static_cast<int>(columns.size());
  // Two journal columns for up to three arms; wider for more (Fig. 4's five speeds), so that
  // every panel keeps the width it has with three.
  const double width_mm = n > 1 ? std::max(2.0, 0.66 * n) * style.column_mm : style.column_mm;
  each_format(
      base, width_mm, 3 * style.column_mm * 0.5, style,
      [&](plstream& pls) {
        // Subpages run left to right, then down: the three rows of every column.
        for (size_t k = 0; k < columns.size(); ++k) {
          pls.adv(0);
          draw_path_panel(pls, columns[k], marks, r, columns[k].label);
          if (k == columns.size() / 2) pls.mtex("t", 3.4, 0.5, 0.5, title.c_str());
        }
        auto own = [&](size_t k, Ranges c) {
          if (!shared_time && columns[k].line.size() > 1) c.t_end = columns[k].line.t_s.back();
          return c;
        };
        Ranges rp = r;
        rp.y[1] = ypos_hi;
        for (size_t k = 0; k < columns.size(); ++k) {
          pls.adv(0);
          draw_position_panel(pls, columns[k], marks, own(k, rp), velocity[k]);
        }
        for (size_t k = 0; k < columns.size(); ++k) {
          pls.adv(0);
          draw_angles_panel(pls, columns[k], own(k, r));
        }
      },
      n, 3, words);
}

std::vector<ReachTarget> load_targets(const std::string& file) {
  const auto table = util::read_csv(file);
  const size_t id = table.require("target"), x = table.require("x"), y = table.require("y"),
               z = table.require("depth_m");
  std::vector<ReachTarget> out;
  for (size_t r = 0; r < table.rows.size(); ++r)
    out.push_back({static_cast<int>(table.number(r, id)), table.number(r, x), table.number(r, y),
                   table.number(r, z)});
  return out;
}

void plot_reaching_3d(const std::string& base, const FigureStyle& style, const std::string& title,
                      const std::vector<ReachTarget>& targets, const std::vector<Path3>& paths) {
  double lo[3] = {kInf, kInf, 0.0}, hi[3] = {-kInf, -kInf, -kInf};
  for (const auto& t : targets) {
    const double v[3] = {t.x_m, t.y_m, t.z_m};
    for (int a = 0; a < 3; ++a) bounds({v[a] * kCm}, lo[a], hi[a]);
  }
  for (const auto& p : paths) {
    bounds(scaled(p.x_m, kCm), lo[0], hi[0]);
    bounds(scaled(p.y_m, kCm), lo[1], hi[1]);
    bounds(scaled(p.z_m, kCm), lo[2], hi[2]);
  }
  for (int a = 0; a < 3; ++a) pad(lo[a], hi[a]);
  lo[2] = std::min(lo[2], 0.0);
  // Equal scales on the three axes: the box's sides in proportion to the ranges.
  const double span = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double bx = 1.5 * (hi[0] - lo[0]) / span, by = 1.5 * (hi[1] - lo[1]) / span,
               bz = 1.5 * (hi[2] - lo[2]) / span;
  detail::Words words{title, {"pen right, x (cm)", "pen forward, y (cm)", "pen height, z (cm)"}};
  for (const auto& p : paths) words.labels.push_back(p.label);
  for (const auto& t : targets) words.labels.push_back("T" + std::to_string(t.id));
  each_format(
      base, style.column_mm, style.column_mm * 0.85, style,
      [&](plstream& pls) {
        pls.adv(0);
        pls.vpor(0.0, 1.0, 0.0, 0.84);
        pls.wind(-1.25, 1.25, -0.95, 1.15);
        pls.w3d(bx, by, bz, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], 30, -50);
        pls.col0(1);
        pls.box3("bnstu", "pen right, x (cm)", 0, 0, "bnstu", "pen forward, y (cm)", 0, 0, "bnstu",
                 "pen height, z (cm)", 0, 0);
        // Everything else is projected here and drawn in 2-D: plline3 writes one path per segment
        // (a megabyte of SVG for two rounds), and 3-D text (plptex3) lies sheared in its plane.
        PLStream* stream = nullptr;
        plgpls(&stream);
        const PLStream& p3 = *stream;
        auto project = [&](double x, double y, double z, double& px, double& py) {
          px = (x - p3.basecx) * p3.cxx + (y - p3.basecy) * p3.cxy;
          py = (x - p3.basecx) * p3.cyx + (y - p3.basecy) * p3.cyy + (z - p3.ranmi) * p3.cyz;
        };
        auto draw3 = [&](const std::vector<double>& x, const std::vector<double>& y,
                         const std::vector<double>& z) {
          std::vector<double> px(x.size()), py(x.size());
          for (size_t i = 0; i < x.size(); ++i) project(x[i], y[i], z[i], px[i], py[i]);
          line(pls, px, py);
        };
        pls.mtex("t", 2.6, 0.5, 0.5, title.c_str());
        // Targets: the 1 cm tolerance sphere (three great circles), a rod to the screen, its
        // number.
        constexpr int kN = 36;
        for (const auto& t : targets) {
          const double cx = t.x_m * kCm, cy = t.y_m * kCm, cz = t.z_m * kCm, r = 1.0;
          pls.col0(6);
          for (int plane = 0; plane < 3; ++plane) {
            std::vector<double> x, y, z;
            for (int i = 0; i <= kN; ++i) {
              const double a = 2 * M_PI * i / kN, u = r * std::cos(a), v = r * std::sin(a);
              x.push_back(cx + (plane == 2 ? 0.0 : u));
              y.push_back(cy + (plane == 0 ? v : plane == 1 ? 0.0 : u));
              z.push_back(cz + (plane == 0 ? 0.0 : v));
            }
            draw3(x, y, z);
          }
          if (cz > r) {
            pls.col0(10);
            draw3({cx, cx}, {cy, cy}, {0.0, cz - r});
          }
          double px, py;
          project(cx, cy, cz + 1.4 * r, px, py);
          pls.col0(1);
          pls.ptex(px, py, 1, 0, 0.5, ("T" + std::to_string(t.id)).c_str());
        }
        for (size_t i = 0; i < paths.size(); ++i) {
          const auto& p = paths[i];
          pls.col0(p.colour);
          draw3(scaled(p.x_m, kCm), scaled(p.y_m, kCm), scaled(p.z_m, kCm));
          pls.mtex("t", 1.4 - 1.2 * static_cast<double>(i), 0.98, 1.0, p.label.c_str());
        }
        pls.col0(1);
      },
      1, 1, words);
}

}  // namespace ceac::report
