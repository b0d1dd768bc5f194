#include "protocol/session_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include "contracts/contracts.hpp"
#include "util/clock.hpp"

namespace ceac::protocol {

namespace {

using nlohmann::json;

__attribute__((format(printf, 1, 2))) std::string strf(const char* format, ...) {
  char buf[1024];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return n < 0 ? std::string() : std::string(buf, std::min<size_t>(n, sizeof buf - 1));
}

size_t position(size_t index) { return index + 1; }

}  // namespace

const char* to_string(SessionStatus s) {
  switch (s) {
    case SessionStatus::kComplete:
      return "complete";
    case SessionStatus::kIncomplete:
      return "incomplete";
    case SessionStatus::kQuit:
      return "quit";
    case SessionStatus::kInterrupted:
      return "interrupted";
  }
  return "interrupted";
}

int exit_code(SessionStatus s) {
  switch (s) {
    case SessionStatus::kComplete:
      return 0;
    case SessionStatus::kIncomplete:
      return 2;
    case SessionStatus::kQuit:
      return 3;
    case SessionStatus::kInterrupted:
      return 130;
  }
  return 130;
}

std::string hms(double s) {
  const int t = static_cast<int>(s);
  return strf("%02d:%02d:%02d", t / 3600, (t / 60) % 60, t % 60);
}

SessionRunner::SessionRunner(const Protocol& protocol, SessionStore& store, TaskServer& server,
                             SessionBus& bus, Operator& op, RunnerOptions options)
    : protocol_(protocol),
      store_(store),
      server_(server),
      bus_(bus),
      op_(op),
      options_(std::move(options)) {
  if (!options_.now_ns) options_.now_ns = util::monotonic_ns;
  request_ = options_.first_request_id;
  timeout_s_ = options_.trial_timeout_s > 0 ? options_.trial_timeout_s : protocol.trial_timeout_s;
  started_s_ = now_s();
}

double SessionRunner::now_s() const { return util::ns_to_s(options_.now_ns()); }

SessionStatus SessionRunner::run() {
  const auto& trials = store_.trials();
  const size_t first = store_.first_unfinished();
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kSessionStart), "",
                     {{"participant", options_.participant},
                      {"stature_m", options_.stature_m},
                      {"arm_order", store_.arm_order()},
                      {"protocol", protocol_.name},
                      {"protocol_file", options_.protocol_file},
                      {"resumed", store_.resumed()},
                      {"trials_total", trials.size()},
                      {"trials_done", store_.count("done")},
                      {"next_trial", first < trials.size() ? trials[first].id : ""},
                      {"unattended", !op_.interactive()}});
  say(strf(
      "ceac session %s: %s, %zu trials, arm order %s,%s, %s%s", store_.session_id().c_str(),
      store_.resumed() ? "resumed" : "created", trials.size(), store_.arm_order()[0].c_str(),
      store_.arm_order()[1].c_str(),
      op_.interactive() ? "operator keys: s start, a abort, r redo, k skip, q quit" : "unattended",
      first < trials.size() ? (", next " + trials[first].id).c_str() : ", all done"));
  started_s_ = now_s();

  std::string status = "complete";
  std::optional<size_t> last_run;
  for (size_t i = first; i < trials.size(); ++i) {
    if (is_finished(store_.progress(trials[i].id).status)) continue;
    if (!after_finished_conditions(trials[i].arm)) {
      status = op_.interrupted() ? "interrupted" : "quit";
      break;
    }
    TrialResult r;
    for (;;) {  // interactive: the same trial again after an abort / a redo
      if (op_.interactive()) {
        const char key = prompt(i, last_run.has_value());
        if (key == 'q') {
          r.outcome = Outcome::kQuit;
        } else if (key == 'k') {
          r = skip(trials[i]);
        } else if (key == 'r' && last_run) {
          store_.mark(trials[*last_run].id, "redo", "operator redo");
          const TrialResult redo = run_trial(*last_run);
          if (redo.outcome == Outcome::kQuit || redo.outcome == Outcome::kInterrupted) {
            r = redo;
          } else {
            continue;
          }
        } else if (key == 0) {
          r.outcome = Outcome::kInterrupted;
        } else {
          r = run_trial(i);
        }
      } else {
        r = run_trial(i);
      }
      if (r.outcome == Outcome::kAborted && op_.interactive()) continue;
      break;
    }
    if (r.outcome == Outcome::kQuit) {
      status = "quit";
      break;
    }
    if (r.outcome == Outcome::kInterrupted || op_.interrupted()) {
      status = "interrupted";
      break;
    }
    if (r.outcome == Outcome::kFinished) last_run = i;
  }
  const size_t next = store_.first_unfinished();
  if (status == "complete" && next < trials.size()) status = "incomplete";
  if ((status == "complete" || status == "incomplete") && !after_finished_conditions(""))
    status = op_.interrupted() ? "interrupted" : "quit";
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kSessionEnd), "",
                     {{"participant", options_.participant},
                      {"status", status},
                      {"trials_total", trials.size()},
                      {"trials_done", store_.count("done")},
                      {"trials_skipped", store_.count("skipped")},
                      {"next_trial", next < trials.size() ? trials[next].id : ""}});
  // Reliable delivery of the last events before the participant goes away.
  bus_.flush();
  say(strf("ceac session %s: %s - %zu done, %zu skipped, %zu aborted/pending of %zu; %s in %s",
           store_.session_id().c_str(), status.c_str(), store_.count("done"),
           store_.count("skipped"), trials.size() - store_.count("done") - store_.count("skipped"),
           trials.size(), (store_.directory() + "/progress.json").c_str(),
           hms(seconds_since(started_s_)).c_str()));
  if (status == "complete") return SessionStatus::kComplete;
  if (status == "incomplete") return SessionStatus::kIncomplete;
  if (status == "quit") return SessionStatus::kQuit;
  return SessionStatus::kInterrupted;
}

