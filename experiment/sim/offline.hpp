#pragma once
// Offline, in-process simulation: the participant, the REAL control core (control::TrunkController)
// fed through the real trunk-angle estimator from the tracker orientation, and the elbow behind
// hw::ElbowInterface (the simulated E-TWO by default), all stepped on simulated time. Same seed,
// same result. Outputs trials in the analysis trial format.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "elbow/elbow_interface.hpp"
#include "elbow/sim_elbow.hpp"
#include "sim/participant.hpp"
#include "tasks/drawing.hpp"
#include "tasks/reaching.hpp"

namespace ceac::sim {

/// The three arm conditions of the paper's line demonstration.
struct ArmSetup {
  ArmCondition arm = ArmCondition::kNatural;
  control::Mode law = control::Mode::kCeac;  ///< prosthesis only
};
/// "natural" | "ccc" | "ceac"; nullopt otherwise.
std::optional<ArmSetup> parse_arm(const std::string& text);
std::string to_string(const ArmSetup& arm);

/// Makes the elbow backend for one trial: start flexion, simulated clock (ns), noise seed.
using ElbowFactory = std::function<std::unique_ptr<hw::ElbowInterface>(
    double initial_flexion_deg, std::function<int64_t()> clock_ns, unsigned seed)>;
/// The simulated E-TWO (hw::SimElbow) on the given clock.
ElbowFactory sim_elbow_factory(hw::EtwoModelParams model = {});

struct OfflineOptions {
  /// Simulation step (s). 1/180 s puts the 90 Hz tracker and the 60 Hz motion capture on the
  /// step grid exactly (every 2nd / 3rd step); other rates fire on the first step at or after
  /// each of their instants, so their mean rate is still exact (jitter below one step).
  double dt_s = 1.0 / 180.0;
  double tracker_rate_hz = 90.0;    ///< VIVE tracker samples -> controller updates (Hz)
  double tracker_noise_deg = 0.05;  ///< tracker orientation noise (deg, about the flexion axis)
  double max_duration_s = 120.0;    ///< a trial not finished by then is cut (completed = false)
  hw::ElbowLimits limits;           ///< velocity and soft ROM limits applied before each write
  /// Motion-capture frames (Hz), as the mocap sends: the pen to the task logic, and one trial
  /// row per frame (plus the last step), as `ceac export` writes a recorded trial.
  double mocap_rate_hz = 60.0;
  double reach_first_cue_s = 0.5;  ///< reaching: first target lit after this (s)
  double pen_down_m = 0.002;       ///< drawing: pen down within 2 mm of the surface
  /// The task server's own logic decides start, end and targets (experiment/tasks): the drawing
  /// trial's start / end detection and the reaching round (1 cm sphere, 2 s dwell).
  tasks::DrawingDetectorConfig drawing;
  tasks::ReachingConfig reaching;
};

/// One row of a trial: the analysis trial format plus the controller's signals.
struct TrialRow {
  double t_s;
  Eigen::Vector3d pen_m;  ///< task frame
  double trunk_deg, shoulder_deg, elbow_deg;
  int target;          ///< reaching: cued target 1..9, 0 before; drawing: 0
  double phi_deg;      ///< controller input (tracker flexion relative to calibration)
  double phi_ref_deg;  ///< controller reference (relative to calibration)
  double omega_deg_s;  ///< command written to the elbow (+ = extension, limited)
  bool elbow_active;   ///< outside the deadzone and commanding
  Eigen::Vector3d reference_m;
  double request_deg_s;  ///< the user's wanted elbow extension speed (prosthesis)
};

struct TrialResult {
  std::vector<TrialRow> rows;
  bool completed = false;
  double duration_s = 0.0;         ///< simulated time
  double completion_time_s = 0.0;  ///< as the task server reports it (the paper's definition):
                                   ///< drawing: first displacement beyond the start line to the
                                   ///< final return and immobility at it; reaching: first cue
                                   ///< to the stable contact with the last target
  double precision_mm = 0.0;       ///< drawing: the analysis' precision of this trial (filtered,
                                   ///< pen-down stretches per arc length; = `ceac analyze`)
  double max_error_mm = 0.0;       ///< drawing: worst raw pen-down sample's distance to the path
  double pen_down_fraction = 0.0;  ///< drawing: share of samples with the pen down
  int targets_acquired = 0;        ///< reaching
  double elbow_active_fraction = 0.0;
  double elbow_excursion_deg = 0.0;  ///< total |delta elbow| (true angle)
};

/// Runs one trial from the start posture. Throws std::runtime_error if the elbow cannot start.
TrialResult run_trial(SimulatedParticipant& participant, const TrialSpec& spec,
                      const OfflineOptions& options = {}, const ElbowFactory& elbow = {});

/// Writes the trial CSV: t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target, then
/// phi_deg,phi_ref_deg,omega_deg_s,elbow_active,ref_x,ref_y,ref_z. Throws std::runtime_error.
void write_trial_csv(const std::string& file, const TrialResult& trial);

// ----- The paper's demonstrations and blocks ---------------------------------------------------

/// A straight forward-and-back line from A (origin) `length_m` away from the participant and back,
/// with a hold of `hold_s` at the far end.
TrialSpec line_trial(double length_m, double speed_m_s, double hold_s = 1.0);

/// The paper's nine reaching targets (task frame, cue order; depth = height above the screen).
std::vector<Eigen::Vector3d> default_reaching_targets();
TrialSpec reaching_trial(std::vector<Eigen::Vector3d> targets = default_reaching_targets());

/// Built-in stand-in drawing paths (until the task geometry files are passed in): a closed square.
std::vector<Eigen::Vector2d> square_path(double side_m, double step_m = 0.002);

/// Metrics of the line demonstration for one arm condition.
struct LineMetrics {
  std::string arm;
  double trunk_min_rel_start_deg = 0;   ///< min over the trial of trunk - start (deg; < 0 = back)
  double trunk_at_b_rel_start_deg = 0;  ///< trunk - start during the hold at B (mean)
  double overshoot_at_b_m = 0;          ///< max forward excursion beyond B (m)
  double reach_m = 0;                   ///< farthest forward excursion on the extended line (m)
  bool reached_b_prime = false;         ///< extended target B' held within 1 cm
  double b_prime_m = 0;                 ///< distance of B' from A
  double elbow_active_fraction = 0;
  double max_pen_lift_mm = 0;  ///< highest pen-tip lift off the surface on the 20 cm line
  TrialResult line, extended;
};

LineMetrics line_demo(const ParticipantConfig& config, const ArmSetup& arm, double speed_m_s = 0.08,
                      double length_m = 0.20, double b_prime_m = 0.30,
                      const OfflineOptions& options = {});

}  // namespace ceac::sim
