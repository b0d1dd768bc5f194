#include "sim/live.hpp"

#include <algorithm>
#include <cmath>

namespace ceac::sim {

const char* to_string(LivePhase phase) {
  switch (phase) {
    case LivePhase::kRest:
      return "rest";
    case LivePhase::kReady:
      return "ready";
    case LivePhase::kPerforming:
      return "performing";
    case LivePhase::kReturning:
      return "returning";
  }
  return "?";
}

namespace {
// World (X right, Y forward, Z up) -> OpenVR (x right, y up, z backward).
Eigen::Vector3d world_to_vr(const Eigen::Vector3d& w) { return {w.x(), w.z(), -w.y()}; }

// The participant rests with the pen on this point before its first trial (any point will do:
// the task server ignores the pen until a trial is loaded).
TrialSpec rest_spec() {
  TrialSpec spec;
  spec.kind = TaskKind::kDrawing;
  spec.path = {{0.0, -0.15}, {0.0, -0.10}};
  return spec;
}

double min_jerk(double tau) { return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau); }
}  // namespace

LiveParticipant::LiveParticipant(const ParticipantConfig& config, LiveOptions options)
    : options_(options),
      participant_(config),
      rng_(config.seed ^ 0x5bd1e995a1b2c3d4ull) {  // own stream: the model's stays as offline
  participant_.start_trial(rest_spec());
  q_ = participant_.start_posture();
}

void LiveParticipant::load(const TrialSpec& spec) {
  queued_ = spec;
  start_queued_ = false;
  if (phase_ == LivePhase::kRest || phase_ == LivePhase::kReady) apply_load();
}

void LiveParticipant::start() {
  if (phase_ == LivePhase::kReady)
    phase_ = LivePhase::kPerforming;
  else if (queued_)
    start_queued_ = true;
}

void LiveParticipant::end() {
  queued_.reset();
  start_queued_ = false;
  if (phase_ == LivePhase::kPerforming || phase_ == LivePhase::kReady) {
    phase_ = LivePhase::kReturning;
    q_from_ = q_;
    return_elapsed_s_ = 0.0;
  }
}

void LiveParticipant::apply_load() {
  participant_.start_trial(*queued_);
  queued_.reset();
  cue_ = {};
  reference_done_ = false;
  q_ = participant_.start_posture();
  if (participant_.config().arm == ArmCondition::kProsthesis) {
    offset_known_ = raw_elbow_.valid;
    elbow_offset_deg_ = raw_elbow_.valid
                            ? raw_elbow_.flexion_deg - participant_.prosthesis_start_flexion_deg()
                            : 0.0;
  }
  phase_ = LivePhase::kReady;
  if (start_queued_) {
    start_queued_ = false;
    phase_ = LivePhase::kPerforming;
  }
}

LiveOutput LiveParticipant::static_output() {
  const Body& body = participant_.body();
  LiveOutput out;
  out.phase = phase_;
  out.t_s = t_s_;
  out.q_deg = q_ * (180.0 / 3.14159265358979323846);
  out.tracker_to_world = tracker_orientation(body, q_);
  const double sd = options_.mocap_pen_sd_m, ad = options_.mocap_angle_sd_deg;
  out.pen_m = body.pen(q_) - participant_.task_origin() +
              Eigen::Vector3d(normal_(rng_), normal_(rng_), normal_(rng_)) * sd;
  out.pen_m.z() = std::max(out.pen_m.z(), 0.0);
  out.trunk_deg = out.q_deg[kTrunkFlexion] + ad * normal_(rng_);
  out.shoulder_deg = out.q_deg[kShoulderFlexion] + ad * normal_(rng_);
  out.elbow_deg = out.q_deg[kElbow] + ad * normal_(rng_);
  out.reference_done = reference_done_;
  return out;
}