std::string SessionRunner::describe(const Trial& t) const {
  std::string d = t.arm + " " + t.block;
  if (t.block == "training") d += " " + t.task;
  if (!t.size.empty()) d += " " + t.size;
  if (!t.speed.empty()) d += " " + t.speed;
  return d + " #" + std::to_string(t.repetition);
}

// Waits for an operator key before a trial; 0 if interrupted.
char SessionRunner::prompt(size_t index, bool can_redo) {
  const auto& t = store_.trials()[index];
  say(strf("[%zu/%zu] next: %s (%s)  -- s start, k skip, %sq quit", position(index),
           store_.trials().size(), t.id.c_str(), describe(t).c_str(),
           can_redo ? "r redo previous, " : ""));
  for (;;) {
    if (op_.interrupted()) return 0;
    const char key = op_.poll_key(0.1);
    if (key == 's' || key == 'k' || key == 'q' || (key == 'r' && can_redo)) return key;
  }
}

SessionRunner::TrialResult SessionRunner::skip(const Trial& t) {
  std::string reason = op_.read_line("skip " + t.id + " - reason: ");
  if (reason.empty()) reason = "skipped by the operator";
  store_.mark(t.id, "skipped", reason);
  json d = detail(t);
  d["reason"] = reason;
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kTrialSkip), t.id, d);
  say(strf("  skipped %s: %s", t.id.c_str(), reason.c_str()));
  return {Outcome::kSkipped, -1, reason};
}

json SessionRunner::detail(const Trial& t) const {
  json d = trial_json(t, options_.participant);
  d["attempt"] = store_.progress(t.id).attempts;
  return d;
}

// The state answering request `id` (its event: loaded / started / rejected / ...), or nullopt.
std::optional<TaskReport> SessionRunner::answer(uint64_t id, double timeout_s) {
  const double end = now_s() + timeout_s;
  while (now_s() < end) {
    auto s = server_.next_report(0.05);
    if (s && s->request_id == id && !s->event.empty()) return s;
    if (s && s->request_id == id && s->waiting_for_start) return s;  // drawing start
  }
  return std::nullopt;
}

