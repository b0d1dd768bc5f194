// `ceac session --require-logger` against the real ceac-task and the real ceac-logger: the
// session sends nothing until the logger records it, so that the recording holds the session's
// commands from its first one (the topic is volatile: a reader that matches late never gets what
// was written before it). Without a logger it gives up after --connect-timeout, naming the logger;
// a reader that can never match does not block the start.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <map>

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "recording/store.hpp"
#include "session_fakes.hpp"
#include "support.hpp"

using namespace std::chrono_literals;
using K = ceac::contracts::SessionEventKind;
namespace rec = ceac::recording;

namespace {
struct SessionFiles {
  ceac::test::TempDir dir;
  SessionFiles() {
    ceac::test::write_square_session(dir, "one", "[FAST]", 1, "trial_timeout_s: 30\n");
  }
  std::vector<std::string> session_args(const std::string& sessions, int domain,
                                        const std::string& timeout_s) const {
    return {"session",
            "--protocol",
            dir.file("one.yaml"),
            "--participant",
            "P01",
            "--stature",
            "1.75",
            "--sessions",
            sessions,
            "--domain",
            std::to_string(domain),
            "--sim",
            "--require-logger",
            "--connect-timeout",
            timeout_s};
  }
};
}  // namespace

TEST(SessionLogger, RequireLoggerWaitsForTheLoggerWhichThenRecordsTheFirstCommand) {
  SessionFiles setup;
  auto& dir = setup.dir;
  const int domain = ceac::test::test_domain(72);
  ceac::test::SessionRig rig(dir, domain, "test-session-logger");
  ASSERT_TRUE(rig.ready()) << rig.task.log();

  // No logger on the domain: refused after the timeout, with the logger named; nothing sent.
  {
    ceac::test::Process session(ceac::test::bin("ceac"),
                                setup.session_args(dir.file("unrecorded"), domain, "2"),
                                dir.file("refused.log"));
    EXPECT_EQ(session.wait(20s), 1) << session.log();
    EXPECT_NE(session.log().find("--require-logger: no ceac-logger found on DDS domain"),
              std::string::npos)
        << session.log();
    EXPECT_EQ(rig.events.count(K::kSessionStart), 0u);
  }

  // A reader of the commands that can never match (it requests a deadline the session's writer
  // does not offer) delays the start by 3 s at most, with a warning; it does not block it.
  ceac::dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = "incompatible-reader";
  ceac::dds::Participant other(o);
  ceac::dds::EndpointOptions too_strict;
  too_strict.deadline_s = 0.1;
  ceac::dds::Reader<ceac::dds::TaskCommandTopic> unmatched(
      other, [](const ceac::msg::TaskCommand&, const ceac::dds::fdds::SampleInfo&) {}, too_strict);
  // The session's commands as this process sees them: how many the logger must have.
  std::atomic<uint64_t> commands_sent{0};
  ceac::dds::Reader<ceac::dds::TaskCommandTopic> command_count(
      other,
      [&](const ceac::msg::TaskCommand&, const ceac::dds::fdds::SampleInfo&) { ++commands_sent; });

  // The session first, the logger 1 s later: the session waits for it.
  const std::string sessions = dir.file("sessions");
  ceac::test::Process session(ceac::test::bin("ceac"), setup.session_args(sessions, domain, "30"),
                              dir.file("session.log"));
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return session.log().find("waiting for ceac-logger") != std::string::npos; }, 15s))
      << session.log();
  // The subject of the test, not a synchronisation: 1 s without a logger, nothing starts.
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(rig.events.count(K::kSessionStart), 0u) << "the session started without its logger";
  ASSERT_TRUE(session.running()) << session.log();

  const std::string session_dir = sessions + "/P01-one";
  ceac::test::Process logger(ceac::test::bin("ceac-logger"),
                             {"--session-dir", session_dir, "--domain", std::to_string(domain)},
                             dir.file("logger.log"));
  ASSERT_EQ(session.wait(90s), 0) << session.log() << logger.log();
  EXPECT_EQ(rig.events.count(K::kTrialEnd), 2u);
  EXPECT_EQ(session.log().find("not being recorded"), std::string::npos) << session.log();
  EXPECT_NE(session.log().find("matched (incompatible QoS?); starting anyway"), std::string::npos)
      << session.log();
  EXPECT_EQ(unmatched.counters().received.load(), 0u);
  // The last commands committed by the logger (the store is read while it writes: WAL).
  uint64_t recorded = 0;
  EXPECT_TRUE(ceac::test::eventually(
      [&] {
        try {
          recorded = rec::StoreReader(session_dir + "/recording.db")
                         .count(ceac::dds::TaskCommandTopic::name);
        } catch (const rec::StoreError&) {
          recorded = 0;
        }
        return commands_sent.load() > 0 && recorded >= commands_sent.load();
      },
      10s))
      << recorded << " of " << commands_sent.load() << " commands recorded";
  logger.kill(SIGINT);
  ASSERT_EQ(logger.wait(10s), 0) << logger.log();

  // The session's command writer in the store: sequence numbers 1..N, no gap.
  rec::StoreReader store(session_dir + "/recording.db");
  std::map<std::string, std::vector<int64_t>> seqs;  // writer -> seq
  size_t session_events = 0;
  store.for_each({}, [&](const rec::TopicRow& t, const rec::Record& r) {
    if (t.name == ceac::dds::TaskCommandTopic::name) seqs[r.writer_guid].push_back(r.seq);
    if (t.name == ceac::dds::SessionEventTopic::name) ++session_events;
    return true;
  });
  ASSERT_EQ(seqs.size(), 1u) << "one writer of task commands: the session";
  auto& s = seqs.begin()->second;
  std::sort(s.begin(), s.end());
  EXPECT_EQ(s.front(), 1) << "the session's first command is missing from the recording";
  EXPECT_EQ(s.back(), static_cast<int64_t>(s.size())) << "a gap";
  EXPECT_GE(s.size(), 4u);  // load + start for each of the two trials, at least
  EXPECT_GT(session_events, 0u);
}
