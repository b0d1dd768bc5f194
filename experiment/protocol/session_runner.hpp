#pragma once
// The trial state machine of `ceac session` (docs/protocol.md), without DDS, a terminal or a real
// clock: it steps the task server through every unfinished trial of a SessionStore (load -> start
// -> finished / aborted, laps of timed practice, time-outs), applies the operator's keys (start,
// abort, redo the previous trial, skip with a reason, quit), records progress in the store and
// announces the session and trial events. The three sides it talks to are interfaces, so that the
// `ceac session` main wires DDS and the terminal to it and unit tests a fake server, a scripted
// operator and a fake clock. Every wait of the runner is a call into one of them (a report within
// a time-out, a key within a time-out): the runner itself never sleeps.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "protocol/protocol.hpp"
#include "protocol/session_store.hpp"
#include "util/status.hpp"

namespace ceac::protocol {

/// A state the task server reported (the part of TaskState the runner looks at).
struct TaskReport {
  uint64_t request_id = 0;  ///< the command it answers (0: none)
  std::string trial_id;
  std::string event;               ///< "loaded", "started", "rejected", "finished", ... or ""
  bool waiting_for_start = false;  ///< the task waits for the participant (a drawing start)
  double elapsed_s = 0.0;          ///< the trial's time so far (its completion time once finished)
};

/// The task server (ceac-task): commands out, its state reports back in arrival order.
class TaskServer {
 public:
  virtual ~TaskServer() = default;
  virtual void load(uint64_t request_id, const Trial& trial) = 0;
  virtual void start(uint64_t request_id, const Trial& trial) = 0;
  virtual void abort(uint64_t request_id, const Trial& trial) = 0;
  /// The next report within `timeout_s`, else nullopt.
  virtual std::optional<TaskReport> next_report(double timeout_s) = 0;
  /// Seconds since the task server was last heard alive (its heartbeat); 0 while it is, or if
  /// liveness is not known (then only the trial time-out applies). Infinity once it said it stops.
  virtual double silent_for_s() const { return 0.0; }
};

/// The person running the session: keys in, messages out.
class Operator {
 public:
  virtual ~Operator() = default;
  /// False: unattended (no keys; every trial runs once, in order).
  virtual bool interactive() const = 0;
  /// A key pressed within `timeout_s`, else 0.
  virtual char poll_key(double timeout_s) = 0;
  /// A line typed after `prompt` (a skip reason); "" if none.
  virtual std::string read_line(const std::string& prompt) = 0;
  /// An answer typed after `prompt` (a questionnaire's line, e.g. the NASA-TLX); nullopt if none
  /// can come (unattended, the input closed, an interrupt). Default: none.
  virtual std::optional<std::string> ask(const std::string& prompt) {
    (void)prompt;
    return std::nullopt;
  }
  /// One line of progress for the operator.
  virtual void message(const std::string& text) = 0;
  /// Ctrl-C: the session stops at once, the running trial is aborted.
  virtual bool interrupted() = 0;
};

/// The rest of the rig: the session events (recorders, the simulated participant), the controller
/// of each arm condition, and the simulated participant's placement.
class SessionBus {
 public:
  virtual ~SessionBus() = default;
  virtual void publish_event(const std::string& kind, const std::string& trial_id,
                             const nlohmann::json& detail) = 0;
  /// Requests `settings` for the arm condition; an error if the controller refused them.
  virtual util::Status set_controller(uint64_t request_id, const std::string& arm,
                                      const ControllerSettings& settings) = 0;
  /// --sim: true once the simulated participant says it is placed for the trial (said after this
  /// call), false after `timeout_s` or on an interrupt.
  virtual bool wait_participant_placed(const std::string& trial_id, double timeout_s) = 0;
  /// --sim: whether the simulated participant has been heard at all (for time-out messages).
  virtual bool participant_seen() const = 0;
  /// Before the process goes away: the events published so far are delivered (or given up).
  virtual void flush() = 0;
};

struct RunnerOptions {
  std::string participant;
  double stature_m = 0.0;
  std::string protocol_file;
  bool sim = false;               ///< a simulated participant performs: wait for its placement
  double trial_timeout_s = 0.0;   ///< an untimed trial not finished after this is aborted; 0 = the
                                  ///< protocol's
  uint64_t first_request_id = 0;  ///< request ids continue from here (unique across runs)
  std::function<int64_t()> now_ns;  ///< monotonic clock; empty = util::monotonic_ns
  double answer_timeout_s = 5.0;    ///< for the answer to a load / start
  double abort_answer_timeout_s = 3.0;
  double placement_timeout_s = 10.0;  ///< --sim: then the trial starts anyway, with a warning
  double progress_period_s = 10.0;    ///< "... running N s" lines
  double timed_grace_s = 30.0;        ///< a timed trial's hard limit is its duration plus this
  /// Called once per run with each arm condition whose trials are all finished (done or
  /// skipped): before the prompt of the next condition's first trial, or at the end of the
  /// session; on a resume also for a condition finished in an earlier run (the hook knows what
  /// it already has). The NASA-TLX (protocol/workload.hpp). False: the operator quit there (the
  /// session ends as quit, or interrupted on Ctrl-C).
  std::function<bool(const std::string& arm)> after_arm_condition;
  /// The task server silent this long (no heartbeat, at 2 Hz) is taken for dead: the running
  /// trial is aborted at once instead of waiting out the trial time-out (s).
  double task_silence_s = 3.0;
};

enum class SessionStatus { kComplete, kIncomplete, kQuit, kInterrupted };
/// "complete", "incomplete", "quit", "interrupted" (the session_end event's status).
const char* to_string(SessionStatus s);
/// The `ceac session` exit code: 0 complete, 2 incomplete, 3 quit, 130 interrupted.
int exit_code(SessionStatus s);

/// "HH:MM:SS".
std::string hms(double s);

class SessionRunner {
 public:
  /// The references outlive the runner.
  SessionRunner(const Protocol& protocol, SessionStore& store, TaskServer& server, SessionBus& bus,
                Operator& op, RunnerOptions options);
  /// Runs the session from its first unfinished trial: session_start, the trials, session_end.
  /// Throws std::runtime_error if the controller refuses an arm condition's parameters.
  SessionStatus run();

