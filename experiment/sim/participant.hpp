#pragma once
// The simulated participant: a human-like user controller driving the body model of body.hpp.
//
// It follows a moving reference point along the task (a drawing polyline at an instructed speed,
// or reaching targets cued one after another), resolves the redundancy of its own joints with a
// weighted, damped pseudo-inverse plus posture preferences, sees the world with a sensorimotor
// delay (its own joints predicted from an efference copy, the prosthesis only as observed), adds
// signal-dependent motor noise and trunk sway.
//
// With the prosthesis the user cannot command the elbow. It plans the movement as if it could
// (by default with the arm it is used to; UserParams::prosthesis_plan_weights), turns the planned
// elbow speed into a trunk lean against its own belief of the controller's reference ("release"),
// holds the trunk inside the deadzone to stop the elbow
// ("catch"), and moves the shoulder and trunk rotation to keep the pen on the reference. What it
// knows is what a trained user knows: the law's shape (lean ahead of the reference -> extension
// at about lambda per degree beyond zeta; the reference follows the trunk with a lag tau, not
// below the start posture; CCC: the reference is the start posture), with per-participant belief
// errors, plus what it sees: the elbow moving and the pen error.
//
// Real-time use (the ceac-sim service): construct, start_trial(), then step(dt, elbow feedback,
// cue) at the service's rate; each step returns the tracker orientation, the trunk angle, and what
// the motion capture would report. No I/O, no DDS, no clock: the caller owns time.
#include <Eigen/Geometry>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "control/trunk_controller.hpp"
#include "sim/body.hpp"

