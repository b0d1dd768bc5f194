#pragma once
// The simulated participant in real time (the ceac-sim service), still without DDS or a clock.
//
// LiveParticipant wraps the same SimulatedParticipant the offline mode runs, and adds what a
// participant does between trials: it rests in its start posture, places itself at the start of a
// loaded trial, performs it when the task server starts it, and returns to rest (a minimum-jerk
// move of its joints) when the trial ends. TaskFollower turns the task server's commands and
// states into those actions (it is the part of run_trial's task logic the task server now owns).
//
// The prosthesis elbow is the real controller's simulated E-TWO, which keeps its angle between
// trials. The model's elbow angle is the E-TWO flexion at the start posture (natural elbow block
// 90 deg - 35 deg mount = 55 deg) plus the E-TWO's motion since the trial was loaded: the forearm
// mount is "re-strapped" at each load, so whatever angle the E-TWO ended the previous trial at,
// the participant starts each trial in the posture of docs/simulation.md.
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "contracts/contracts.hpp"
#include "sim/participant.hpp"
#include "tasks/phase.hpp"

namespace ceac::sim {

enum class LivePhase {
  kRest,        ///< in the start posture, no trial loaded
  kReady,       ///< a trial is loaded: placed at its start, waiting for the start
  kPerforming,  ///< performing the trial (the model is stepped)
  kReturning,   ///< the trial ended: moving back to the rest posture
};
const char* to_string(LivePhase phase);

struct LiveOptions {
  double return_s = 1.5;                 ///< duration of the return to rest after a trial (s)
  double tracker_height_fraction = 0.6;  ///< tracker on the back: this share of the trunk up
  double tracker_back_m = 0.10;          ///< ... and this far behind the trunk axis (m)
  double mocap_pen_sd_m = 0.0003;        ///< mocap pen noise outside a trial (as during one)
  double mocap_angle_sd_deg = 0.3;       ///< mocap joint-angle noise outside a trial (deg)
};

/// One step of the live participant: what the tracker and the motion capture see.
struct LiveOutput {
  LivePhase phase = LivePhase::kRest;
  double t_s = 0.0;                             ///< the live participant's own time (s)
  Eigen::Quaterniond tracker_to_world;          ///< VIVE tracker, OpenVR axes (+y up, -z forward)
  Eigen::Vector3d tracker_position_m{0, 0, 0};  ///< VIVE tracker position, OpenVR axes (m)
  Eigen::Vector3d pen_m{0, 0, 0};           ///< motion capture: pen tip, task frame (noise; z >= 0)
  double trunk_deg = 0.0;                   ///< motion capture: trunk flexion (noise)
  double shoulder_deg = 0.0;                ///< motion capture: shoulder flexion (noise)
  double elbow_deg = 0.0;                   ///< motion capture: elbow flexion (model convention)
  JointVector q_deg = JointVector::Zero();  ///< true joint angles (deg)
  bool reference_done = false;              ///< drawing: the user's reference finished the path
};

class LiveParticipant {
 public:
  /// Throws std::invalid_argument as SimulatedParticipant does.
  explicit LiveParticipant(const ParticipantConfig& config, LiveOptions options = {});

  /// A trial is loaded. Applied at once at rest or when ready (the participant places itself at
  /// its start), otherwise once the return to rest is over.
  void load(const TrialSpec& spec);
  /// The task server started the loaded trial: perform it (as soon as it is placed).
  void start();
  /// The trial ended (finished or aborted): return to rest. Drops a load not applied yet.
  void end();
  /// The task server's cue (reaching: 1-based index into the trial's targets).
  void set_cue(const TaskCue& cue) { cue_ = cue; }

  /// One step of dt_s. `elbow` is the E-TWO as measured (ignored with the natural arm).
  LiveOutput step(double dt_s, const ElbowFeedback& elbow);

  LivePhase phase() const { return phase_; }
  bool load_pending() const { return queued_.has_value(); }
  /// E-TWO flexion minus the model's elbow angle (deg), fixed at each load.
  double elbow_offset_deg() const { return elbow_offset_deg_; }
  const SimulatedParticipant& participant() const { return participant_; }

 private:
  void apply_load();
  LiveOutput static_output();

  LiveOptions options_;
  SimulatedParticipant participant_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  LivePhase phase_ = LivePhase::kRest;
  std::optional<TrialSpec> queued_;
  bool start_queued_ = false;
  TaskCue cue_;
  JointVector q_ = JointVector::Zero();  // body joints shown outside a trial (rad)
  JointVector q_from_ = JointVector::Zero();
  double return_elapsed_s_ = 0.0;
  double t_s_ = 0.0;
  ElbowFeedback raw_elbow_;
  double elbow_offset_deg_ = 0.0;
  bool offset_known_ = false;
  bool reference_done_ = false;
};

// ----- Following the task server ---------------------------------------------------------------

/// A TaskCommand with action TaskAction::kLoad.
struct TaskLoad {
  std::string trial_id;
  std::string task;   ///< "drawing" | "reaching"
  std::string path;   ///< path / layout name or file, as the task server resolves it
  std::string speed;  ///< "SLOW" | "MEDIUM" | "FAST" (drawing)
};

/// A TaskState, the fields the participant uses.
struct TaskStateView {
  std::string trial_id;
  tasks::Phase phase = tasks::Phase::kIdle;
  int active_target = 0;  ///< reaching: the cued target's id (as in the layout), 0 = none
  contracts::TaskEvent event = contracts::TaskEvent::kNone;
};

/// A trial as the participant understands it: the spec, and the layout's target ids in cue order.
struct LoadedTrial {
  TrialSpec spec;
  std::vector<int> target_ids;
};
/// Reads the trial's path / layout file. Throws std::exception (its message is reported).
using TrialLoader = std::function<LoadedTrial(const TaskLoad&)>;

/// A drawing trial at the instructed speed (SpeedTable, as offline).
TrialSpec drawing_trial(std::vector<Eigen::Vector2d> path, Speed speed,
                        const SpeedTable& table = {});

struct FollowerCounters {
  uint64_t commands = 0;       ///< load commands seen
  uint64_t states = 0;         ///< task states seen
  uint64_t trials_loaded = 0;  ///< trials the participant placed itself for
  uint64_t trials_started = 0;
  uint64_t trials_ended = 0;
  uint64_t load_errors = 0;  ///< the trial's file could not be read: not performed
};

class TaskFollower {
 public:
  TaskFollower(LiveParticipant& live, TrialLoader loader);

  void on_command(const TaskLoad& load);
  void on_state(const TaskStateView& state);

  const std::string& current_trial() const { return current_; }
  const FollowerCounters& counters() const { return counters_; }
  /// The last load error (empty if none).
  const std::string& last_error() const { return last_error_; }

 private:
  bool ensure_loaded(const std::string& trial_id);

  LiveParticipant& live_;
  TrialLoader loader_;
  std::map<std::string, TaskLoad> commands_;  // latest load command per trial id (bounded)
  std::vector<std::string> command_order_;
  std::string current_;      // trial the participant is placed for / performing
  bool current_ok_ = false;  // its file was read
  bool started_ = false, ended_ = false;
  std::vector<int> target_ids_;
  std::optional<TaskStateView> awaiting_;  // a state for a trial whose load command is missing
  FollowerCounters counters_;
  std::string last_error_;
};

}  // namespace ceac::sim
