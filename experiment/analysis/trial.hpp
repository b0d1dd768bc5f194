#pragma once
// The trial format every analysis reads (docs/analysis.md): CSV with header
// t, pen_x, pen_y, pen_z, trunk_deg, shoulder_deg, elbow_deg, target; extra columns are kept
// (written back unchanged by write_trial) and otherwise ignored.
#include <string>
#include <vector>

#include "util/csv.hpp"

namespace ceac::analysis {

struct Trial {
  std::string source;                 ///< file name, for messages
  std::vector<double> t_s;            ///< time (s), strictly increasing
  std::vector<double> x_m, y_m, z_m;  ///< pen tip (m); z = distance from surface / depth axis
  std::vector<double> trunk_deg, shoulder_deg, elbow_deg;
  std::vector<int> target;  ///< cued target 1..9 (reaching), 0 before the first / drawing
  std::vector<std::string> extra_names;               ///< extra columns, in file order
  std::vector<std::vector<std::string>> extra_cells;  ///< per row, the extra cells

  size_t size() const { return t_s.size(); }
};

/// A drawing path: polyline in the surface plane, first point = start.
struct Path {
  std::string source;
  std::vector<double> x_m, y_m;
  size_t size() const { return x_m.size(); }
};

/// Parses a trial table. Throws util::CsvError naming file:line:column for a missing column, a
/// non-numeric cell, a target outside 0..9, a time that does not increase, or fewer than
/// `min_samples` rows.
Trial trial_from_table(const util::CsvTable& table, size_t min_samples);
Trial load_trial(const std::string& path, size_t min_samples);

/// Writes a trial in the same format (full double precision), extra columns unchanged.
void write_trial(const std::string& path, const Trial& trial);

/// Loads a path CSV `x,y` (m). Throws util::CsvError for malformed files or < 2 points.
Path load_path(const std::string& path);

}  // namespace ceac::analysis
