// `ceac session` on a terminal, as an operator runs it: the real process on a pseudo-terminal,
// against the real `ceac-task --headless` and the fake participant. Every operator key is pressed
// once: s start, a abort (the same trial is offered again), r redo the previous trial, k skip
// with a typed reason, q quit. Checks the session events, progress.json and the exit code.
#include <gtest/gtest.h>

#include <mutex>
#include <set>

#include "session_fakes.hpp"
#include "support.hpp"

using namespace std::chrono_literals;
using K = ceac::contracts::SessionEventKind;
using ceac::test::Events;
using ceac::test::FakeParticipant;
using nlohmann::json;

namespace {

std::vector<std::optional<K>> kinds_of(const std::vector<ceac::test::Event>& events,
                                       const std::string& trial) {
  std::vector<std::optional<K>> kinds;
  for (const auto& e : events)
    if (e.trial_id == trial) kinds.push_back(e.kind);
  return kinds;
}

}  // namespace

TEST(SessionKeys, OperatorStartsAbortsRedoesSkipsAndQuits) {
  ceac::test::TempDir dir;
  ceac::test::write_square_session(dir, "keys", "[FAST]", 3, "trial_timeout_s: 60\n");

  const int domain = ceac::test::test_domain(71);
  ceac::test::SessionRig rig(dir, domain, "test-session-keys");
  ASSERT_TRUE(rig.ready()) << rig.task.log();
  Events& events = rig.events;
  FakeParticipant& fake = rig.fake;
  std::mutex mutex;
  std::set<std::string> running;  // trials ceac-task has started (waiting for the pen or running)
  ceac::dds::Reader<ceac::dds::TaskStateTopic> states(
      rig.participant(), [&](const ceac::msg::TaskState& s, const ceac::dds::fdds::SampleInfo&) {
        if (s.phase() != ceac::msg::TASK_WAITING && s.phase() != ceac::msg::TASK_RUNNING) return;
        std::lock_guard<std::mutex> lock(mutex);
        running.insert(s.trial_id());
      });
  auto started_on_server = [&](const std::string& trial) {
    std::lock_guard<std::mutex> lock(mutex);
    return running.count(trial) > 0;
  };

  const std::string t1 = "prosthesis-drawing-small-FAST-1", t2 = "prosthesis-drawing-small-FAST-2",
                    t3 = "prosthesis-drawing-small-FAST-3";
  // No --sim, stdin a terminal: the operator's keys drive the session.
  ceac::test::TerminalProcess session(
      ceac::test::bin("ceac"),
      {"session", "--protocol", dir.file("keys.yaml"), "--participant", "P07", "--stature", "1.80",
       "--sessions", dir.file("sessions"), "--domain", std::to_string(domain)});
  auto prompt_for = [&](const std::string& id, size_t from) {
    const size_t at = session.wait_for_output("next: " + id, 20s, from);
    EXPECT_NE(at, std::string::npos) << "no prompt for " << id << ":\n" << session.output();
    return at == std::string::npos ? session.output().size() : at + 1;
  };
  auto count = [&](K kind, const std::string& trial) {
    size_t n = 0;
    for (const auto& e : events.all()) n += e.kind == kind && e.trial_id == trial;
    return n;
  };
  ASSERT_NE(session.wait_for_output("operator keys: s start", 20s), std::string::npos)
      << session.output();
  size_t at = prompt_for(t1, 0);

  // s, then a while the participant holds still: the trial is aborted and offered again.
  fake.pause(true);
  session.type("s");
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kTrialStart, t1) == 1; }, 15s))
      << session.output();
  // The trial under way on the task server: the abort stops a started trial.
  ASSERT_TRUE(ceac::test::eventually([&] { return started_on_server(t1); }, 10s))
      << session.output();
  session.type("a");
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kTrialAbort, t1) == 1; }, 10s))
      << session.output();
  at = prompt_for(t1, at);

  // s again, the participant draws: done.
  fake.pause(false);
  session.type("s");
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kTrialEnd, t1) == 1; }, 30s))
      << session.output();
  at = prompt_for(t2, at);
  EXPECT_NE(session.output().find("r redo previous", at), std::string::npos) << session.output();

  // r: the previous trial once more, then the same prompt for the next one.
  session.type("r");
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kTrialEnd, t1) == 2; }, 30s))
      << session.output();
  at = prompt_for(t2, at);

  // k with a reason typed on the terminal.
  session.type("k");
  ASSERT_NE(session.wait_for_output("skip " + t2 + " - reason: ", 10s, at), std::string::npos)
      << session.output();
  session.type("strap loose\n");
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kTrialSkip, t2) == 1; }, 10s))
      << session.output();
  at = prompt_for(t3, at);

  // q: the session ends as quit (exit code 3), the rest stays pending for a resume.
  session.type("q");
  EXPECT_EQ(session.wait(15s), 3) << session.output();
  ASSERT_TRUE(ceac::test::eventually([&] { return count(K::kSessionEnd, "") == 1; }, 5s));

  const auto all = events.all();
  EXPECT_EQ(kinds_of(all, t1),
            (std::vector<std::optional<K>>{K::kTrialLoad, K::kTrialStart, K::kTrialAbort,
                                           K::kTrialLoad, K::kTrialStart, K::kTrialEnd,
                                           K::kTrialLoad, K::kTrialStart, K::kTrialEnd}));
  EXPECT_EQ(kinds_of(all, t2), (std::vector<std::optional<K>>{K::kTrialSkip}));
  EXPECT_TRUE(kinds_of(all, t3).empty());
  for (const auto& e : all) {
    if (e.kind == K::kTrialAbort) {
      EXPECT_EQ(e.detail["reason"], "aborted by the operator");
    }
    if (e.kind == K::kTrialSkip) {
      EXPECT_EQ(e.detail["reason"], "strap loose");
    }
    if (e.kind == K::kSessionStart) {
      EXPECT_FALSE(e.detail["unattended"].get<bool>());
    }
    if (e.kind == K::kSessionEnd) {
      EXPECT_EQ(e.detail["status"], "quit");
      EXPECT_EQ(e.detail["trials_done"], 1);
      EXPECT_EQ(e.detail["trials_skipped"], 1);
      EXPECT_EQ(e.detail["next_trial"], t3);
    }
  }
  const json progress =
      json::parse(ceac::test::read_file(dir.file("sessions/P07-keys/progress.json")));
  EXPECT_EQ(progress["trials"][t1]["status"], "done");
  EXPECT_EQ(progress["trials"][t1]["attempts"], 3);
  EXPECT_EQ(progress["trials"][t2]["status"], "skipped");
  EXPECT_EQ(progress["trials"][t3]["status"], "pending");
  EXPECT_EQ(progress["next"], t3);
}
