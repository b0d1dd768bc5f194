#pragma once
// The validation of the digital twin against the paper's Results (issue 20): every number the
// paper reports for the drawing and reaching tasks, beside the simulated study's mean +- SD
// over participants (each participant's mean over its repetitions, as the paper averages).
#include <string>
#include <vector>

namespace ceac::sim {

/// One of the paper's published numbers.
struct PaperNumber {
  std::string task, condition, metric;  ///< e.g. drawing / "large MEDIUM" / completion_time_s
  std::string arm;                      ///< "prosthesis" | "natural"
  double mean, sd;
  bool fitted;  ///< the simulated user's parameters were chosen on it (docs/simulation.md)
};
/// The Results numbers listed in issue 20 (36 numbers, 18 prosthesis-natural pairs).
const std::vector<PaperNumber>& paper_numbers();

struct ValidationRow {
  PaperNumber paper;
  double sim_mean = 0, sim_sd = 0;
  int n = 0;            ///< participants with a value
  bool inside = false;  ///< |sim_mean - paper mean| <= paper SD
  /// For the prosthesis row of a pair: the sign of (prosthesis - natural) agrees with the paper.
  int direction_ok = -1;  ///< -1 = not applicable (natural rows, or no simulated value)
};

/// The table's counts. Only numbers with a simulated value (n > 0) count: a study without
/// reaching rounds has none for the reaching rows, which are "n/a", not misses.
struct ValidationCounts {
  int with_data = 0;      ///< numbers with a simulated value
  int inside = 0;         ///< ... inside the paper's mean ± 1 SD
  int fitted = 0;         ///< fitted numbers with a value
  int fitted_inside = 0;  ///< ... inside
  int held_out = 0;       ///< held-out numbers with a value
  int held_out_inside = 0;
  int directions = 0;     ///< prosthesis-natural differences with both values
  int directions_ok = 0;  ///< ... in the paper's direction
};
ValidationCounts count_validation(const std::vector<ValidationRow>& rows);

/// Reads the exported sessions (report::read_session + the analysis, as `ceac report` does),
/// averages per participant and condition, and compares. Throws on unreadable sessions.
std::vector<ValidationRow> validate(const std::vector<std::string>& session_dirs);

/// Writes the table as CSV and as Markdown (the docs' table). Throws std::runtime_error.
void write_validation(const std::string& csv_file, const std::string& md_file,
                      const std::vector<ValidationRow>& rows);

}  // namespace ceac::sim