LiveOutput LiveParticipant::step(double dt_s, const ElbowFeedback& elbow) {
  const bool prosthesis = participant_.config().arm == ArmCondition::kProsthesis;
  if (elbow.valid) {
    raw_elbow_ = elbow;
    if (prosthesis && !offset_known_) {
      // The controller came up after the load: the mount is strapped on its first reading.
      offset_known_ = true;
      elbow_offset_deg_ = elbow.flexion_deg - participant_.prosthesis_start_flexion_deg();
    }
  }
  ElbowFeedback model_elbow = elbow;
  model_elbow.flexion_deg = elbow.flexion_deg - elbow_offset_deg_;
  if (queued_ && phase_ == LivePhase::kRest) apply_load();
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) dt_s = 1e-3;
  t_s_ += dt_s;

  if (phase_ == LivePhase::kPerforming) {
    const StepOutput s = participant_.step(dt_s, model_elbow, cue_);
    q_ = s.q_deg * (3.14159265358979323846 / 180.0);
    reference_done_ = s.reference_done;
    LiveOutput out;
    out.phase = phase_;
    out.t_s = t_s_;
    out.tracker_to_world = s.tracker_to_world;
    out.pen_m = s.pen_m;
    out.trunk_deg = s.trunk_deg;
    out.shoulder_deg = s.shoulder_deg;
    out.elbow_deg = s.elbow_deg;
    out.q_deg = s.q_deg;
    out.reference_done = s.reference_done;
    const Body& body = participant_.body();
    const Eigen::Vector3d hip(0, 0, body.segments().hip_height_m);
    out.tracker_position_m = world_to_vr(
        hip + body.trunk_rotation(q_) *
                  Eigen::Vector3d(0, -options_.tracker_back_m,
                                  options_.tracker_height_fraction * body.segments().trunk_m));
    return out;
  }
  if (phase_ == LivePhase::kReturning) {
    return_elapsed_s_ += dt_s;
    const double tau = std::clamp(return_elapsed_s_ / std::max(options_.return_s, 1e-3), 0.0, 1.0);
    q_ = q_from_ + min_jerk(tau) * (participant_.start_posture() - q_from_);
    if (tau >= 1.0) phase_ = LivePhase::kRest;
  }
  // Outside a trial the prosthesis elbow is wherever the controller has it.
  if (prosthesis && raw_elbow_.valid)
    q_[kElbow] = (raw_elbow_.flexion_deg - elbow_offset_deg_) * (3.14159265358979323846 / 180.0);
  LiveOutput out = static_output();
  const Body& body = participant_.body();
  const Eigen::Vector3d hip(0, 0, body.segments().hip_height_m);
  out.tracker_position_m =
      world_to_vr(hip + body.trunk_rotation(q_) * Eigen::Vector3d(0, -options_.tracker_back_m,
                                                                  options_.tracker_height_fraction *
                                                                      body.segments().trunk_m));
  return out;
}

// ----- TaskFollower -----------------------------------------------------------------------------

TrialSpec drawing_trial(std::vector<Eigen::Vector2d> path, Speed speed, const SpeedTable& table) {
  TrialSpec spec;
  spec.kind = TaskKind::kDrawing;
  spec.path = std::move(path);
  spec.speed_m_s = table.of(speed);
  return spec;
}

TaskFollower::TaskFollower(LiveParticipant& live, TrialLoader loader)
    : live_(live), loader_(std::move(loader)) {}

void TaskFollower::on_command(const TaskLoad& load) {
  ++counters_.commands;
  constexpr size_t kKeep = 32;  // a runner never has more than one trial in flight
  if (!commands_.count(load.trial_id)) command_order_.push_back(load.trial_id);
  commands_[load.trial_id] = load;
  if (command_order_.size() > kKeep) {
    commands_.erase(command_order_.front());
    command_order_.erase(command_order_.begin());
  }
  // The state naming this trial arrived before its command (two topics, no order between them).
  if (awaiting_ && awaiting_->trial_id == load.trial_id) {
    const TaskStateView state = *awaiting_;
    awaiting_.reset();
    on_state(state);
  }
}

bool TaskFollower::ensure_loaded(const std::string& trial_id) {
  auto it = commands_.find(trial_id);
  if (it == commands_.end()) return false;
  current_ = trial_id;
  started_ = ended_ = false;
  target_ids_.clear();
  try {
    LoadedTrial trial = loader_(it->second);
    target_ids_ = trial.target_ids;
    live_.load(trial.spec);
    current_ok_ = true;
    ++counters_.trials_loaded;
  } catch (const std::exception& e) {
    current_ok_ = false;
    last_error_ = trial_id + ": " + e.what();
    ++counters_.load_errors;
  }
  return true;
}

void TaskFollower::on_state(const TaskStateView& s) {
  ++counters_.states;
  if (s.trial_id.empty()) return;
  const bool live_phase = s.phase == tasks::Phase::kWaiting || s.phase == tasks::Phase::kRunning;
  const bool new_trial = s.trial_id != current_ || s.event == contracts::TaskEvent::kLoaded;
  if ((s.phase == tasks::Phase::kLoaded || live_phase) && new_trial) {
    if (!ensure_loaded(s.trial_id)) {
      awaiting_ = s;
      return;
    }
  }
  if (s.trial_id != current_ || !current_ok_) return;
  if (live_phase && !started_ && !ended_) {
    started_ = true;
    ++counters_.trials_started;
    live_.start();
  }
  if (s.phase == tasks::Phase::kRunning && s.active_target > 0) {
    const auto it = std::find(target_ids_.begin(), target_ids_.end(), s.active_target);
    if (it != target_ids_.end())
      live_.set_cue({static_cast<int>(it - target_ids_.begin()) + 1, false});
  }
  if ((s.phase == tasks::Phase::kFinished || s.phase == tasks::Phase::kAborted) && !ended_) {
    ended_ = true;
    ++counters_.trials_ended;
    live_.end();
  }
}

}  // namespace ceac::sim
