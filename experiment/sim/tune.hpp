#pragma once
// `ceac tune` (the paper's future work): the CEAC law's zeta, f_c and lambda searched over the
// digital twin for the drawing and the reaching task; the trade-off between completion time,
// precision and trunk use as Pareto fronts, with the paper's gains marked (docs/simulation.md).
#include <string>
#include <vector>

#include "control/trunk_controller.hpp"
#include "sim/participant.hpp"

namespace ceac::sim {

struct TuneOptions {
  std::vector<double> zeta_deg{1.0, 2.0, 4.0};
  std::vector<double> cutoff_hz{0.05, 0.1, 0.2};
  std::vector<double> gain_per_s{1.5, 3.0, 6.0};
  std::vector<Eigen::Vector2d> drawing_path;  ///< the drawing trial's path
  double drawing_speed_m_s = SpeedTable{}.medium_m_s;
  std::vector<Eigen::Vector3d> reaching_targets;  ///< empty: no reaching
  int seeds = 2;  ///< simulated participants per candidate (seed 1..seeds), averaged
  double stature_m = 1.80;
  double max_duration_s = 90.0;  ///< a trial not done by then counts as this long
};

struct TuneCandidate {
  control::Parameters params;
  bool paper = false;  ///< the paper's gains (control::Parameters' defaults)
  double drawing_completion_s = 0, drawing_precision_mm = 0, drawing_trunk_rom_deg = 0;
  double reaching_completion_s = 0, reaching_trunk_rom_deg = 0;
  int incomplete = 0;  ///< trials that did not complete (their time counted as max_duration_s)
  bool pareto_drawing = false;   ///< no other candidate is at least as good in completion time,
                                 ///< precision and trunk ROM, and better in one
  bool pareto_reaching = false;  ///< the same over completion time and trunk ROM
};

/// Every grid point (the paper's gains added if not on the grid). Throws std::invalid_argument
/// for an invalid parameter.
std::vector<TuneCandidate> tune(const TuneOptions& options);

}  // namespace ceac::sim
