// protocol::SessionRunner in-process: a fake task server, a scripted operator and a fake bus on
// one fake clock (the runner's only waits are calls into them, which advance the clock). Each
// operator action, a trial time-out, a task server that never answers, rejected loads, an
// interrupt, timed practice laps and a refused controller.
#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "protocol/session_runner.hpp"
#include "protocol/tlx.hpp"
#include "protocol/workload.hpp"
#include "support.hpp"
#include "util/clock.hpp"

namespace proto = ceac::protocol;
using nlohmann::json;

namespace {

struct FakeClock {
  int64_t now_ns = 1'000'000'000;
  double now_s() const { return ceac::util::ns_to_s(now_ns); }
  void advance(double s) { now_ns += ceac::util::s_to_ns(s); }
};

struct Command {
  std::string action;
  uint64_t request_id;
  std::string trial_id;
};

/// ceac-task as the runner sees it. Answers load / start / abort at once; a started trial finishes
/// `finish_after_s` later (never if < 0). Each behaviour can be switched off.
class FakeTaskServer : public proto::TaskServer {
 public:
  explicit FakeTaskServer(FakeClock& clock) : clock_(clock) {}

  bool answer_loads = true;
  bool answer_starts = true;
  int reject_loads = 0;         // the next N loads are rejected
  double finish_after_s = 2.0;  // a started trial's completion time; < 0: never finishes
  std::vector<Command> commands;

  double silent_after_s = -1;  // >= 0: the server's heartbeat stops this long into a trial
  bool said_stopping = false;  // its last heartbeat said STOPPING

  bool running() const { return running_; }
  double silent_for_s() const override {
    if (said_stopping && running_) return std::numeric_limits<double>::infinity();
    if (silent_after_s < 0 || !running_) return 0.0;
    return std::max(0.0, clock_.now_s() - started_s_ - silent_after_s);
  }
  size_t count(const std::string& action) const {
    size_t n = 0;
    for (const auto& c : commands) n += c.action == action;
    return n;
  }

  void load(uint64_t id, const proto::Trial& t) override {
    commands.push_back({"load", id, t.id});
    if (!answer_loads) return;
    if (reject_loads > 0) {
      --reject_loads;
      report(id, t.id, "rejected");
      return;
    }
    report(id, t.id, "loaded");
  }
  void start(uint64_t id, const proto::Trial& t) override {
    commands.push_back({"start", id, t.id});
    if (!answer_starts) return;
    report(id, t.id, "started");
    running_ = true;
    started_s_ = clock_.now_s();
    trial_ = t.id;
    start_id_ = id;
  }
  void abort(uint64_t id, const proto::Trial& t) override {
    commands.push_back({"abort", id, t.id});
    running_ = false;
    report(id, t.id, "aborted");
  }
  std::optional<proto::TaskReport> next_report(double timeout_s) override {
    if (reports_.empty() && running_ && finish_after_s >= 0) {
      const double due_s = started_s_ + finish_after_s;
      if (clock_.now_s() + timeout_s >= due_s) {
        clock_.advance(std::max(0.0, due_s - clock_.now_s()));
        running_ = false;
        proto::TaskReport r;
        r.request_id = start_id_;
        r.trial_id = trial_;
        r.event = "finished";
        r.elapsed_s = finish_after_s;
        return r;
      }
    }
    if (reports_.empty()) {
      clock_.advance(timeout_s);
      return std::nullopt;
    }
    proto::TaskReport r = reports_.front();
    reports_.pop_front();
    return r;
  }

 private:
  void report(uint64_t id, const std::string& trial, const std::string& event) {
    proto::TaskReport r;
    r.request_id = id;
    r.trial_id = trial;
    r.event = event;
    reports_.push_back(r);
  }
  FakeClock& clock_;
  std::deque<proto::TaskReport> reports_;
  bool running_ = false;
  double started_s_ = 0;
  std::string trial_;
  uint64_t start_id_ = 0;
};

struct Event {
  std::string kind, trial_id;
  json detail;
};

class FakeBus : public proto::SessionBus {
 public:
  std::vector<Event> events;
  std::vector<std::pair<std::string, proto::ControllerSettings>> controllers;
  ceac::util::Status controller_answer;
  bool placed = true;
  int placement_waits = 0;
  int flushes = 0;

