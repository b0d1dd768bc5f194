#pragma once
// The live participant's two arm conditions (ceac-sim, docs/simulation.md "Real time over DDS").
// A session alternates the arms: ArmSwitcher keeps one LiveParticipant + TaskFollower per arm
// (created when first needed; each keeps its own noise streams, so the second natural trial is
// not a replay of the first one's noise), hands the task server's traffic to the active one, and
// switches arm when a session event names the other arm for a trial - once the participant is
// back at rest, handing the new arm that trial's latest load command and state. Pure: no DDS, no
// clock.
#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/live.hpp"

namespace ceac::sim {

/// A session's trial_load / trial_start: the arm condition the trial is performed with.
struct ArmRequest {
  std::string trial_id;
  bool prosthesis = false;
};

/// The arm a session event names: trial_load / trial_start with detail.arm "natural" |
/// "prosthesis" (`detail_json` is the event's JSON detail); nothing for other events.
std::optional<bool> arm_of_event(const std::string& kind, const std::string& detail_json);

/// The latest load command and task state per trial id (bounded), to hand a trial that arrived
/// before its arm's session event to the arm the event names.
class TrialMemory {
 public:
  void command(const TaskLoad& c);
  void state(const TaskStateView& s);
  std::optional<TaskLoad> load(const std::string& id) const;
  std::optional<TaskStateView> state(const std::string& id) const;

 private:
  struct Entry {
    std::optional<TaskLoad> load;
    std::optional<TaskStateView> state;
  };
  Entry& remember(const std::string& id);
  std::map<std::string, Entry> trials_;
  std::deque<std::string> order_;
};

class ArmSwitcher {
 public:
  /// `base` is the participant (stature, seed, law); its `arm` is replaced per arm condition.
  /// Starts with the prosthesis if `prosthesis`.
  ArmSwitcher(ParticipantConfig base, LiveOptions options, TrialLoader loader, bool prosthesis);

  void on_command(const TaskLoad& c);
  void on_state(const TaskStateView& s);
  void on_arm(const ArmRequest& a);
  /// Before stepping: performs a pending switch if the participant is not returning to rest
  /// (the old arm is ended and stepped to rest with `dt_s`). True if it switched.
  bool update(double dt_s);
  /// Steps the active arm.
  LiveOutput step(double dt_s, const ElbowFeedback& elbow) {
    return active().live->step(dt_s, elbow);
  }

  bool prosthesis() const { return prosthesis_; }
  const LiveParticipant& live() const { return *active().live; }
  const TaskFollower& follower() const { return *active().follower; }
  /// The trial of the last switch (for the log).
  const std::string& switched_for() const { return switched_for_; }
  uint64_t arm_switches() const { return arm_switches_; }
  /// Summed over both arms.
  FollowerCounters counters() const;
  /// Load errors since the last call (the follower could not read a trial's file).
  std::vector<std::string> take_errors();
  /// "<live phase>[ <trial id>]": the heartbeat detail ("ready <id>" once placed for a trial).
  std::string detail() const;

 private:
  struct Arm {
    std::unique_ptr<LiveParticipant> live;
    std::unique_ptr<TaskFollower> follower;
  };
  Arm& arm(bool prosthesis);
  Arm& active() { return arms_[prosthesis_ ? 1 : 0]; }
  const Arm& active() const { return arms_[prosthesis_ ? 1 : 0]; }
  void deliver_state(const TaskStateView& s);

  ParticipantConfig base_;
  LiveOptions options_;
  TrialLoader loader_;
  std::array<Arm, 2> arms_;  // [0] natural, [1] prosthesis
  bool prosthesis_;
  TrialMemory memory_;
  std::optional<ArmRequest> pending_;  // a switch waiting for the return to rest
  uint64_t arm_switches_ = 0;
  std::string switched_for_;
  std::vector<std::string> errors_;
};

}  // namespace ceac::sim
