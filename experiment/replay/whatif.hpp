#pragma once
// `ceac whatif`: another control law on a recorded (exported) session (docs/simulation.md,
// "What-if on recordings").
//
// Open loop, every trial: the recorded trunk angle (the controller's input phi_deg where the
// session recorded it, i.e. prosthesis trials; otherwise the motion capture's trunk flexion
// relative to the trial's first frame) goes through control::TrunkController with the chosen law
// and parameters; the command is limited as the controller service limits it (E-TWO speed, soft
// ROM) and integrated from the recorded elbow's first angle: the elbow the law would have driven,
// beside the recorded one. The participant would of course have moved differently: this is what
// the law does with *this* trunk motion, not a prediction of the trial.
// The law runs in the controller service's loop (control::ControlLoop): where the export recorded
// per row whether the controller ran on a fresh input (controller_input_fresh), rows where it
// did not (a tracker dropout, a link cut, an invalid sample, an elbow fault) stop the what-if elbow
// and the next fresh row re-seeds the law, as the service does; without that column every row is
// fresh.
//
// Closed loop (--closed-loop): the trial's movement goal (its drawing path and speed, or the
// reaching layout) performed again by the digital twin with the prosthesis on the new law (the
// session's stature); its completion time, precision and joint use beside the recorded ones.
#include <string>
#include <vector>

#include "analysis/metrics.hpp"
#include "control/trunk_controller.hpp"

namespace ceac::whatif {

struct Options {
  control::Mode mode = control::Mode::kCeac;
  control::Parameters params;
  bool closed_loop = false;
  uint64_t seed = 1;    ///< closed loop: the twin's seed
  std::string out_dir;  ///< whatif.csv, trials/<id>.csv, figures/<id>.png
  bool figures = true;
  std::string source_dir;  ///< closed loop: where `experiment/layouts` is (reaching)
};

struct TrialResult {
  std::string trial_id, arm, task, size, speed;
  double duration_s = 0;
  std::string trunk_source;  ///< "phi_deg" (controller input) | "trunk_deg" (mocap, relative)
  double recorded_rom_elbow_deg = 0, recorded_total_elbow_deg = 0;
  double whatif_rom_elbow_deg = 0, whatif_total_elbow_deg = 0;
  double rms_difference_deg = 0;  ///< what-if elbow vs recorded elbow, over the trial
  double active_fraction = 0;     ///< share of samples with the law outside its deadzone
  /// "recorded": the export's controller_input_fresh said per row whether the controller's input
  /// was fresh, and rows where it was not are a dropout (command 0, the next fresh row re-seeds, as
  /// control::ControlLoop does in the service); "none": no such column (an export before it, or
  /// the mocap trunk as input): every row is taken as fresh.
  std::string dropout_model = "none";
  size_t dropout_rows = 0;  ///< rows modelled as a dropout (controller_input_fresh 0)
  double dropout_s = 0;     ///< their time (s)
  // Closed loop (NaN unless run).
  bool closed_completed = false;
  double recorded_completion_s = 0, closed_completion_s = 0;
  double recorded_precision_mm = 0, closed_precision_mm = 0;
  double closed_rom_trunk_deg = 0, closed_rom_elbow_deg = 0;
  std::string error;  ///< non-empty: the trial could not be re-run (named)
};

/// Runs the what-if over every trial of the exported session at `session_dir` and writes the
/// outputs to options.out_dir. Throws std::runtime_error / util::CsvError naming the file.
std::vector<TrialResult> run(const std::string& session_dir, const Options& options);

}  // namespace ceac::whatif