  void publish_event(const std::string& kind, const std::string& trial_id,
                     const json& detail) override {
    events.push_back({kind, trial_id, detail});
  }
  ceac::util::Status set_controller(uint64_t, const std::string& arm,
                                    const proto::ControllerSettings& s) override {
    controllers.emplace_back(arm, s);
    return controller_answer;
  }
  bool wait_participant_placed(const std::string&, double) override {
    ++placement_waits;
    return placed;
  }
  bool participant_seen() const override { return true; }
  void flush() override { ++flushes; }

  std::vector<std::string> kinds(const std::string& trial) const {
    std::vector<std::string> k;
    for (const auto& e : events)
      if (e.trial_id == trial) k.push_back(e.kind);
    return k;
  }
  const Event* last(const std::string& kind) const {
    for (auto it = events.rbegin(); it != events.rend(); ++it)
      if (it->kind == kind) return &*it;
    return nullptr;
  }
};

/// Keys pressed in order, each once its condition holds (none: at once). Without a pressable
/// key, a poll waits out its time-out on the fake clock. An exhausted script interrupts the
/// session after an hour of fake time, so that a wrong runner fails instead of hanging.
class ScriptedOperator : public proto::Operator {
 public:
  ScriptedOperator(FakeClock& clock, bool interactive) : clock_(clock), interactive_(interactive) {}
  struct Key {
    char key;
    std::function<bool()> when;
  };
  std::deque<Key> keys;
  std::deque<std::string> lines;
  std::deque<std::string> answers;  // questionnaire lines (ask), e.g. the NASA-TLX
  std::vector<std::string> messages;
  std::function<bool()> interrupt_when;

  bool interactive() const override { return interactive_; }
  char poll_key(double timeout_s) override {
    if (!keys.empty() && (!keys.front().when || keys.front().when())) {
      const char k = keys.front().key;
      keys.pop_front();
      return k;
    }
    clock_.advance(timeout_s);
    return 0;
  }
  std::string read_line(const std::string& prompt) override {
    messages.push_back(prompt);
    if (lines.empty()) return "";
    std::string l = lines.front();
    lines.pop_front();
    return l;
  }
  std::optional<std::string> ask(const std::string& prompt) override {
    messages.push_back(prompt);
    if (answers.empty()) return std::nullopt;
    std::string l = answers.front();
    answers.pop_front();
    return l;
  }
  void message(const std::string& text) override { messages.push_back(text); }
  bool interrupted() override {
    if (interrupt_when && interrupt_when()) return true;
    if (keys.empty() && !exhausted_at_s_) exhausted_at_s_ = clock_.now_s();
    return exhausted_at_s_ && clock_.now_s() - *exhausted_at_s_ > 3600;
  }
  bool said(const std::string& part) const {
    for (const auto& m : messages)
      if (m.find(part) != std::string::npos) return true;
    return false;
  }

 private:
  FakeClock& clock_;
  bool interactive_;
  std::optional<double> exhausted_at_s_;
};

const char* kSquare = "x,y\n0,-0.05\n0.05,-0.05\n0.05,0.05\n-0.05,0.05\n-0.05,-0.05\n0,-0.05\n";

/// Prosthesis first, then natural; each arm: `reps` small-square drawing trials at FAST.
std::string protocol_yaml(const std::string& root, int reps, const std::string& more = "") {
  return "name: unit\nroot: " + root +
         "\narms: {order: fixed, first: [prosthesis, natural]}\n"
         "controller:\n  prosthesis: {mode: ceac, deadzone_deg: 2, cutoff_hz: 0.1, gain_per_s: 3}\n"
         "drawing:\n  sizes:\n    - {size: small, path: square.csv}\n  speeds: [FAST]\n"
         "  repetitions: " +
         std::to_string(reps) + "\ntrial_timeout_s: 60\n" + more;
}

class SessionRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override { ceac::test::write_file(dir_.file("square.csv"), kSquare); }