// Sets the arm condition's controller before its first trial.
void SessionRunner::set_arm(const std::string& arm) {
  if (arm == current_arm_) return;
  const auto& c = controller_for(protocol_, arm);
  say(strf("arm condition %s: controller mode %s (zeta %.3g deg, f_c %.3g Hz, lambda %.3g /s)",
           arm.c_str(), c.mode.c_str(), c.deadzone_deg, c.cutoff_hz, c.gain_per_s));
  if (const util::Status s = bus_.set_controller(next_id(), arm, c); !s)
    throw std::runtime_error("the controller refused the parameters of the " + arm +
                             " condition: " + s.message());
  current_arm_ = arm;
}

// Abort whatever the task server runs; waits a while for its answer.
void SessionRunner::abort_on_server(const Trial& t) {
  const uint64_t id = next_id();
  server_.abort(id, t);
  answer(id, options_.abort_answer_timeout_s);
}

bool SessionRunner::load(const Trial& t) {
  uint64_t id = next_id();
  server_.load(id, t);
  auto s = answer(id, options_.answer_timeout_s);
  if (s && contracts::is(s->event, contracts::TaskEvent::kRejected)) {
    // Most likely a trial left running by a killed run of the session: abort it and retry.
    abort_on_server(t);
    id = next_id();
    server_.load(id, t);
    s = answer(id, options_.answer_timeout_s);
  }
  return s && contracts::is(s->event, contracts::TaskEvent::kLoaded);
}

SessionRunner::TrialResult SessionRunner::end_aborted(const Trial& t, const std::string& reason,
                                                      Outcome outcome) {
  store_.mark(t.id, "aborted", reason);
  json d = detail(t);
  d["reason"] = reason;
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kTrialAbort), t.id, d);
  say(strf("  aborted %s: %s", t.id.c_str(), reason.c_str()));
  return {outcome, -1, reason};
}

SessionRunner::TrialResult SessionRunner::run_trial(size_t index) {
  const Trial& t = store_.trials()[index];
  set_arm(t.arm);
  store_.begin_attempt(t.id);
  say(strf("[%zu/%zu] %s (%s), attempt %d, session %s", position(index), store_.trials().size(),
           t.id.c_str(), describe(t).c_str(), store_.progress(t.id).attempts,
           hms(seconds_since(started_s_)).c_str()));
  // Announces the trial (with its arm) before the load, so that the performer - the simulated
  // participant switches arm on it - is placed for it with the right arm before trial_start.
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kTrialLoad), t.id,
                     detail(t));
  if (!load(t)) return end_aborted(t, "ceac-task did not load " + t.file, Outcome::kAborted);
  // --sim: an operator starts a trial once the participant is in place; the simulated one first
  // returns from the previous trial, then places itself. Not ready in time: start anyway.
  if (options_.sim && !bus_.wait_participant_placed(t.id, options_.placement_timeout_s) &&
      !op_.interrupted())
    say(strf("  warning: ceac-sim not placed for %s after %.0f s; starting anyway", t.id.c_str(),
             options_.placement_timeout_s));
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kTrialStart), t.id,
                     detail(t));
  const double trial_begin_s = now_s();
  const bool timed = t.duration_s > 0;
  const double limit_s = timed ? t.duration_s + options_.timed_grace_s : timeout_s_;
  int laps = 0;
  double lap_time_sum_s = 0;
  for (bool reload = false;; reload = true) {  // timed practice: one lap after another
    if (reload && !load(t))
      return end_aborted(t, "ceac-task did not reload " + t.file, Outcome::kAborted);
    const uint64_t start = next_id();
    server_.start(start, t);
    const auto started = answer(start, options_.answer_timeout_s);
    if (!started || contracts::is(started->event, contracts::TaskEvent::kRejected))
      return end_aborted(t, "ceac-task did not start the trial", Outcome::kAborted);
    double last_report_s = now_s();
    for (;;) {
      if (op_.interrupted()) {
        abort_on_server(t);
        return end_aborted(t, "interrupted", Outcome::kInterrupted);
      }
      const char key = op_.interactive() ? op_.poll_key(0) : '\0';
      if (key == 'a' || key == 'q' || key == 'k') {
        abort_on_server(t);
        if (key == 'k') return skip(t);
        return end_aborted(t, key == 'a' ? "aborted by the operator" : "operator quit",
                           key == 'a' ? Outcome::kAborted : Outcome::kQuit);
      }
      if (const double silent_s = server_.silent_for_s(); silent_s > options_.task_silence_s)
        return end_aborted(t, task_server_dead(silent_s), Outcome::kAborted);
      const double in_trial_s = seconds_since(trial_begin_s);
      if (timed && in_trial_s >= t.duration_s) {
        abort_on_server(t);  // ends the current lap; the practice time is what counts
        return finish(t, in_trial_s, laps, lap_time_sum_s);
      }
      if (in_trial_s > limit_s) {
        abort_on_server(t);
        std::string why = "timeout after " + std::to_string(static_cast<int>(limit_s)) + " s";
        if (options_.sim && !bus_.participant_seen())
          why += " (no ceac-sim heartbeat seen: is ceac-sim running?)";
        return end_aborted(t, why, Outcome::kAborted);
      }
      if (seconds_since(last_report_s) > options_.progress_period_s) {
        say(strf("  ... %s running %.0f s", t.id.c_str(), in_trial_s));
        last_report_s = now_s();
      }
      auto s = server_.next_report(op_.interactive() ? 0.02 : 0.05);
      if (!s || s->trial_id != t.id) continue;
      if (contracts::is(s->event, contracts::TaskEvent::kFinished)) {
        if (!timed) return finish(t, s->elapsed_s, 0, 0);
        ++laps;
        lap_time_sum_s += s->elapsed_s;
        break;  // next lap
      }
      if (contracts::is(s->event,
                        contracts::TaskEvent::kAborted))  // not ours: our own aborts return above
        return end_aborted(t, "aborted on the task server", Outcome::kAborted);
    }
  }
}