 private:
  enum class Outcome { kFinished, kAborted, kSkipped, kQuit, kInterrupted };
  struct TrialResult {
    Outcome outcome = Outcome::kAborted;
    double completion_time_s = -1;
    std::string reason;
  };

  double now_s() const;
  double seconds_since(double t_s) const { return now_s() - t_s; }
  void say(const std::string& text) { op_.message(text); }
  std::string describe(const Trial& t) const;
  char prompt(size_t index, bool can_redo);
  TrialResult skip(const Trial& t);
  nlohmann::json detail(const Trial& t) const;
  uint64_t next_id() { return ++request_; }
  std::optional<TaskReport> answer(uint64_t id, double timeout_s);
  void set_arm(const std::string& arm);
  void abort_on_server(const Trial& t);
  bool load(const Trial& t);
  TrialResult end_aborted(const Trial& t, const std::string& reason, Outcome outcome);
  TrialResult run_trial(size_t index);
  TrialResult finish(const Trial& t, double completion_s, int laps, double lap_sum_s);
  std::string task_server_dead(double silent_s) const;
  bool condition_over(const std::string& arm) const;
  bool after_finished_conditions(const std::string& upcoming_arm);

  const Protocol& protocol_;
  SessionStore& store_;
  TaskServer& server_;
  SessionBus& bus_;
  Operator& op_;
  RunnerOptions options_;
  uint64_t request_ = 0;
  double timeout_s_ = 180;
  std::string current_arm_;
  std::set<std::string> conditions_after_;  ///< arms the after_arm_condition hook settled
  double started_s_ = 0;
};

}  // namespace ceac::protocol