  /// Opens the session (of `yaml`) and runs it with `interactive` operator keys.
  proto::SessionStatus run(bool interactive, const std::string& yaml, bool sim = false) {
    protocol_ = proto::parse_protocol(yaml, "unit.yaml", dir_.path().string());
    proto::SessionRequest request;
    request.sessions_root = dir_.file("sessions");
    request.participant = "P07";
    request.stature_m = 1.8;
    request.protocol_file = "unit.yaml";
    request.protocol_text = yaml;
    // Each run is a new run of the command: the previous one has ended (and released the
    // session's lock) before this one opens it.
    store_.reset();
    store_.emplace(proto::SessionStore::open(request, protocol_));
    op_.emplace(clock_, interactive);
    script(*op_);
    proto::RunnerOptions options;
    options.participant = "P07";
    options.stature_m = 1.8;
    options.sim = sim;
    options.first_request_id = 100;
    options.now_ns = [this] { return clock_.now_ns; };
    options.after_arm_condition = after_arm;
    // A protocol with `workload: {tlx: true}`: the NASA-TLX as `ceac session` asks it.
    std::optional<proto::WorkloadSurvey> survey;
    if (protocol_.workload_tlx) {
      survey.emplace(protocol_, *store_, *op_, "P07");
      options.after_arm_condition = [&survey](const std::string& arm) {
        return survey->after_condition(arm);
      };
    }
    proto::SessionRunner runner(protocol_, *store_, server_, bus_, *op_, options);
    return runner.run();
  }
  std::function<void(ScriptedOperator&)> script = [](ScriptedOperator&) {};
  std::function<bool(const std::string&)> after_arm;  // the NASA-TLX hook (issue 20)
  // Key conditions: a key typed during a trial is read by the trial (as on a terminal).
  std::function<bool()> running() {
    return [this] { return server_.running(); };
  }
  std::function<bool()> at_prompt() {
    return [this] { return !server_.running(); };
  }
  const proto::TrialProgress& progress(const std::string& id) { return store_->progress(id); }

  ceac::test::TempDir dir_;
  FakeClock clock_;
  FakeTaskServer server_{clock_};
  FakeBus bus_;
  proto::Protocol protocol_;
  std::optional<proto::SessionStore> store_;
  std::optional<ScriptedOperator> op_;
};

const std::string kP1 = "prosthesis-drawing-small-FAST-1", kP2 = "prosthesis-drawing-small-FAST-2",
                  kN1 = "natural-drawing-small-FAST-1", kN2 = "natural-drawing-small-FAST-2";

TEST_F(SessionRunnerTest, UnattendedRunsEveryTrialInOrderAndSetsEachArmsController) {
  const auto status = run(false, protocol_yaml(dir_.path().string(), 2));
  EXPECT_EQ(status, proto::SessionStatus::kComplete);
  EXPECT_EQ(proto::exit_code(status), 0);
  ASSERT_GE(bus_.events.size(), 2u);
  EXPECT_EQ(bus_.events.front().kind, "session_start");
  EXPECT_EQ(bus_.events.front().detail["trials_total"], 4);
  EXPECT_EQ(bus_.events.front().detail["unattended"], true);
  EXPECT_EQ(bus_.events.back().kind, "session_end");
  EXPECT_EQ(bus_.events.back().detail["status"], "complete");
  EXPECT_EQ(bus_.events.back().detail["trials_done"], 4);
  EXPECT_EQ(bus_.flushes, 1);
  for (const auto& id : {kP1, kP2, kN1, kN2}) {
    EXPECT_EQ(bus_.kinds(id), (std::vector<std::string>{"trial_load", "trial_start", "trial_end"}))
        << id;
    EXPECT_EQ(progress(id).status, "done");
    EXPECT_EQ(progress(id).attempts, 1);
  }
  EXPECT_DOUBLE_EQ(bus_.last("trial_end")->detail["completion_time_s"].get<double>(), 2.0);
  // One parameter request per arm condition, before its first trial.
  ASSERT_EQ(bus_.controllers.size(), 2u);
  EXPECT_EQ(bus_.controllers[0].first, "prosthesis");
  EXPECT_EQ(bus_.controllers[0].second.mode, "ceac");
  EXPECT_EQ(bus_.controllers[1].first, "natural");
  EXPECT_EQ(bus_.controllers[1].second.mode, "locked");
  // Request ids continue from first_request_id and never repeat.
  std::map<uint64_t, int> ids;
  for (const auto& c : server_.commands) EXPECT_GT(c.request_id, 100u), ++ids[c.request_id];
  for (const auto& [id, n] : ids) EXPECT_EQ(n, 1) << id;
  EXPECT_EQ(server_.count("load"), 4u);
  EXPECT_EQ(server_.count("start"), 4u);
  EXPECT_EQ(server_.count("abort"), 0u);
  EXPECT_EQ(bus_.placement_waits, 0);  // not --sim
}