namespace ceac::sim {

enum class Speed { kSlow, kMedium, kFast };
const char* to_string(Speed speed);
/// "SLOW" | "MEDIUM" | "FAST" (case-insensitive); nullopt otherwise.
std::optional<Speed> parse_speed(const std::string& text);

/// Instructed cruise speeds of the drawing task (m/s). Chosen so that the natural arm's
/// completion times match the paper's (large path MEDIUM ~21 s, FAST ~9.5 s).
struct SpeedTable {
  double slow_m_s = 0.040;
  double medium_m_s = 0.075;
  double fast_m_s = 0.170;
  double of(Speed s) const {
    return s == Speed::kSlow ? slow_m_s : s == Speed::kMedium ? medium_m_s : fast_m_s;
  }
};

enum class TaskKind { kDrawing, kReaching };

/// One trial as the participant is instructed. Task frame (m): x, y on the surface, z above it.
struct TrialSpec {
  TaskKind kind = TaskKind::kDrawing;
  std::vector<Eigen::Vector2d> path;     ///< drawing: polyline, path[0] = start
  std::vector<double> dwell_s;           ///< drawing: optional hold at each vertex (empty = none)
  double speed_m_s = 0.075;              ///< drawing: instructed cruise speed
  std::vector<Eigen::Vector3d> targets;  ///< reaching: centres (x, y, depth), cue order
  Eigen::Vector2d reaching_start{0.0, -0.20};  ///< reaching: where the pen rests at the start
};

/// Where the pen rests at the start posture, in the task frame (the participant places itself).
Eigen::Vector3d start_point(const TrialSpec& spec);

/// The VIVE tracker on the back for body joints q (rad): trunk orientation in OpenVR axes
/// (x right, +y up, -z forward), the quaternion a tracker row carries.
Eigen::Quaterniond tracker_orientation(const Body& body, const JointVector& q_rad);

/// The user's parameters. Defaults: a trained, able-bodied participant.
struct UserParams {
  double delay_s = 0.12;           ///< visuomotor delay of what the user perceives (s)
  double pen_gain_per_s = 6.0;     ///< pen position error -> pen velocity (1/s)
  double press_depth_m = 0.004;    ///< drawing: aims this far into the (compliant) surface
  double max_pen_speed_m_s = 0.6;  ///< cap on the desired pen speed (m/s)
  /// Pen errors along the surface smaller than this are not seen, so not corrected (visual
  /// resolution at the pen, m); above it only the excess is corrected. 0 = perfect vision.
  double pen_resolution_m = 0.0;
  double damping_m = 0.03;  ///< damped least squares: regularises near singularities
  JointVector weights = (JointVector() << 10, 20, 1, 1.5, 0.6).finished();  ///< effort per joint
  /// With the prosthesis: the effort weights of the motor plan (the internal arm with a free
  /// elbow whose elbow speed the user asks of the prosthesis), per joint; NaN = that joint's
  /// natural weight (`weights`), so the default plans with the natural arm. A property of the
  /// person's strategy for the prosthesis arm (a trained user plans that arm its own way), the
  /// same for every task and condition; the user's own joints still move with `weights`.
  JointVector prosthesis_plan_weights =
      JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The plan's weights: prosthesis_plan_weights where set, else the natural weights.
  JointVector plan_weights() const { return overridden(weights, prosthesis_plan_weights); }
  /// Natural arm: the effort weights with which the user resolves its fast feedback corrections
  /// (the pen error part of the desired pen velocity, pen_gain_per_s times the seen error), per
  /// joint; NaN = that joint's `weights`. The feedforward transport (the reference's velocity)
  /// keeps `weights`. In human reaching, fast corrections are carried more by the distal joints
  /// than the transport is: a lower elbow weight here gives small back-and-forth elbow motions
  /// within the range the transport sets (more travel, about the same range). The prosthesis arm
  /// does not use it: its elbow cannot take fast corrections, and its own joints' compensation
  /// keeps `weights` (docs/simulation.md).
  JointVector correction_weights = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Whether any correction weight is set (else the natural arm resolves one velocity, as before).
  bool has_correction_weights() const { return !correction_weights.array().isNaN().all(); }
  /// The correction weights: correction_weights where set, else the natural weights.
  JointVector resolved_correction_weights() const {
    return overridden(weights, correction_weights);
  }
  /// `base` with each joint that `overrides` sets (not NaN) replaced.
  static JointVector overridden(const JointVector& base, const JointVector& overrides) {
    return overrides.array().isNaN().select(base, overrides);
  }
  /// Natural arm: the elbow's self-motion, a smooth random elbow offset (sd, deg) moved in the
  /// arm's null space (the shoulder and trunk cancel it at the pen): motor-equivalent
  /// variability, joint motion the task does not constrain and the user does not correct. 0 = none
  /// (no random draws: the trials as before). Its correlation time: elbow_self_motion_corr_s.
  double elbow_self_motion_deg = 0.0;
  double elbow_self_motion_corr_s = 0.15;  ///< correlation time of each of its two stages (s)
  double posture_gain_per_s = 1.0;         ///< pull towards the preferred posture (null space, 1/s)
  JointVector posture_emphasis = (JointVector() << 1, 1, 0.1, 0.2, 0.1).finished();
  double limit_margin_deg = 15.0;  ///< joints cost more within this of a limit
  JointVector max_speed_deg_s = (JointVector() << 25, 60, 150, 150, 200).finished();
  double motor_noise_fraction = 0.12;    ///< signal-dependent noise: sd as a fraction of the speed
  double motor_noise_corr_s = 0.06;      ///< correlation time of the motor noise (s)
  double motor_noise_floor_deg_s = 0.2;  ///< additive motor noise sd (deg/s)
  double sway_sd_deg = 0.6;              ///< trunk sway sd (peaks about the deadzone, 2 deg)
  double sway_corr_s = 1.2;              ///< correlation time of the sway (s)
  double reach_lift_m = 0.03;            ///< reaching: pen lifted this much mid-transport (m)
  double reach_base_s = 0.45;            ///< reaching: transport time = base + distance / speed
  double reach_speed_m_s = 0.30;         ///< reaching: mean transport speed (m/s)
  double lateral_accel_m_s2 = 0.25;      ///< drawing: slows in curves, v <= sqrt(a R)
  double longitudinal_accel_m_s2 = 0.6;  ///< drawing: speed-up / slow-down (m/s^2)
  double lag_tolerance_m = 0.004;        ///< reference waits when the pen lags more than this ...
  double lag_stop_m = 0.015;             ///< ... and stops when it lags this much (m)
  // With the prosthesis (release-catch).
  double engage_deg_s = 2.0;             ///< elbow speed worth a release; slower is compensated
  double release_trunk_per_elbow = 0.5;  ///< CEAC: most trunk deg/s per elbow deg/s worth a release
  double min_release_pen_speed_m_s = 0.02;  ///< slower paths are drawn by compensation alone
  double catch_margin = 0.4;            ///< catch: keep |phi - phi_ref| below this fraction of zeta
  double trunk_gain_per_s = 4.0;        ///< trunk position loop (1/s)
  double max_elbow_request_deg_s = 40;  ///< the user never asks for more (E-TWO: ~50 deg/s)
  double intent_smoothing_s = 0.2;      ///< planned elbow speed is smoothed over this (s)
  double plan_pull_per_s = 1.0;         ///< elbow off the motor plan -> wanted elbow speed (1/s)
  double plan_tolerance_deg =
      10.0;  ///< elbow off the plan by more than this, pen lagging: bring it back
  double elbow_feedback_per_s = 1.5;  ///< seeing the elbow too slow / fast corrects the lean
  double elbow_compensation = 0.8;    ///< share of the seen elbow motion the shoulder offsets
  double elbow_extrapolation = 0.0;   ///< share of the delay the seen elbow is extrapolated
  double slow_trunk_fraction = 0.8;   ///< compensating trunk speed, share of 2 pi f_c zeta
  double belief_error_sd = 0.08;      ///< relative error of the user's zeta, lambda, tau
  /// The elbow excursion worth a release (deg): a movement whose plan moves the elbow less than
  /// this is left to the shoulder and trunk (compensation), however fast. The excursion is the
  /// motor plan's, looked ahead from its current state along the reference as the user knows it
  /// (drawing: the path ahead at the instructed speed; reaching: the cued target's transport)
  /// until the plan's elbow speed in the release's direction falls below the release's end
  /// threshold (half the engage speed; a reversal included) or release_lookahead_s has passed.
  /// Decided once per movement; the "always" recovery (plan_tolerance_deg) is not gated. 0 = no
  /// such rule (no look-ahead: the trials as before it).
  double release_min_excursion_deg = 0.0;
  double release_lookahead_s = 2.0;  ///< how far ahead the user judges a movement (s)
};

/// Posture the participant starts from (deg); shoulder flexion is then solved for the table.
struct StartPosture {
  double trunk_flexion_deg = 10.0;  ///< slightly forward (paper: ~14 deg from vertical)
  double trunk_rotation_deg = 0.0;
  double shoulder_flexion_deg = 20.0;  ///< initial guess; solved
  double shoulder_abduction_deg = 0.0;
  double natural_elbow_deg = 85.0;
};

struct ParticipantConfig {
  double stature_m = 1.80;
  ArmCondition arm = ArmCondition::kNatural;
  control::Mode law = control::Mode::kCeac;  ///< what the user believes drives the elbow
  control::Parameters law_params;            ///< the law's nominal parameters (belief centre)
  ArmGeometry geometry;
  JointLimits limits;
  StartPosture start;
  UserParams user;
  uint64_t seed = 1;
  /// The code before issue 20's speed work (Body::jacobian_reference, the linear scan of the path
  /// in run_trial): the same bits, slower. For bench_sim's baseline and the identity test only.
  bool reference_code = false;
};

/// The prosthesis as the participant perceives it (also the feedback in real-time mode).
struct ElbowFeedback {
  double flexion_deg = 0.0;               ///< E-TWO flexion
  double extension_velocity_deg_s = 0.0;  ///< + = extension
  bool valid = false;
};

/// The task cue (reaching): which target is lit. Offline, run_trial() owns the dwell logic; over
/// DDS the task server publishes it.
struct TaskCue {
  int active_target = 0;  ///< 1-based index into TrialSpec::targets, 0 = none yet
  bool finished = false;
};

struct StepOutput {
  double t_s = 0.0;
  double trunk_flexion_deg = 0.0;        ///< true trunk flexion from vertical (incl. sway)
  Eigen::Quaterniond tracker_to_world;   ///< VIVE tracker on the back, OpenVR axes (+y up, -z fwd)
  Eigen::Vector3d pen_m{0, 0, 0};        ///< motion capture: pen tip, task frame (noise; z >= 0)
  double trunk_deg = 0.0;                ///< motion capture: trunk flexion (noise)
  double shoulder_deg = 0.0;             ///< motion capture: shoulder flexion (noise)
  double elbow_deg = 0.0;                ///< motion capture: elbow (natural or E-TWO) flexion
  JointVector q_deg;                     ///< true joint angles (deg)
  Eigen::Vector3d pen_true_m{0, 0, 0};   ///< true pen tip, task frame (may be < 0: pressing)
  Eigen::Vector3d reference_m{0, 0, 0};  ///< the user's moving reference point
  double user_elbow_request_deg_s = 0;   ///< prosthesis: the extension speed the user wants
  bool reference_done = false;           ///< drawing: the reference reached the end of the path
};

class SimulatedParticipant {
 public:
  /// Throws std::invalid_argument (stature, law parameters, no start posture reachable).
  explicit SimulatedParticipant(ParticipantConfig config);

