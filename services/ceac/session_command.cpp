// ceac session: runs a participant's protocol session (docs/protocol.md). Steps ceac-task through
// every trial (TaskCommand load -> start, waits for TaskState finished / aborted), marks trial
// start / end on ceac/session/events, sets the controller for each arm condition, and records
// progress after every trial so that an interrupted session resumes at its first unfinished trial.
// Operator keys on a terminal; with --sim (or stdin not a terminal) it runs unattended.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "dds/endpoint.hpp"
#include "dds/service_options.hpp"
#include "protocol/protocol.hpp"
#include "protocol/session_store.hpp"
#include "util/clock.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
namespace proto = ceac::protocol;

struct SessionArgs {
  std::string protocol_file;
  std::string participant;
  double stature_m = 0.0;
  std::string arm_order;  // "" = the protocol's rule
  std::string sessions_root = "runs/sessions";
  std::string session_id;  // "" = <participant>-<protocol name>
  dds::DdsFlags dds;
  bool sim = false;
  double trial_timeout_s = 0.0;  // 0 = the protocol's trial_timeout_s
  double connect_timeout_s = 20.0;
  bool require_logger = false;  // wait for a ceac-logger before the first command
};

/// Raw keys from an interactive stdin: no line buffering, no echo; Ctrl-C still signals.
class Keyboard {
 public:
  explicit Keyboard(bool interactive) : interactive_(interactive) {
    if (!interactive_) return;
    if (tcgetattr(STDIN_FILENO, &saved_) != 0) {
      interactive_ = false;
      return;
    }
    raw();
  }
  ~Keyboard() { cooked(); }
  bool interactive() const { return interactive_; }
  /// A key pressed within timeout, else 0.
  char poll_key(int timeout_ms) {
    if (!interactive_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return 0;
    }
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return 0;
    char c = 0;
    return ::read(STDIN_FILENO, &c, 1) == 1 ? c : 0;
  }
  /// A line typed by the operator (echoed), e.g. a skip reason.
  std::string read_line(const std::string& prompt) {
    std::fprintf(stderr, "%s", prompt.c_str());
    if (!interactive_) return "";
    cooked();
    std::string line;
    std::getline(std::cin, line);
    std::cin.clear();
    raw();
    return line;
  }

 private:
  void raw() {
    termios t = saved_;
    t.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    tcsetattr(STDIN_FILENO, TCSANOW, &t);
  }
  void cooked() {
    if (interactive_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  bool interactive_;
  termios saved_{};
};

/// TaskState samples from the DDS thread, consumed in order by the runner.
class StateQueue {
 public:
  void push(const msg::TaskState& s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(s);
    }
    cv_.notify_one();
  }
  std::optional<msg::TaskState> pop(int timeout_ms) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return !queue_.empty(); }))
      return std::nullopt;
    msg::TaskState s = queue_.front();
    queue_.pop_front();
    return s;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<msg::TaskState> queue_;
};

enum class Outcome { kFinished, kAborted, kSkipped, kQuit, kInterrupted };

struct TrialResult {
  Outcome outcome = Outcome::kAborted;
  double completion_time_s = -1;
  std::string reason;
};