TEST_F(SessionRunnerTest, ResumedSessionStartsAtItsFirstUnfinishedTrial) {
  const std::string yaml = protocol_yaml(dir_.path().string(), 2);
  server_.finish_after_s = -1;  // first run: nothing finishes, every trial times out
  ASSERT_EQ(run(false, yaml), proto::SessionStatus::kIncomplete);
  // Again with a finishing server: the aborted trials run; a third time: nothing is left.
  server_.finish_after_s = 1.0;
  bus_.events.clear();
  ASSERT_EQ(run(false, yaml), proto::SessionStatus::kComplete);
  EXPECT_EQ(bus_.events.front().detail["resumed"], true);
  bus_.events.clear();
  ASSERT_EQ(run(false, yaml), proto::SessionStatus::kComplete);
  EXPECT_EQ(bus_.events.size(), 2u);  // session_start, session_end: nothing left to run
  EXPECT_TRUE(op_->said("all done"));
}

TEST_F(SessionRunnerTest, OperatorStartsAndAbortsThenTheSameTrialIsOfferedAgain) {
  server_.finish_after_s = 30;
  script = [this](ScriptedOperator& op) {
    op.keys.push_back({'s', {}});
    op.keys.push_back({'a', running()});
    op.keys.push_back({'s', {}});           // the same trial again: finishes
    op.keys.push_back({'q', at_prompt()});  // at the prompt of the next one
  };
  const auto status = run(true, protocol_yaml(dir_.path().string(), 2));
  EXPECT_EQ(status, proto::SessionStatus::kQuit);
  EXPECT_EQ(proto::exit_code(status), 3);
  EXPECT_EQ(bus_.kinds(kP1), (std::vector<std::string>{"trial_load", "trial_start", "trial_abort",
                                                       "trial_load", "trial_start", "trial_end"}));
  EXPECT_EQ(progress(kP1).status, "done");
  EXPECT_EQ(progress(kP1).attempts, 2);
  EXPECT_EQ(bus_.events[3].detail["reason"], "aborted by the operator");
  EXPECT_EQ(server_.count("abort"), 1u);  // the operator's abort reached the task server
  EXPECT_TRUE(bus_.kinds(kP2).empty());
  EXPECT_EQ(bus_.last("session_end")->detail["status"], "quit");
  EXPECT_TRUE(op_->said("operator keys: s start"));
}

TEST_F(SessionRunnerTest, RedoRunsThePreviousTrialAgainThenOffersTheNextOne) {
  script = [this](ScriptedOperator& op) {
    op.keys.push_back({'r', {}});  // no previous trial yet: ignored at the first prompt
    op.keys.push_back({'s', {}});
    op.keys.push_back({'r', at_prompt()});  // redo P1
    op.keys.push_back({'s', at_prompt()});  // then P2
    op.keys.push_back({'q', at_prompt()});
  };
  EXPECT_EQ(run(true, protocol_yaml(dir_.path().string(), 2)), proto::SessionStatus::kQuit);
  EXPECT_EQ(bus_.kinds(kP1), (std::vector<std::string>{"trial_load", "trial_start", "trial_end",
                                                       "trial_load", "trial_start", "trial_end"}));
  EXPECT_EQ(progress(kP1).attempts, 2);
  EXPECT_EQ(progress(kP1).status, "done");
  EXPECT_EQ(bus_.kinds(kP2), (std::vector<std::string>{"trial_load", "trial_start", "trial_end"}));
  EXPECT_TRUE(op_->said("r redo previous"));
  // The prompt for P2 came twice: before the redo and after it.
  int prompts = 0;
  for (const auto& m : op_->messages) prompts += m.find("next: " + kP2) != std::string::npos;
  EXPECT_EQ(prompts, 2);
}

TEST_F(SessionRunnerTest, SkipAtThePromptRecordsTheTypedReason) {
  script = [](ScriptedOperator& op) {
    op.keys.push_back({'k', {}});
    op.lines.push_back("participant tired");
    op.keys.push_back({'k', {}});  // no reason typed: the default one
    op.keys.push_back({'q', {}});
  };
  EXPECT_EQ(run(true, protocol_yaml(dir_.path().string(), 2)), proto::SessionStatus::kQuit);
  EXPECT_EQ(bus_.kinds(kP1), std::vector<std::string>{"trial_skip"});
  EXPECT_EQ(progress(kP1).status, "skipped");
  EXPECT_EQ(progress(kP1).reason, "participant tired");
  EXPECT_EQ(progress(kP2).reason, "skipped by the operator");
  EXPECT_EQ(server_.commands.size(), 0u);  // never sent to the task server
  EXPECT_EQ(bus_.last("session_end")->detail["trials_skipped"], 2);
}