  /// Places the participant for the trial and puts it in the start posture.
  void start_trial(const TrialSpec& spec);
  /// E-TWO flexion at the start posture (the natural elbow block minus the 35 deg mount).
  double prosthesis_start_flexion_deg() const;
  /// One step of dt_s. `elbow` is ignored with the natural arm.
  StepOutput step(double dt_s, const ElbowFeedback& elbow, const TaskCue& cue = {});

  const Body& body() const { return body_; }
  const ParticipantConfig& config() const { return config_; }
  /// Task frame origin in W (m).
  const Eigen::Vector3d& task_origin() const { return task_origin_; }
  double time_s() const { return t_s_; }
  /// The start posture of the current trial (rad; the prosthesis elbow at its start flexion).
  const JointVector& start_posture() const { return q_pref_; }
  /// The user's belief of the law (trained-user knowledge, with its per-participant error).
  const control::Parameters& belief() const { return belief_; }

 private:
  struct Sample {
    double t_s;
    JointVector q;           // body joints incl. sway (rad)
    JointVector efference;   // integral of commanded user-joint velocities (rad)
    double elbow_ext_rad_s;  // prosthesis: observed extension velocity
  };
  struct Reference {
    Eigen::Vector3d p{0, 0, 0};
    Eigen::Vector3d v{0, 0, 0};
    bool done = false;
  };

