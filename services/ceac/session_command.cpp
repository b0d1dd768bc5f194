// ceac session: runs a participant's protocol session (docs/protocol.md). Steps ceac-task through
// every trial (TaskCommand load -> start, waits for TaskState finished / aborted), marks trial
// start / end on ceac/session/events, sets the controller for each arm condition, and records
// progress after every trial so that an interrupted session resumes at its first unfinished trial.
// Operator keys on a terminal; with --sim (or stdin not a terminal) it runs unattended.
// The trial state machine is protocol::SessionRunner; this file wires it to the terminal (the
// Operator) and to DDS (the TaskServer and the SessionBus), and waits for the peers first.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "dds/service_options.hpp"
#include "protocol/protocol.hpp"
#include "protocol/session_runner.hpp"
#include "protocol/session_store.hpp"
#include "protocol/workload.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/inbound_queue.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
namespace proto = ceac::protocol;
using contracts::SessionEventKind;
using contracts::TaskAction;
using contracts::TaskEvent;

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
    return ::read(STDIN_FILENO, &c, 1) == 1 ? c : '\0';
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
  /// An answer typed by the operator (echoed, line editing on), waiting for Enter; nullopt on
  /// Ctrl-C or the end of the input. Polls, so that Ctrl-C ends the wait (a blocking read would
  /// restart after the signal).
  std::optional<std::string> ask_line(const std::string& prompt) {
    if (interactive_) cooked();  // before the prompt: what is typed after it is a line
    std::fprintf(stderr, "%s", prompt.c_str());
    std::fflush(stderr);
    if (!interactive_) return std::nullopt;
    std::string line;
    std::optional<std::string> result;
    for (;;) {
      if (util::stop_requested()) break;
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char c = 0;
      if (::read(STDIN_FILENO, &c, 1) != 1) break;  // end of the input
      if (c == '\n') {
        result = line;
        break;
      }
      line += c;
    }
    raw();
    return result;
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

/// The operator on a terminal: raw keys, messages on stderr, Ctrl-C.
class TerminalOperator : public proto::Operator {
 public:
  explicit TerminalOperator(Keyboard& keys) : keys_(keys) {}
  bool interactive() const override { return keys_.interactive(); }
  char poll_key(double timeout_s) override {
    return keys_.poll_key(static_cast<int>(std::lround(timeout_s * 1000)));
  }
  std::string read_line(const std::string& prompt) override { return keys_.read_line(prompt); }
  std::optional<std::string> ask(const std::string& prompt) override {
    return keys_.ask_line(prompt);
  }
  void message(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
  bool interrupted() override { return util::stop_requested(); }

 private:
  Keyboard& keys_;
};

/// ceac-task over DDS: TaskCommand out, TaskState in (handed from the DDS thread in order).
class DdsTaskServer : public proto::TaskServer {
 public:
  explicit DdsTaskServer(dds::Participant& participant)
      : commands_(participant),
        states_(1024, &bell_),
        states_in_(participant, [this](const msg::TaskState& s,
                                       const dds::fdds::SampleInfo&) { states_.push(s); }),
        health_in_(participant, [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
          if (h.service() != "ceac-task") return;
          stopping_ = h.status() == msg::SERVICE_STOPPING;
          last_heard_ns_ = util::monotonic_ns();
        }) {
    batch_.reserve(states_.capacity());
  }
  bool matched() const { return commands_.matched() > 0 && states_in_.matched() > 0; }
  int32_t command_readers_matched() const { return commands_.matched(); }

  void load(uint64_t request_id, const proto::Trial& t) override {
    command(request_id, TaskAction::kLoad, t);
  }
  void start(uint64_t request_id, const proto::Trial& t) override {
    command(request_id, TaskAction::kStart, t);
  }
  void abort(uint64_t request_id, const proto::Trial& t) override {
    command(request_id, TaskAction::kAbort, t);
  }
  std::optional<proto::TaskReport> next_report(double timeout_s) override {
    if (next_ == batch_.size()) {
      batch_.clear();
      next_ = 0;
      if (states_.drain(batch_) == 0 && bell_.wait_for(std::chrono::duration<double>(timeout_s)))
        states_.drain(batch_);
      if (batch_.empty()) return std::nullopt;
    }
    const msg::TaskState& s = batch_[next_++];
    proto::TaskReport r;
    r.request_id = s.request_id();
    r.trial_id = s.trial_id();
    r.event = s.event();
    r.waiting_for_start = s.phase() == msg::TASK_WAITING;
    r.elapsed_s = s.elapsed_s();
    return r;
  }
  // ceac-task's heartbeat (2 Hz): silence, or its last STOPPING beat, means it is gone. Never
  // heard (an old ceac-task, or its heartbeat not matched): unknown, only the time-out applies.
  double silent_for_s() const override {
    const int64_t heard = last_heard_ns_;
    if (heard == 0) return 0.0;
    if (stopping_) return std::numeric_limits<double>::infinity();
    return util::ns_to_s(util::monotonic_ns() - heard);
  }

 private:
  void command(uint64_t request_id, TaskAction action, const proto::Trial& t) {
    msg::TaskCommand c;
    c.request_id(request_id);
    c.action(contracts::to_string(action));
    c.trial_id(t.id);
    if (action == TaskAction::kLoad) {
      c.task(t.task);
      c.path(t.file);
      c.speed(t.task == "drawing" ? t.speed : "");
      c.zone_feedback(t.zone_feedback);
    }
    commands_.write(c);
  }

  dds::Writer<dds::TaskCommandTopic> commands_;
  util::Doorbell bell_;
  util::InboundQueue<msg::TaskState> states_;
  std::vector<msg::TaskState> batch_;  // drained, not yet handed out (from next_)
  size_t next_ = 0;
  dds::Reader<dds::TaskStateTopic> states_in_;
  std::atomic<int64_t> last_heard_ns_{0};  // monotonic, of ceac-task's last heartbeat
  std::atomic<bool> stopping_{false};
  dds::Reader<dds::HeartbeatTopic> health_in_;
};

/// Session events, the controller's parameters and ceac-sim's heartbeat over DDS.
class DdsSessionBus : public proto::SessionBus {
 public:
  DdsSessionBus(dds::Participant& participant, std::string session_id)
      : session_id_(std::move(session_id)),
        events_(participant),
        parameters_(participant),
        controller_states_(64, &controller_bell_),
        controller_in_(participant,
                       [this](const msg::ControllerState& s, const dds::fdds::SampleInfo&) {
                         controller_states_.push(s);
                       }),
        sim_details_(64, &sim_bell_),
        health_in_(participant, [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
          if (h.service() != "ceac-sim") return;
          sim_seen_ = true;
          sim_details_.push(h.detail());
        }) {}

  void publish_event(const std::string& kind, const std::string& trial_id, const json& d) override {
    msg::SessionEvent e;
    e.session_id(session_id_);
    e.time_ns(util::wall_ns());
    e.kind(kind);
    e.trial_id(trial_id);
    e.detail(d.dump());
    events_.write(e);
  }

  util::Status set_controller(uint64_t request_id, const std::string&,
                              const proto::ControllerSettings& c) override {
    msg::ControllerParameters p;
    p.request_id(request_id);
    p.mode(c.mode);
    p.deadzone_deg(c.deadzone_deg);
    p.cutoff_hz(c.cutoff_hz);
    p.gain_per_s(c.gain_per_s);
    std::vector<msg::ControllerState> states;
    controller_states_.drain(states);  // older echoes answer older requests
    parameters_.write(p);
    // A running controller echoes the request id; without one the request waits (transient local).
    if (controller_in_.matched() == 0) return util::ok_status();
    const auto end = Clock::now() + std::chrono::seconds(3);
    while (Clock::now() < end) {
      states.clear();
      controller_states_.drain(states);
      for (const auto& s : states)
        if (s.parameters_request_id() == request_id)
          return s.parameters_accepted() ? util::ok_status()
                                         : util::error_status(s.parameters_message());
      controller_bell_.wait_for(std::chrono::milliseconds(20));
    }
    return util::ok_status();
  }

  // ceac-sim says "ready <trial id>" in its heartbeat (published on change) once it is placed.
  bool wait_participant_placed(const std::string& trial_id, double timeout_s) override {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    std::vector<std::string> details;
    sim_details_.drain(details);  // heard before the load (an earlier attempt may say it too)
    const std::string ready = "ready " + trial_id;
    while (Clock::now() < deadline && !util::stop_requested()) {
      details.clear();
      sim_details_.drain(details);
      for (const auto& d : details)
        if (d.size() >= ready.size() &&
            d.compare(d.size() - ready.size(), ready.size(), ready) == 0)
          return true;
      sim_bell_.wait_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  bool participant_seen() const override { return sim_seen_; }
  void flush() override {
    events_.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }

 private:
  std::string session_id_;
  dds::Writer<dds::SessionEventTopic> events_;
  dds::Writer<dds::ControllerParametersTopic> parameters_;
  util::Doorbell controller_bell_;
  util::InboundQueue<msg::ControllerState> controller_states_;
  dds::Reader<dds::ControllerStateTopic> controller_in_;
  std::atomic<bool> sim_seen_{false};
  util::Doorbell sim_bell_;
  util::InboundQueue<std::string> sim_details_;  // ceac-sim heartbeat details ("<phase> [id]")
  dds::Reader<dds::HeartbeatTopic> health_in_;
};

/// Before the first command: every reader of ceac/task/command discovered so far (the logger's
/// above all) must have matched this session's writer, for 250 ms on end (participants that
/// were already running are discovered in one burst), or the session's first commands would be
/// missing from the recording: the topic is volatile, and a reader that matches late never gets
/// what was written before. With --require-logger, a ceac-logger must be among them (up to
/// --connect-timeout, then an error). A discovered reader that never matches (incompatible QoS)
/// only delays the start by 3 s, with a warning. Returns 0, or 130 on Ctrl-C.
int wait_for_recorders(const SessionArgs& args, const dds::Participant& participant,
                       const DdsTaskServer& server, Clock::time_point deadline) {
  const int domain = participant.domain_id();
  if (args.require_logger)
    std::fprintf(stderr, "ceac session: waiting for ceac-logger on DDS domain %d ...\n", domain);
  constexpr auto kSettled = std::chrono::milliseconds(250);
  constexpr auto kUnmatchedGrace = std::chrono::seconds(3);
  std::optional<Clock::time_point> matched_since, logger_since;
  while (true) {
    const auto now = Clock::now();
    const auto readers = participant.remote_readers(dds::TaskCommandTopic::name);
    const bool logger = std::find(readers.begin(), readers.end(), "ceac-logger") != readers.end();
    const bool all_matched =
        server.command_readers_matched() >= static_cast<int32_t>(readers.size());
    const bool logger_ok = logger || !args.require_logger;
    matched_since = all_matched ? matched_since.value_or(now) : std::optional<Clock::time_point>{};
    logger_since = logger_ok ? logger_since.value_or(now) : std::optional<Clock::time_point>{};
    const bool settled = matched_since && now - *matched_since >= kSettled;
    const bool give_up_matching = logger_since && now - *logger_since >= kUnmatchedGrace;
    if (logger_ok && (settled || give_up_matching)) {
      if (!settled)
        std::fprintf(stderr,
                     "ceac session: warning: %zu readers of ceac/task/command discovered, %d "
                     "matched (incompatible QoS?); starting anyway\n",
                     readers.size(), server.command_readers_matched());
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
                               std::to_string(static_cast<int>(args.connect_timeout_s)) +
                               " s (start it first: ceac-logger --session-dir ...)");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

/// Waits for ceac-task (and with --sim ceac-sim, and the recorders). 0, or 130 on Ctrl-C.
int wait_for_peers(const SessionArgs& args, const dds::Participant& participant,
                   const DdsTaskServer& server, const DdsSessionBus& bus) {
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(args.connect_timeout_s));
  std::fprintf(stderr, "ceac session: waiting for ceac-task on DDS domain %d ...\n",
               participant.domain_id());
  while (!server.matched()) {
    if (util::stop_requested()) return 130;
    if (Clock::now() > deadline)
      throw std::runtime_error("no ceac-task found on DDS domain " +
                               std::to_string(participant.domain_id()) + " within " +
                               std::to_string(static_cast<int>(args.connect_timeout_s)) +
                               " s (start it first: ceac-task --headless ...)");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (args.sim) {
    // The simulated participant must see the first load command: wait for its heartbeat
    // (its participant discovered), then a moment for its readers to match.
    std::fprintf(stderr, "ceac session: waiting for ceac-sim (the simulated participant) ...\n");
    while (!bus.participant_seen()) {
      if (util::stop_requested()) return 130;
      if (Clock::now() > deadline)
        throw std::runtime_error("--sim: no ceac-sim heartbeat on DDS domain " +
                                 std::to_string(participant.domain_id()) +
                                 " (start the simulated participant first)");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  return wait_for_recorders(args, participant, server, deadline);
}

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
      ->check(util::finite_in(0.5, 2.5));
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
      ->check(util::finite_positive(86400.0));
  cmd->add_option("--connect-timeout", args->connect_timeout_s,
                  "Give up if ceac-task (or, with --require-logger, ceac-logger) is not found "
                  "within S s")
      ->check(util::finite_positive(3600.0))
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
      TerminalOperator op(keys);
      DdsTaskServer server(participant);
      DdsSessionBus bus(participant, store.session_id());
      // Every trial finished: nothing for a task server, a participant or a logger to do (only
      // missing questionnaires, on this terminal). docs/protocol.md: "exits 0 at once"; it used
      // to wait for ceac-task and exit 1 without one.
      const bool all_finished = store.first_unfinished() == store.trials().size();
      if (!all_finished) {
        if (const int rc = wait_for_peers(*args, participant, server, bus); rc != 0) return rc;
      }

      proto::RunnerOptions options;
      options.participant = args->participant;
      options.stature_m = args->stature_m;
      options.protocol_file = args->protocol_file;
      options.sim = args->sim;
      options.trial_timeout_s = args->trial_timeout_s;
      // Request ids unique across runs of the session: stale states of a killed run never match.
      options.first_request_id = static_cast<uint64_t>(util::wall_ns() / 1000);
      // The protocol's NASA-TLX after each arm condition, on this terminal (docs/protocol.md).
      std::optional<proto::WorkloadSurvey> survey;
      if (protocol.workload_tlx) {
        survey.emplace(protocol, store, op, args->participant);
        options.after_arm_condition = [&survey](const std::string& arm) {
          return survey->after_condition(arm);
        };
      }
      proto::SessionRunner runner(protocol, store, server, bus, op, options);
      return proto::exit_code(runner.run());
    };
  });
}

}  // namespace ceac::cli