TEST_F(SessionRunnerTest, SkipOrQuitDuringATrialAbortsItOnTheServer) {
  server_.finish_after_s = -1;
  script = [this](ScriptedOperator& op) {
    op.keys.push_back({'s', {}});
    op.keys.push_back({'k', running()});
    op.lines.push_back("pen fell");
    op.keys.push_back({'s', {}});
    op.keys.push_back({'q', running()});
  };
  EXPECT_EQ(run(true, protocol_yaml(dir_.path().string(), 2)), proto::SessionStatus::kQuit);
  EXPECT_EQ(bus_.kinds(kP1), (std::vector<std::string>{"trial_load", "trial_start", "trial_skip"}));
  EXPECT_EQ(progress(kP1).status, "skipped");
  EXPECT_EQ(progress(kP1).reason, "pen fell");
  EXPECT_EQ(bus_.kinds(kP2),
            (std::vector<std::string>{"trial_load", "trial_start", "trial_abort"}));
  EXPECT_EQ(bus_.last("trial_abort")->detail["reason"], "operator quit");
  EXPECT_EQ(progress(kP2).status, "aborted");
  EXPECT_EQ(server_.count("abort"), 2u);
  EXPECT_FALSE(server_.running());
}

TEST_F(SessionRunnerTest, TrialNotFinishedInTimeIsAbortedAfterTheTimeout) {
  server_.finish_after_s = -1;
  const double t0_s = clock_.now_s();
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kIncomplete);
  EXPECT_EQ(bus_.kinds(kP1),
            (std::vector<std::string>{"trial_load", "trial_start", "trial_abort"}));
  EXPECT_EQ(bus_.events[3].detail["reason"], "timeout after 60 s");
  EXPECT_EQ(progress(kP1).status, "aborted");
  EXPECT_EQ(server_.count("abort"), 2u);  // one per trial
  // Two trials of 60 s each (plus the answer waits), no more.
  EXPECT_GE(clock_.now_s() - t0_s, 120.0);
  EXPECT_LT(clock_.now_s() - t0_s, 130.0);
  // Progress lines while a trial runs, every 10 s.
  EXPECT_TRUE(op_->said("  ... " + kP1 + " running 1"));
  EXPECT_EQ(bus_.last("session_end")->detail["status"], "incomplete");
  EXPECT_EQ(proto::exit_code(proto::SessionStatus::kIncomplete), 2);
}

TEST_F(SessionRunnerTest, TrialTimeoutOptionOverridesTheProtocols) {
  server_.finish_after_s = -1;
  protocol_ = proto::parse_protocol(protocol_yaml(dir_.path().string(), 1), "unit.yaml",
                                    dir_.path().string());
  proto::SessionRequest request;
  request.sessions_root = dir_.file("sessions");
  request.participant = "P07";
  request.stature_m = 1.8;
  store_.reset();  // the previous run ended first (the session's lock)
  store_.emplace(proto::SessionStore::open(request, protocol_));
  ScriptedOperator op(clock_, false);
  proto::RunnerOptions options;
  options.trial_timeout_s = 5;
  options.now_ns = [this] { return clock_.now_ns; };
  proto::SessionRunner runner(protocol_, *store_, server_, bus_, op, options);
  EXPECT_EQ(runner.run(), proto::SessionStatus::kIncomplete);
  EXPECT_EQ(bus_.last("trial_abort")->detail["reason"], "timeout after 5 s");
}

TEST_F(SessionRunnerTest, TaskServerThatNeverAnswersAbortsEachTrialAfterTheAnswerTimeout) {
  server_.answer_loads = false;
  const double t0_s = clock_.now_s();
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kIncomplete);
  for (const auto& id : {kP1, kN1}) {
    EXPECT_EQ(bus_.kinds(id), (std::vector<std::string>{"trial_load", "trial_abort"})) << id;
    EXPECT_EQ(progress(id).status, "aborted");
  }
  EXPECT_NE(
      bus_.last("trial_abort")->detail["reason"].get<std::string>().find("ceac-task did not load"),
      std::string::npos);
  EXPECT_EQ(server_.count("start"), 0u);
  // 5 s of waiting per load, not more.
  EXPECT_NEAR(clock_.now_s() - t0_s, 10.0, 0.5);
}