  Reference reference(double dt_s, const Eigen::Vector3d& pen_est, const TaskCue& cue);
  /// Drawing: the reference's speed limit at arc length s (curves, ends, holds; m/s).
  double drawing_speed_limit(double s) const;
  /// Drawing: the point of the path at arc length s and the path's unit tangent there.
  Eigen::Vector3d route_point(double s, Eigen::Vector3d* tangent) const;
  /// Reaching: the transport's reference point and velocity at progress tau (rate 1/s).
  void reach_point(double tau, double rate, Eigen::Vector3d* p, Eigen::Vector3d* v) const;
  /// The motor plan's joint velocities at plan posture plan_q for a reference velocity and aim
  /// (clamped to the plan's speed limits), and one step of it within the plan's ranges.
  JointVector plan_velocity(const JointVector& plan_q, const Eigen::Vector3d& v_ref,
                            const Eigen::Vector3d& aim) const;
  void advance_plan(JointVector* plan_q, const JointVector& plan_qdot, double dt_s) const;
  /// The plan's elbow excursion (deg) over the movement ahead in `direction` (+1 extension, -1
  /// flexion), looked ahead from the current plan and reference (UserParams::
  /// release_min_excursion_deg); stops once it reaches cap_deg.
  double planned_excursion_deg(int direction, double end_deg_s, double cap_deg) const;
  /// v_des: the desired pen velocity; v_correction: its feedback part (inside v_des).
  JointVector natural_command(const JointVector& q_est, const Eigen::Vector3d& v_des,
                              const Eigen::Vector3d& v_correction);
  JointVector prosthesis_command(double dt_s, const JointVector& q_est, double elbow_ext_est,
                                 const Eigen::Vector3d& v_des, const Eigen::Vector3d& v_intended,
                                 const Eigen::Vector3d& aim, double phi_est);
  JointVector limit_weights(const JointVector& q, bool prosthesis_elbow) const;
  double gauss() { return normal_(rng_); }
  Eigen::Matrix<double, 3, kJointCount> jacobian(const JointVector& q) const {
    return config_.reference_code ? body_.jacobian_reference(q) : body_.jacobian(q);
  }

  ParticipantConfig config_;
  Body body_;
  control::Parameters belief_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  TrialSpec spec_;
  Eigen::Vector3d task_origin_{0, 0, 0};
  JointVector q_;  // user joints (no sway), rad; [kElbow] natural only
  JointVector q_pref_;
  JointVector plan_q_;  // prosthesis: the motor plan, an internal arm with a free elbow (rad)
  JointVector efference_ = JointVector::Zero();
  JointVector motor_noise_ = JointVector::Zero();
  double sway_rad_ = 0.0;
  double self_motion_drive_ = 0.0;       // the self-motion's first stage (unit variance)
  double self_motion_rad_ = 0.0;         // its elbow offset (rad)
  double self_motion_rate_rad_s_ = 0.0;  // its rate this step (rad/s), moved in the null space
  double t_s_ = 0.0;
  double elbow_flexion_rad_ = 0.0;  // prosthesis: latest feedback
  double elbow_ext_rad_s_ = 0.0;
  std::deque<Sample> history_;

  // Drawing reference along the path.
  std::vector<Eigen::Vector3d> route_;
  std::vector<double> route_s_;  // arc length at each vertex
  std::vector<double> route_v_;  // speed limit at each vertex
  double s_ref_ = 0.0;
  size_t next_dwell_ = 0;
  double dwell_left_s_ = -1.0;
  // Reaching reference: minimum-jerk transports.
  Eigen::Vector3d ref_p_{0, 0, 0};  // last reference point
  int reach_target_ = 0;
  Eigen::Vector3d reach_from_{0, 0, 0};
  double reach_tau_ = 0.0;  // progress 0..1
  double reach_duration_s_ = 1.0;

  // Release-catch state.
  double phi_ref_belief_ = 0.0;
  double phi_ref0_belief_ = 0.0;
  double intent_deg_s_ = 0.0;
  bool engaged_ = false;
  int declined_direction_ = 0;  // a movement judged too short for a release: its direction
  double lean_correction_deg_ = 0.0;
  double last_request_deg_s_ = 0.0;
  double pen_lag_m_ = 0.0;      // how far the perceived pen is behind the reference point (m)
  bool path_finished_ = false;  // drawing: the reference and the pen are at the end of the path
};

}  // namespace ceac::sim