std::string hms(double s) {
  char buf[32];
  const int t = static_cast<int>(s);
  std::snprintf(buf, sizeof buf, "%02d:%02d:%02d", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

class Runner {
 public:
  Runner(const SessionArgs& args, const proto::Protocol& protocol, proto::SessionStore& store,
         dds::Participant& participant, Keyboard& keys)
      : args_(args),
        protocol_(protocol),
        store_(store),
        keys_(keys),
        participant_(participant),
        commands_(participant),
        events_(participant),
        parameters_(participant),
        states_in_(participant, [this](const msg::TaskState& s,
                                       const dds::fdds::SampleInfo&) { states_.push(s); }),
        controller_in_(participant,
                       [this](const msg::ControllerState& s, const dds::fdds::SampleInfo&) {
                         std::lock_guard<std::mutex> lock(controller_mutex_);
                         if (s.parameters_request_id() == awaited_parameters_) {
                           parameters_seen_ = true;
                           parameters_accepted_ = s.parameters_accepted();
                           parameters_message_ = s.parameters_message();
                         }
                       }),
        health_in_(participant, [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
          if (h.service() != "ceac-sim") return;
          sim_seen_ = true;
          std::lock_guard<std::mutex> lock(sim_mutex_);
          sim_detail_ = h.detail();
          ++sim_heartbeats_;
        }) {
    // Request ids unique across runs of the session: stale states of a killed run never match.
    request_ = static_cast<uint64_t>(util::wall_ns() / 1000);
    timeout_s_ = args.trial_timeout_s > 0 ? args.trial_timeout_s : protocol.trial_timeout_s;
  }

  /// Before the first command: every reader of ceac/task/command discovered so far (the logger's
  /// above all) must have matched this session's writer, for 250 ms on end (participants that
  /// were already running are discovered in one burst), or the session's first commands would be
  /// missing from the recording: the topic is volatile, and a reader that matches late never gets
  /// what was written before. With --require-logger, a ceac-logger must be among them (up to
  /// --connect-timeout, then an error). A discovered reader that never matches (incompatible QoS)
  /// only delays the start by 3 s, with a warning. Returns 0, or 130 on Ctrl-C.
  template <typename TimePoint>
  int wait_for_recorders(TimePoint deadline) {
    const int domain = participant_.domain_id();
    if (args_.require_logger)
      std::fprintf(stderr, "ceac session: waiting for ceac-logger on DDS domain %d ...\n", domain);
    constexpr auto kSettled = std::chrono::milliseconds(250);
    constexpr auto kUnmatchedGrace = std::chrono::seconds(3);
    std::optional<Clock::time_point> matched_since, logger_since;
    while (true) {
      const auto now = Clock::now();
      const auto readers = participant_.remote_readers(dds::TaskCommandTopic::name);
      const bool logger = std::find(readers.begin(), readers.end(), "ceac-logger") != readers.end();
      const bool all_matched = commands_.matched() >= static_cast<int32_t>(readers.size());
      const bool logger_ok = logger || !args_.require_logger;
      matched_since =
          all_matched ? matched_since.value_or(now) : std::optional<Clock::time_point>{};
      logger_since = logger_ok ? logger_since.value_or(now) : std::optional<Clock::time_point>{};
      const bool settled = matched_since && now - *matched_since >= kSettled;
      const bool give_up_matching = logger_since && now - *logger_since >= kUnmatchedGrace;
      if (logger_ok && (settled || give_up_matching)) {
        if (!settled)
          std::fprintf(stderr,
                       "ceac session: warning: %zu readers of ceac/task/command discovered, %d "
                       "matched (incompatible QoS?); starting anyway\n",
                       readers.size(), commands_.matched());
        if (!logger)
          std::fprintf(stderr,
                       "ceac session: warning: no ceac-logger on DDS domain %d; this session is "
                       "not being recorded (--require-logger waits for one)\n",
                       domain);
        return 0;
      }
      if (util::stop_requested()) return 130;
      if (!logger_ok && now > deadline)
        throw std::runtime_error("--require-logger: no ceac-logger found on DDS domain " +
                                 std::to_string(domain) + " within " +
                                 std::to_string(static_cast<int>(args_.connect_timeout_s)) +
                                 " s (start it first: ceac-logger --session-dir ...)");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  int run() {
    const auto deadline = Clock::now() + std::chrono::duration<double>(args_.connect_timeout_s);
    std::fprintf(stderr, "ceac session: waiting for ceac-task on DDS domain %d ...\n",
                 participant_.domain_id());
    while (!(commands_.matched() > 0 && states_in_.matched() > 0)) {
      if (util::stop_requested()) return 130;
      if (Clock::now() > deadline)
        throw std::runtime_error("no ceac-task found on DDS domain " +
                                 std::to_string(participant_.domain_id()) + " within " +
                                 std::to_string(static_cast<int>(args_.connect_timeout_s)) +
                                 " s (start it first: ceac-task --headless ...)");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (args_.sim) {
      // The simulated participant must see the first load command: wait for its heartbeat
      // (its participant discovered), then a moment for its readers to match.
      std::fprintf(stderr, "ceac session: waiting for ceac-sim (the simulated participant) ...\n");
      while (!sim_seen_) {
        if (util::stop_requested()) return 130;
        if (Clock::now() > deadline)
          throw std::runtime_error("--sim: no ceac-sim heartbeat on DDS domain " +
                                   std::to_string(participant_.domain_id()) +
                                   " (start the simulated participant first)");
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    if (const int rc = wait_for_recorders(deadline); rc != 0) return rc;
    const auto& trials = store_.trials();
    const size_t first = store_.first_unfinished();
    publish_event("session_start", "",
                  {{"participant", args_.participant},
                   {"stature_m", args_.stature_m},
                   {"arm_order", store_.arm_order()},
                   {"protocol", protocol_.name},
                   {"protocol_file", args_.protocol_file},
                   {"resumed", store_.resumed()},
                   {"trials_total", trials.size()},
                   {"trials_done", store_.count("done")},
                   {"next_trial", first < trials.size() ? trials[first].id : ""},
                   {"unattended", !keys_.interactive()}});
    std::fprintf(stderr, "ceac session %s: %s, %zu trials, arm order %s,%s, %s%s\n",
                 store_.session_id().c_str(), store_.resumed() ? "resumed" : "created",
                 trials.size(), store_.arm_order()[0].c_str(), store_.arm_order()[1].c_str(),
                 keys_.interactive() ? "operator keys: s start, a abort, r redo, k skip, q quit"
                                     : "unattended",
                 first < trials.size() ? (", next " + trials[first].id).c_str() : ", all done");
    started_ = Clock::now();

    std::string status = "complete";
    std::optional<size_t> last_run;
    for (size_t i = first; i < trials.size(); ++i) {
      if (proto::is_finished(store_.progress(trials[i].id).status)) continue;
      TrialResult r;
      for (;;) {  // interactive: the same trial again after an abort / a redo
        if (keys_.interactive()) {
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
        if (r.outcome == Outcome::kAborted && keys_.interactive()) continue;
        break;
      }
      if (r.outcome == Outcome::kQuit) {
        status = "quit";
        break;
      }
      if (r.outcome == Outcome::kInterrupted || util::stop_requested()) {
        status = "interrupted";
        break;
      }
      if (r.outcome == Outcome::kFinished) last_run = i;
    }
    const size_t next = store_.first_unfinished();
    if (status == "complete" && next < trials.size()) status = "incomplete";
    publish_event("session_end", "",
                  {{"participant", args_.participant},
                   {"status", status},
                   {"trials_total", trials.size()},
                   {"trials_done", store_.count("done")},
                   {"trials_skipped", store_.count("skipped")},
                   {"next_trial", next < trials.size() ? trials[next].id : ""}});
    // Reliable delivery of the last events before the participant goes away.
    events_.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    std::fprintf(
        stderr,
        "ceac session %s: %s - %zu done, %zu skipped, %zu aborted/pending of %zu; %s in %s\n",
        store_.session_id().c_str(), status.c_str(), store_.count("done"), store_.count("skipped"),
        trials.size() - store_.count("done") - store_.count("skipped"), trials.size(),
        (store_.directory() + "/progress.json").c_str(), hms(seconds_since(started_)).c_str());
    if (status == "complete") return 0;
    if (status == "incomplete") return 2;
    if (status == "quit") return 3;
    return 130;
  }

 private:
  static double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }

  std::string describe(const proto::Trial& t) const {
    std::string d = t.arm + " " + t.block;
    if (t.block == "training") d += " " + t.task;
    if (!t.size.empty()) d += " " + t.size;
    if (!t.speed.empty()) d += " " + t.speed;
    return d + " #" + std::to_string(t.repetition);
  }

  size_t position(size_t index) const { return index + 1; }

  // Waits for an operator key before a trial; 0 if interrupted.
  char prompt(size_t index, bool can_redo) {
    const auto& t = store_.trials()[index];
    std::fprintf(stderr, "[%zu/%zu] next: %s (%s)  -- s start, k skip, %sq quit\n", position(index),
                 store_.trials().size(), t.id.c_str(), describe(t).c_str(),
                 can_redo ? "r redo previous, " : "");
    for (;;) {
      if (util::stop_requested()) return 0;
      const char key = keys_.poll_key(100);
      if (key == 's' || key == 'k' || key == 'q' || (key == 'r' && can_redo)) return key;
    }
  }

  TrialResult skip(const proto::Trial& t) {
    std::string reason = keys_.read_line("skip " + t.id + " - reason: ");
    if (reason.empty()) reason = "skipped by the operator";
    store_.mark(t.id, "skipped", reason);
    json d = detail(t);
    d["reason"] = reason;
    publish_event("trial_skip", t.id, d);
    std::fprintf(stderr, "  skipped %s: %s\n", t.id.c_str(), reason.c_str());
    return {Outcome::kSkipped, -1, reason};
  }

  json detail(const proto::Trial& t) const {
    json d = proto::trial_json(t, args_.participant);
    d["attempt"] = store_.progress(t.id).attempts;
    return d;
  }

  void publish_event(const std::string& kind, const std::string& trial_id, const json& d) {
    msg::SessionEvent e;
    e.session_id(store_.session_id());
    e.time_ns(util::wall_ns());
    e.kind(kind);
    e.trial_id(trial_id);
    e.detail(d.dump());
    events_.write(e);
  }

  uint64_t command(const std::string& action, const proto::Trial& t) {
    msg::TaskCommand c;
    c.request_id(++request_);
    c.action(action);
    c.trial_id(t.id);
    if (action == "load") {
      c.task(t.task);
      c.path(t.file);
      c.speed(t.task == "drawing" ? t.speed : "");
      c.zone_feedback(t.zone_feedback);
    }
    commands_.write(c);
    return request_;
  }

  // The state answering request `id` (its event: loaded / started / rejected / ...), or nullopt.
  std::optional<msg::TaskState> answer(uint64_t id, double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      auto s = states_.pop(50);
      if (s && s->request_id() == id && !s->event().empty()) return s;
      if (s && s->request_id() == id && s->phase() == msg::TASK_WAITING) return s;  // drawing start
    }
    return std::nullopt;
  }

  // Sets the arm condition's controller before its first trial.
  void set_arm(const std::string& arm) {
    if (arm == current_arm_) return;
    const auto& c = proto::controller_for(protocol_, arm);
    msg::ControllerParameters p;
    p.request_id(++request_);
    p.mode(c.mode);
    p.deadzone_deg(c.deadzone_deg);
    p.cutoff_hz(c.cutoff_hz);
    p.gain_per_s(c.gain_per_s);
    {
      std::lock_guard<std::mutex> lock(controller_mutex_);
      awaited_parameters_ = request_;
      parameters_seen_ = false;
    }
    parameters_.write(p);
    std::fprintf(
        stderr,
        "arm condition %s: controller mode %s (zeta %.3g deg, f_c %.3g Hz, lambda %.3g /s)\n",
        arm.c_str(), c.mode.c_str(), c.deadzone_deg, c.cutoff_hz, c.gain_per_s);
    // A running controller echoes the request id; without one the request waits (transient local).
    if (controller_in_.matched() > 0) {
      const auto end = Clock::now() + std::chrono::seconds(3);
      while (Clock::now() < end) {
        {
          std::lock_guard<std::mutex> lock(controller_mutex_);
          if (parameters_seen_) {
            if (!parameters_accepted_)
              throw std::runtime_error("the controller refused the parameters of the " + arm +
                                       " condition: " + parameters_message_);
            break;
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    current_arm_ = arm;
  }

  // Abort whatever the task server runs; true once it answered.
  void abort_on_server(const proto::Trial& t) {
    const uint64_t id = command("abort", t);
    answer(id, 3.0);
  }

  bool load(const proto::Trial& t) {
    uint64_t id = command("load", t);
    auto s = answer(id, 5.0);
    if (s && s->event() == "rejected") {
      // Most likely a trial left running by a killed run of the session: abort it and retry.
      abort_on_server(t);
      id = command("load", t);
      s = answer(id, 5.0);
    }
    return s && s->event() == "loaded";
  }

  // --sim: an operator starts a trial once the participant is in place. The simulated one first
  // finishes its return from the previous trial, then places itself at the new start and says so
  // in its heartbeat ("ready <trial id>", published on change). Without this wait the recorded
  // trial would begin with that return and placement. Not ready in time: warn and start anyway.
  void wait_until_participant_placed(const proto::Trial& t, double timeout_s = 10.0) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    uint64_t seen_at_load;
    {
      std::lock_guard<std::mutex> lock(sim_mutex_);
      seen_at_load = sim_heartbeats_;
    }
    const std::string ready = "ready " + t.id;
    while (Clock::now() < deadline && !util::stop_requested()) {
      {
        std::lock_guard<std::mutex> lock(sim_mutex_);
        // A heartbeat sent after the load (an earlier attempt of this trial may have said it too).
        if (sim_heartbeats_ > seen_at_load && sim_detail_.size() >= ready.size() &&
            sim_detail_.compare(sim_detail_.size() - ready.size(), ready.size(), ready) == 0)
          return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!util::stop_requested())
      std::fprintf(stderr, "  warning: ceac-sim not placed for %s after %.0f s; starting anyway\n",
                   t.id.c_str(), timeout_s);
  }

  TrialResult end_aborted(const proto::Trial& t, const std::string& reason, Outcome outcome) {
    store_.mark(t.id, "aborted", reason);
    json d = detail(t);
    d["reason"] = reason;
    publish_event("trial_abort", t.id, d);
    std::fprintf(stderr, "  aborted %s: %s\n", t.id.c_str(), reason.c_str());
    return {outcome, -1, reason};
  }

  TrialResult run_trial(size_t index) {
    const proto::Trial& t = store_.trials()[index];
    set_arm(t.arm);
    store_.begin_attempt(t.id);
    std::fprintf(stderr, "[%zu/%zu] %s (%s), attempt %d, session %s\n", position(index),
                 store_.trials().size(), t.id.c_str(), describe(t).c_str(),
                 store_.progress(t.id).attempts, hms(seconds_since(started_)).c_str());
    // Announces the trial (with its arm) before the load, so that the performer - the simulated
    // participant switches arm on it - is placed for it with the right arm before trial_start.
    publish_event("trial_load", t.id, detail(t));
    if (!load(t)) return end_aborted(t, "ceac-task did not load " + t.file, Outcome::kAborted);
    if (args_.sim) wait_until_participant_placed(t);
    publish_event("trial_start", t.id, detail(t));
    const auto trial_begin = Clock::now();
    const bool timed = t.duration_s > 0;
    const double limit_s = timed ? t.duration_s + 30.0 : timeout_s_;
    int laps = 0;
    double lap_time_sum_s = 0;
    for (bool reload = false;; reload = true) {  // timed practice: one lap after another
      if (reload && !load(t))
        return end_aborted(t, "ceac-task did not reload " + t.file, Outcome::kAborted);
      const uint64_t start = command("start", t);
      const auto started = answer(start, 5.0);
      if (!started || started->event() == "rejected")
        return end_aborted(t, "ceac-task did not start the trial", Outcome::kAborted);
      auto last_report = Clock::now();
      for (;;) {
        if (util::stop_requested()) {
          abort_on_server(t);
          return end_aborted(t, "interrupted", Outcome::kInterrupted);
        }
        const char key = keys_.interactive() ? keys_.poll_key(0) : 0;
        if (key == 'a' || key == 'q' || key == 'k') {
          abort_on_server(t);
          if (key == 'k') return skip(t);
          return end_aborted(t, key == 'a' ? "aborted by the operator" : "operator quit",
                             key == 'a' ? Outcome::kAborted : Outcome::kQuit);
        }
        const double in_trial_s = seconds_since(trial_begin);
        if (timed && in_trial_s >= t.duration_s) {
          abort_on_server(t);  // ends the current lap; the practice time is what counts
          return finish(t, in_trial_s, laps, lap_time_sum_s);
        }
        if (in_trial_s > limit_s) {
          abort_on_server(t);
          std::string why = "timeout after " + std::to_string(static_cast<int>(limit_s)) + " s";
          if (args_.sim && !sim_seen_) why += " (no ceac-sim heartbeat seen: is ceac-sim running?)";
          return end_aborted(t, why, Outcome::kAborted);
        }
        if (seconds_since(last_report) > 10.0) {
          std::fprintf(stderr, "  ... %s running %.0f s\n", t.id.c_str(), in_trial_s);
          last_report = Clock::now();
        }
        auto s = states_.pop(keys_.interactive() ? 20 : 50);
        if (!s || s->trial_id() != t.id) continue;
        if (s->event() == "finished") {
          if (!timed) return finish(t, s->elapsed_s(), 0, 0);
          ++laps;
          lap_time_sum_s += s->elapsed_s();
          break;  // next lap
        }
        if (s->event() == "aborted")  // not ours: our own aborts return above
          return end_aborted(t, "aborted on the task server", Outcome::kAborted);
      }
    }
  }

  TrialResult finish(const proto::Trial& t, double completion_s, int laps, double lap_sum_s) {
    store_.mark(t.id, "done", "", completion_s);
    json d = detail(t);
    d["completion_time_s"] = completion_s;
    d["result"] = "finished";
    if (t.duration_s > 0) {
      d["laps"] = laps;
      d["mean_lap_s"] = laps > 0 ? lap_sum_s / laps : 0.0;
    }
    publish_event("trial_end", t.id, d);
    std::fprintf(stderr, "  finished %s in %.2f s%s\n", t.id.c_str(), completion_s,
                 t.duration_s > 0 ? (" (" + std::to_string(laps) + " laps)").c_str() : "");
    return {Outcome::kFinished, completion_s, ""};
  }

  const SessionArgs& args_;
  const proto::Protocol& protocol_;
  proto::SessionStore& store_;
  Keyboard& keys_;
  const dds::Participant& participant_;
  dds::Writer<dds::TaskCommandTopic> commands_;
  dds::Writer<dds::SessionEventTopic> events_;
  dds::Writer<dds::ControllerParametersTopic> parameters_;
  StateQueue states_;
  dds::Reader<dds::TaskStateTopic> states_in_;
  std::mutex controller_mutex_;
  uint64_t awaited_parameters_ = 0;
  bool parameters_seen_ = false;
  bool parameters_accepted_ = false;
  std::string parameters_message_;
  dds::Reader<dds::ControllerStateTopic> controller_in_;
  std::atomic<bool> sim_seen_{false};
  std::mutex sim_mutex_;
  std::string sim_detail_;       // the latest ceac-sim heartbeat detail ("<phase> [trial id]")
  uint64_t sim_heartbeats_ = 0;  // ceac-sim heartbeats received
  dds::Reader<dds::HeartbeatTopic> health_in_;
  uint64_t request_ = 0;
  double timeout_s_ = 180;
  std::string current_arm_;
  Clock::time_point started_ = Clock::now();
};

}  // namespace

void add_session_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<SessionArgs>();
  CLI::App* cmd = app.add_subcommand(
      "session", "Run (or resume) a participant's protocol session through ceac-task");
  cmd->add_option("--protocol", args->protocol_file, "Protocol file (YAML, docs/protocol.md)")
      ->required();
  cmd->add_option("--participant", args->participant, "Participant id, e.g. P07")->required();
  cmd->add_option("--stature", args->stature_m, "Participant stature (m)")
      ->required()
      ->check(CLI::Range(0.5, 2.5));
  cmd->add_option("--arm-order", args->arm_order,
                  "natural,prosthesis or prosthesis,natural (default: the protocol's rule)");
  cmd->add_option("--sessions", args->sessions_root, "Sessions root directory")
      ->capture_default_str();
  cmd->add_option("--session-id", args->session_id,
                  "Session id (default <participant>-<protocol name>)");
  dds::add_dds_flags(*cmd, args->dds);
  cmd->add_flag("--sim", args->sim,
                "Unattended: the simulated participant (ceac-sim) performs every trial");
  cmd->add_option("--trial-timeout", args->trial_timeout_s,
                  "Abort a trial not finished after S s (default: the protocol's trial_timeout_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--connect-timeout", args->connect_timeout_s,
                  "Give up if ceac-task (or, with --require-logger, ceac-logger) is not found "
                  "within S s")
      ->capture_default_str();
  cmd->add_flag("--require-logger", args->require_logger,
                "Start only once a ceac-logger records this session's commands (without it, a "
                "session with no logger on the domain runs unrecorded, with a warning)");
  cmd->callback([args, &run] {
    run = [args]() -> int {
      const proto::Protocol protocol = proto::load_protocol(args->protocol_file);
      std::ifstream in(args->protocol_file);
      std::stringstream text;
      text << in.rdbuf();
      proto::SessionRequest request;
      request.sessions_root = args->sessions_root;
      request.session_id = args->session_id;
      request.participant = args->participant;
      request.stature_m = args->stature_m;
      if (!args->arm_order.empty()) request.arm_order = proto::parse_arm_order(args->arm_order);
      request.protocol_file = args->protocol_file;
      request.protocol_text = text.str();
      proto::SessionStore store = proto::SessionStore::open(request, protocol);

      dds::ParticipantOptions participant_options = args->dds.participant("ceac-session");
      participant_options.track_discovery = true;  // wait_for_recorders()
      dds::Participant participant(participant_options);
      util::install_stop_handlers();
      Keyboard keys(!args->sim && isatty(STDIN_FILENO));
      Runner runner(*args, protocol, store, participant, keys);
      return runner.run();
    };
  });
}

}  // namespace ceac::cli