TEST_F(SessionRunnerTest, UnansweredStartAbortsTheTrial) {
  server_.answer_starts = false;
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kIncomplete);
  EXPECT_EQ(bus_.last("trial_abort")->detail["reason"], "ceac-task did not start the trial");
  EXPECT_EQ(server_.count("start"), 2u);
}

TEST_F(SessionRunnerTest, RejectedLoadIsAbortedOnTheServerAndRetriedOnce) {
  server_.reject_loads = 1;  // a trial left running by a killed run
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kComplete);
  ASSERT_GE(server_.commands.size(), 3u);
  EXPECT_EQ(server_.commands[0].action, "load");
  EXPECT_EQ(server_.commands[1].action, "abort");
  EXPECT_EQ(server_.commands[2].action, "load");
  EXPECT_EQ(progress(kP1).status, "done");
}

TEST_F(SessionRunnerTest, InterruptDuringATrialAbortsItAndEndsTheSession) {
  server_.finish_after_s = -1;
  script = [this](ScriptedOperator& op) {
    op.interrupt_when = [this] { return server_.running(); };
  };
  const auto status = run(false, protocol_yaml(dir_.path().string(), 2));
  EXPECT_EQ(status, proto::SessionStatus::kInterrupted);
  EXPECT_EQ(proto::exit_code(status), 130);
  EXPECT_EQ(bus_.last("trial_abort")->detail["reason"], "interrupted");
  EXPECT_EQ(server_.count("abort"), 1u);
  EXPECT_TRUE(bus_.kinds(kP2).empty());
  EXPECT_EQ(bus_.last("session_end")->detail["status"], "interrupted");
}

TEST_F(SessionRunnerTest, TimedPracticeRunsLapsUntilItsDuration) {
  server_.finish_after_s = 4.0;
  const std::string yaml =
      "name: unit\nroot: " + dir_.path().string() +
      "\narms: {order: fixed, first: [prosthesis, natural]}\ntraining:\n  arms: [prosthesis]\n"
      "  drawing:\n    - {path: square.csv, duration_s: 10}\n";
  EXPECT_EQ(run(false, yaml), proto::SessionStatus::kComplete);
  const Event* end = bus_.last("trial_end");
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(end->detail["laps"], 2);  // 4 s + 4 s, the third lap cut at 10 s
  EXPECT_DOUBLE_EQ(end->detail["mean_lap_s"].get<double>(), 4.0);
  EXPECT_NEAR(end->detail["completion_time_s"].get<double>(), 10.0, 0.1);
  EXPECT_EQ(server_.count("load"), 3u);
  EXPECT_EQ(server_.count("abort"), 1u);  // ends the lap running at 10 s
}

TEST_F(SessionRunnerTest, SimWaitsForThePlacementAndWarnsIfItNeverComes) {
  bus_.placed = false;
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 1), true),
            proto::SessionStatus::kComplete);
  EXPECT_EQ(bus_.placement_waits, 2);
  EXPECT_TRUE(op_->said("warning: ceac-sim not placed for " + kP1));
}

TEST_F(SessionRunnerTest, RefusedControllerParametersStopTheSession) {
  bus_.controller_answer = ceac::util::error_status("gain out of range");
  try {
    run(false, protocol_yaml(dir_.path().string(), 1));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gain out of range"), std::string::npos) << e.what();
  }
  EXPECT_EQ(server_.commands.size(), 0u);
}

// Issue 19: ceac-task dies mid-trial. The runner notices within seconds (its heartbeat) and marks
// the trial aborted with the reason, instead of waiting out the 60 s trial time-out.
TEST_F(SessionRunnerTest, DeadTaskServerAbortsTheTrialWithinSeconds) {
  server_.finish_after_s = -1;
  server_.silent_after_s = 1.0;
  ASSERT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kIncomplete);
  // Both trials (one per arm) are aborted the same way; the first is the prosthesis one.
  const Event* abort = nullptr;
  for (const auto& e : bus_.events)
    if (e.kind == "trial_abort" && !abort) abort = &e;
  ASSERT_TRUE(abort);
  EXPECT_EQ(abort->trial_id, kP1);
  EXPECT_NE(abort->detail["reason"].get<std::string>().find("ceac-task stopped during the trial"),
            std::string::npos)
      << abort->detail.dump();
  EXPECT_EQ(progress(kP1).status, "aborted");
  EXPECT_NE(progress(kP1).reason.find("no heartbeat for"), std::string::npos);
  // Heartbeat silence past 3 s after the 1 s of life: aborted ~4 s into the trial, not at 60 s.
  const double trial_s = (clock_.now_s() - 1.0);
  EXPECT_LT(trial_s, 2 * 10.0) << "whole session took " << trial_s << " s of fake time";
}

