#include "analysis/trial.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

namespace ceac::analysis {

namespace {
const char* const kColumns[] = {"t",         "pen_x",        "pen_y",     "pen_z",
                                "trunk_deg", "shoulder_deg", "elbow_deg", "target"};

// Beyond these a cell is not a pen position (m) or a joint angle (deg) but a unit mistake (a
// file in mm) or garbage: refused with its place. Unbounded, one pen_x of 1e308 made the
// precision's 1 mm resampling of the drawn curve loop for ever, and a trial in mm took
// ~20 s to give a precision of 116 m.
constexpr double kMaxAbsPosition_m = 10.0;
constexpr double kMaxAbsAngle_deg = 360.0;

struct Bound {
  double limit;
  const char* what;  ///< "a position in m"
  const char* hint;  ///< appended to the message
};
constexpr Bound kPosition{kMaxAbsPosition_m, "a position in m", "; is the file in mm?"};
constexpr Bound kAngle{kMaxAbsAngle_deg, "a joint angle in deg", ""};

void check_bound(const util::CsvTable& table, size_t row, size_t column, double value,
                 const Bound& bound) {
  if (std::fabs(value) <= bound.limit) return;
  char limit[32];
  std::snprintf(limit, sizeof limit, "%g", bound.limit);
  throw util::CsvError(table.where(row, column) + ": column '" + table.header[column] + "': '" +
                       table.rows[row][column] + "' is not " + bound.what + " (beyond +-" + limit +
                       bound.hint + ")");
}
}  // namespace

Trial trial_from_table(const util::CsvTable& table, size_t min_samples) {
  size_t col[8];
  for (int i = 0; i < 8; ++i) col[i] = table.require(kColumns[i]);
  Trial trial;
  trial.source = table.source;
  const std::set<size_t> known(col, col + 8);
  std::vector<size_t> extra;
  for (size_t c = 0; c < table.header.size(); ++c)
    if (!known.count(c)) {
      extra.push_back(c);
      trial.extra_names.push_back(table.header[c]);
    }
  std::vector<double>* series[7] = {&trial.t_s,      &trial.x_m,       &trial.y_m,
                                    &trial.z_m,      &trial.trunk_deg, &trial.shoulder_deg,
                                    &trial.elbow_deg};
  const size_t n = table.rows.size();
  for (auto* s : series) s->reserve(n);
  trial.target.reserve(n);
  for (size_t r = 0; r < n; ++r) {
    for (int i = 0; i < 7; ++i) {
      const double v = table.number(r, col[i]);
      if (i >= 1 && i <= 3) check_bound(table, r, col[i], v, kPosition);
      if (i >= 4) check_bound(table, r, col[i], v, kAngle);
      series[i]->push_back(v);
    }
    const double target = table.number(r, col[7]);
    if (target != std::floor(target) || target < 0 || target > 9)
      throw util::CsvError(table.where(r, col[7]) + ": column 'target': '" + table.rows[r][col[7]] +
                           "' is not a target index 0..9");
    trial.target.push_back(static_cast<int>(target));
    if (r > 0 && !(trial.t_s[r] > trial.t_s[r - 1]))
      throw util::CsvError(table.where(r, col[0]) + ": column 't': time " + table.rows[r][col[0]] +
                           " does not increase (previous " + table.rows[r - 1][col[0]] + ")");
    std::vector<std::string> cells;
    cells.reserve(extra.size());
    for (size_t c : extra) cells.push_back(table.rows[r][c]);
    trial.extra_cells.push_back(std::move(cells));
  }
  if (n < min_samples) {
    const size_t line = n > 0 ? table.lines.back() : 1;
    throw util::CsvError(table.source + ":" + std::to_string(line) + ":1: only " +
                         std::to_string(n) + " samples; the 5 Hz zero-lag filter needs at least " +
                         std::to_string(min_samples));
  }
  return trial;
}

Trial load_trial(const std::string& path, size_t min_samples) {
  return trial_from_table(util::read_csv(path), min_samples);
}

void write_trial(const std::string& path, const Trial& trial) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot write file");
  std::fputs("t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target", f);
  for (const auto& name : trial.extra_names) std::fprintf(f, ",%s", name.c_str());
  std::fputc('\n', f);
  for (size_t i = 0; i < trial.size(); ++i) {
    std::fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d", trial.t_s[i], trial.x_m[i],
                 trial.y_m[i], trial.z_m[i], trial.trunk_deg[i], trial.shoulder_deg[i],
                 trial.elbow_deg[i], trial.target[i]);
    if (i < trial.extra_cells.size())
      for (const auto& cell : trial.extra_cells[i]) std::fprintf(f, ",%s", cell.c_str());
    std::fputc('\n', f);
  }
  const bool ok = std::fflush(f) == 0;
  std::fclose(f);
  if (!ok) throw std::runtime_error(path + ": write failed");
}

Path load_path(const std::string& file) {
  const auto table = util::read_csv(file);
  Path path;
  path.source = file;
  path.x_m = table.numbers(table.require("x"));
  path.y_m = table.numbers(table.require("y"));
  const size_t xc = table.require("x"), yc = table.require("y");
  for (size_t r = 0; r < path.size(); ++r) {
    check_bound(table, r, xc, path.x_m[r], kPosition);
    check_bound(table, r, yc, path.y_m[r], kPosition);
  }
  if (path.size() < 2)
    throw util::CsvError(file + ":" + std::to_string(table.lines.empty() ? 1 : table.lines.back()) +
                         ":1: a path needs at least 2 points, got " + std::to_string(path.size()));
  // All points in one place: no start direction, so no completion time, and a "precision" that is
  // the distance to a point (was accepted with exit 0; ceac-task refuses such a path at load).
  double length_m = 0;
  for (size_t i = 1; i < path.size(); ++i)
    length_m += std::hypot(path.x_m[i] - path.x_m[i - 1], path.y_m[i] - path.y_m[i - 1]);
  if (!(length_m > 0))
    throw util::CsvError(file + ":" + std::to_string(table.lines.back()) + ":1: all " +
                         std::to_string(path.size()) + " points of the path are the same point");
  return path;
}

}  // namespace ceac::analysis