bool SessionRunner::condition_over(const std::string& arm) const {
  bool any = false;
  for (const auto& t : store_.trials())
    if (t.arm == arm) {
      if (!is_finished(store_.progress(t.id).status)) return false;
      any = true;
    }
  return any;
}

// The hook for every condition before `upcoming_arm` in the arm order ("" = all) that is over and
// not yet handed to it in this run. False if the operator quit in it.
bool SessionRunner::after_finished_conditions(const std::string& upcoming_arm) {
  if (!options_.after_arm_condition) return true;
  for (const auto& arm : store_.arm_order()) {
    if (arm == upcoming_arm) break;
    if (conditions_after_.count(arm) || !condition_over(arm)) continue;
    if (!options_.after_arm_condition(arm)) return false;
    conditions_after_.insert(arm);
  }
  return true;
}

std::string SessionRunner::task_server_dead(double silent_s) const {
  if (std::isinf(silent_s)) return "ceac-task stopped during the trial (its last heartbeat)";
  return strf("ceac-task stopped during the trial (no heartbeat for %.1f s)", silent_s);
}

SessionRunner::TrialResult SessionRunner::finish(const Trial& t, double completion_s, int laps,
                                                 double lap_sum_s) {
  store_.mark(t.id, "done", "", completion_s);
  json d = detail(t);
  d["completion_time_s"] = completion_s;
  d["result"] = "finished";
  if (t.duration_s > 0) {
    d["laps"] = laps;
    d["mean_lap_s"] = laps > 0 ? lap_sum_s / laps : 0.0;
  }
  bus_.publish_event(contracts::to_string(contracts::SessionEventKind::kTrialEnd), t.id, d);
  say(strf("  finished %s in %.2f s%s", t.id.c_str(), completion_s,
           t.duration_s > 0 ? (" (" + std::to_string(laps) + " laps)").c_str() : ""));
  return {Outcome::kFinished, completion_s, ""};
}

}  // namespace ceac::protocol