TEST_F(SessionRunnerTest, TaskServerSayingItStopsAbortsAtOnce) {
  server_.finish_after_s = -1;
  server_.said_stopping = true;
  ASSERT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kIncomplete);
  EXPECT_EQ(progress(kP1).reason, "ceac-task stopped during the trial (its last heartbeat)");
}

}  // namespace

// Issue 20: the NASA-TLX hook runs once per arm condition, after its last trial, with the
// questionnaire answered from a scripted terminal.
TEST_F(SessionRunnerTest, AfterEachArmConditionTheTlxHookAsksOnce) {
  std::vector<std::pair<std::string, size_t>> calls;  // arm, trial_end events so far
  std::vector<proto::TlxResponse> responses;
  std::istringstream terminal(
      "50\n40\n30\n20\n10\n0\n"
      "60\n60\n60\n60\n60\n60\n");
  after_arm = [&](const std::string& arm) {
    size_t ended = 0;
    for (const auto& e : bus_.events) ended += e.kind == "trial_end";
    calls.emplace_back(arm, ended);
    std::ostringstream prompts;
    if (auto r = proto::ask_tlx(terminal, prompts, arm, false)) responses.push_back(*r);
    return true;
  };
  EXPECT_EQ(run(false, protocol_yaml(dir_.path().string(), 2)), proto::SessionStatus::kComplete);
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_EQ(calls[0], std::make_pair(std::string("prosthesis"), size_t{2}));
  EXPECT_EQ(calls[1], std::make_pair(std::string("natural"), size_t{4}));
  ASSERT_EQ(responses.size(), 2u);
  EXPECT_DOUBLE_EQ(responses[0].raw_score(), 25.0);
  EXPECT_DOUBLE_EQ(responses[1].raw_score(), 60.0);
  const auto stats = proto::tlx_statistics(responses);
  EXPECT_EQ(stats["prosthesis"]["raw_score"]["n"], 1);
}

namespace {

std::vector<json> tlx_lines(const std::string& file) {
  std::vector<json> out;
  std::istringstream in(ceac::test::read_file(file));
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

size_t first_message(const ScriptedOperator& op, const std::string& part) {
  for (size_t i = 0; i < op.messages.size(); ++i)
    if (op.messages[i].find(part) != std::string::npos) return i;
  return op.messages.size();
}

}  // namespace

// Issue 20: `workload: {tlx: true, weights: true}` asks the NASA-TLX after each arm condition,
// before the next condition's first prompt; a bad answer is refused and asked again; a quit is
// recorded as quit (no score) and ends the session; the resume asks only what is not settled.
TEST_F(SessionRunnerTest, TlxAfterEachConditionIsStoredAndAResumeDoesNotAskAgain) {
  const std::string yaml =
      protocol_yaml(dir_.path().string(), 1, "workload: {tlx: true, weights: true}\n");
  script = [this](ScriptedOperator& op) {
    op.keys = {{'s', at_prompt()}, {'s', at_prompt()}};
    // prosthesis: six ratings (33 and "lots" refused), 15 comparisons (a 3 refused): the first
    // of each pair, so mental 5, physical 4, ... frustration 0; natural: a quit.
    op.answers = {"50", "33", "lots", "20", "35", "80", "60", "10"};
    for (int i = 0; i < 15; ++i) {
      if (i == 2) op.answers.push_back("3");
      op.answers.push_back("1");
    }
    op.answers.push_back("40");
    op.answers.push_back("quit");
  };
  ASSERT_EQ(run(true, yaml), proto::SessionStatus::kQuit);
  EXPECT_EQ(progress(kP1).status, "done");
  EXPECT_EQ(progress(kN1).status, "done");
  EXPECT_TRUE(op_->said("'33' refused: physical needs a multiple of 5 between 0 and 100"));
  EXPECT_TRUE(op_->said("'lots' refused"));
  EXPECT_TRUE(op_->said("'3' refused: 1 or 2"));
  // After the prosthesis trial, before the natural one is offered.
  EXPECT_LT(first_message(*op_, "NASA-TLX after the prosthesis"),
            first_message(*op_, "next: " + kN1));
  EXPECT_GT(first_message(*op_, "NASA-TLX after the prosthesis"),
            first_message(*op_, "finished " + kP1));
  const std::string file = store_->directory() + "/tlx.jsonl";
  auto lines = tlx_lines(file);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["arm"], "prosthesis");
  EXPECT_EQ(lines[0]["participant"], "P07");
  EXPECT_EQ(lines[0]["session_id"], "P07-unit");
  EXPECT_EQ(lines[0]["status"], "rated");
  EXPECT_EQ(lines[0]["rating"]["mental"], 50);
  EXPECT_EQ(lines[0]["rating"]["physical"], 20);
  EXPECT_EQ(lines[0]["rating"]["frustration"], 10);
  EXPECT_EQ(lines[0]["weight"]["mental"], 5);
  EXPECT_EQ(lines[0]["weight"]["frustration"], 0);
  EXPECT_DOUBLE_EQ(lines[0]["raw_score"].get<double>(), 255.0 / 6);
  EXPECT_DOUBLE_EQ(lines[0]["weighted_score"].get<double>(),
                   (5 * 50 + 4 * 20 + 3 * 35 + 2 * 80 + 1 * 60) / 15.0);
  EXPECT_FALSE(lines[0]["time_utc"].get<std::string>().empty());
  EXPECT_EQ(lines[1]["arm"], "natural");
  EXPECT_EQ(lines[1]["status"], "quit");
  EXPECT_FALSE(lines[1].contains("raw_score")) << lines[1].dump();

