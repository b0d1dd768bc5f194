#include "sim/arms.hpp"

#include <nlohmann/json.hpp>

#include "contracts/contracts.hpp"

namespace ceac::sim {

std::optional<bool> arm_of_event(const std::string& kind, const std::string& detail_json) {
  // trial_load comes before the task server's load (the participant places itself with that
  // arm); trial_start names it too (sessions recorded before trial_load existed).
  using contracts::SessionEventKind;
  if (!contracts::is(kind, SessionEventKind::kTrialLoad) &&
      !contracts::is(kind, SessionEventKind::kTrialStart))
    return std::nullopt;
  const auto j = nlohmann::json::parse(detail_json, nullptr, false);
  if (!j.is_object() || !j.contains("arm") || !j["arm"].is_string()) return std::nullopt;
  const std::string arm = j["arm"].get<std::string>();
  if (arm == "prosthesis") return true;
  if (arm == "natural") return false;
  return std::nullopt;
}

void TrialMemory::command(const TaskLoad& c) { remember(c.trial_id).load = c; }

void TrialMemory::state(const TaskStateView& s) {
  if (!s.trial_id.empty()) remember(s.trial_id).state = s;
}

std::optional<TaskLoad> TrialMemory::load(const std::string& id) const {
  const auto it = trials_.find(id);
  return it == trials_.end() ? std::nullopt : it->second.load;
}

std::optional<TaskStateView> TrialMemory::state(const std::string& id) const {
  const auto it = trials_.find(id);
  return it == trials_.end() ? std::nullopt : it->second.state;
}

TrialMemory::Entry& TrialMemory::remember(const std::string& id) {
  if (!trials_.count(id)) {
    order_.push_back(id);
    if (order_.size() > 16) {  // a runner has one trial in flight; a few are plenty
      trials_.erase(order_.front());
      order_.pop_front();
    }
  }
  return trials_[id];
}

ArmSwitcher::ArmSwitcher(ParticipantConfig base, LiveOptions options, TrialLoader loader,
                         bool prosthesis)
    : base_(std::move(base)),
      options_(options),
      loader_(std::move(loader)),
      prosthesis_(prosthesis) {
  arm(prosthesis_);
}

ArmSwitcher::Arm& ArmSwitcher::arm(bool with_prosthesis) {
  Arm& m = arms_[with_prosthesis ? 1 : 0];
  if (!m.live) {
    ParticipantConfig pc = base_;  // the same participant (belief errors) with either arm
    pc.arm = with_prosthesis ? ArmCondition::kProsthesis : ArmCondition::kNatural;
    m.live = std::make_unique<LiveParticipant>(pc, options_);
    m.follower = std::make_unique<TaskFollower>(*m.live, loader_);
  }
  return m;
}

void ArmSwitcher::deliver_state(const TaskStateView& s) {
  TaskFollower& f = *active().follower;
  const uint64_t errors = f.counters().load_errors;
  f.on_state(s);
  if (f.counters().load_errors != errors) errors_.push_back(f.last_error());
}

void ArmSwitcher::on_command(const TaskLoad& c) {
  memory_.command(c);
  active().follower->on_command(c);
}

void ArmSwitcher::on_state(const TaskStateView& s) {
  memory_.state(s);
  deliver_state(s);
}

void ArmSwitcher::on_arm(const ArmRequest& a) {
  if (a.prosthesis == prosthesis_)
    pending_.reset();
  else
    pending_ = a;
}

bool ArmSwitcher::update(double dt_s) {
  // Switch arms once the participant is back at rest (not in the middle of the previous trial's
  // return): the old arm stops, the new one gets the trial's latest load command and state.
  if (!pending_ || active().live->phase() == LivePhase::kReturning) return false;
  LiveParticipant& old = *active().live;
  if (old.phase() != LivePhase::kRest) {
    old.end();  // it may have placed itself for (or started) the new trial: undo
    for (int i = 0; old.phase() != LivePhase::kRest && i < 100000; ++i) old.step(dt_s, {});
  }
  prosthesis_ = pending_->prosthesis;
  arm(prosthesis_);
  ++arm_switches_;
  switched_for_ = pending_->trial_id;
  if (const auto load = memory_.load(pending_->trial_id)) active().follower->on_command(*load);
  if (const auto state = memory_.state(pending_->trial_id)) deliver_state(*state);
  pending_.reset();
  return true;
}

FollowerCounters ArmSwitcher::counters() const {
  FollowerCounters fc;
  for (const Arm& m : arms_) {
    if (!m.follower) continue;
    const auto& c = m.follower->counters();
    fc.commands += c.commands;
    fc.states += c.states;
    fc.trials_loaded += c.trials_loaded;
    fc.trials_started += c.trials_started;
    fc.trials_ended += c.trials_ended;
    fc.load_errors += c.load_errors;
  }
  return fc;
}

std::vector<std::string> ArmSwitcher::take_errors() {
  std::vector<std::string> e;
  e.swap(errors_);
  return e;
}

std::string ArmSwitcher::detail() const {
  std::string d = to_string(live().phase());
  if (!follower().current_trial().empty() && live().phase() != LivePhase::kRest)
    d += " " + follower().current_trial();
  return d;
}

}  // namespace ceac::sim