  // The resume: no trial left; the prosthesis questionnaire is settled, the natural one asked.
  script = [](ScriptedOperator& op) {
    op.answers = {"10", "10", "10", "10", "10", "10"};
    for (int i = 0; i < 15; ++i) op.answers.push_back("2");
  };
  ASSERT_EQ(run(true, yaml), proto::SessionStatus::kComplete);
  EXPECT_FALSE(op_->said("NASA-TLX after the prosthesis")) << "asked again on the resume";
  EXPECT_TRUE(op_->said("NASA-TLX of the prosthesis condition: rated"));
  EXPECT_TRUE(op_->said("NASA-TLX after the natural"));
  EXPECT_TRUE(op_->answers.empty());
  lines = tlx_lines(file);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[2]["arm"], "natural");
  EXPECT_EQ(lines[2]["status"], "rated");
  EXPECT_DOUBLE_EQ(lines[2]["raw_score"].get<double>(), 10.0);
  EXPECT_EQ(lines[2]["weight"]["frustration"], 5);  // the second of each pair
  EXPECT_EQ(lines[2]["weight"]["mental"], 0);

  // Once more: everything settled, nothing asked, nothing appended.
  script = [](ScriptedOperator&) {};
  ASSERT_EQ(run(true, yaml), proto::SessionStatus::kComplete);
  EXPECT_FALSE(op_->said("NASA-TLX after"));
  EXPECT_EQ(tlx_lines(file).size(), 3u);
}

// Unattended (--sim): nobody to answer; recorded as skipped with the reason, never as a score.
TEST_F(SessionRunnerTest, TlxInAnUnattendedSessionIsRecordedAsSkipped) {
  ASSERT_EQ(run(false, protocol_yaml(dir_.path().string(), 1, "workload: {tlx: true}\n")),
            proto::SessionStatus::kComplete);
  const auto lines = tlx_lines(store_->directory() + "/tlx.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  for (const auto& l : lines) {
    EXPECT_EQ(l["status"], "skipped");
    EXPECT_NE(l["reason"].get<std::string>().find("unattended"), std::string::npos);
    EXPECT_FALSE(l.contains("rating"));
  }
  EXPECT_EQ(lines[0]["arm"], "prosthesis");
  EXPECT_EQ(lines[1]["arm"], "natural");
}

// Without `workload` nothing is asked and no tlx.jsonl is written (existing protocols unchanged).
TEST_F(SessionRunnerTest, NoWorkloadKeyNoQuestionnaire) {
  ASSERT_EQ(run(false, protocol_yaml(dir_.path().string(), 1)), proto::SessionStatus::kComplete);
  EXPECT_FALSE(std::filesystem::exists(store_->directory() + "/tlx.jsonl"));
}
