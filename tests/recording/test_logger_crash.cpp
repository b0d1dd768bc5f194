// kill -9 of the logger mid-stream: the database opens cleanly and holds every committed batch;
// an unwritable directory is refused at start; a "full disk" turns the health FAULT and the
// logger keeps running and counting.
#include <gtest/gtest.h>

#include <atomic>

#include "logger_harness.hpp"
#include "recording/store.hpp"
#include "synthetic.hpp"
#include "util/clock.hpp"

namespace ceac {
namespace {

TEST(LoggerCrash, KillNineKeepsEveryCommittedBatch) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  test::Process logger(test::bin("ceac-logger"),
                       {"--db", db, "--domain", std::to_string(test::test_domain())},
                       dir.file("logger.log"));
  dds::Participant p = test::make_participant("test-crash");
  test::LoggerHealth health(p);
  dds::Writer<dds::TaskStateTopic> states(p);
  ASSERT_TRUE(test::matched(states)) << logger.log();
  // One sample first, until it is in the store: the writer may see the logger's reader before the
  // reader sees the writer, and a burst in that window overflows the writer's history (depth 16)
  // before the reader can ask for a resend - a discovery race, not what this test is about.
  ASSERT_TRUE(states.write(test::task_state(0, util::wall_ns(), 0)));
  ASSERT_TRUE(test::eventually(
      [&] { return recording::StoreReader(db).count(dds::TaskStateTopic::name) >= 1; },
      std::chrono::seconds(10)))
      << logger.log();
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> written{1};
  std::thread publisher([&] {
    for (uint64_t i = 1; !stop; ++i) {
      if (states.write(test::task_state(i, util::wall_ns(), 0))) ++written;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  ASSERT_TRUE(test::eventually([&] { return health.counter("committed") > 500; },
                               std::chrono::seconds(10)));
  const uint64_t reported = health.counter("committed");
  logger.kill(SIGKILL);
  logger.wait();
  stop = true;
  publisher.join();

  recording::StoreReader store(db);
  EXPECT_EQ(store.integrity_check(), "ok");
  const uint64_t rows = store.count(dds::TaskStateTopic::name);
  EXPECT_GE(store.count(), reported);  // all topics (its own heartbeats are recorded too)
  EXPECT_LE(rows, written.load());
  // A prefix: sequence numbers 1..rows, none missing.
  recording::SampleQuery q;
  q.topics = {dds::TaskStateTopic::name};
  int64_t expected = 1;
  bool contiguous = true;
  store.for_each(q, [&](const recording::TopicRow&, const recording::Record& r) {
    contiguous = contiguous && r.seq == expected++;
    return contiguous;
  });
  EXPECT_TRUE(contiguous) << "gap before seq " << expected - 1;
  // The sqlite3 shell agrees.
  const auto shell =
      test::run("sqlite3 " + db + " 'PRAGMA integrity_check; SELECT count(*) FROM samples;'");
  EXPECT_EQ(shell.output.substr(0, 3), "ok\n") << shell.output;

  // A restarted logger appends to the same database.
  test::Process again(
      test::bin("ceac-logger"),
      {"--db", db, "--domain", std::to_string(test::test_domain()), "--duration", "1"},
      dir.file("logger2.log"));
  EXPECT_EQ(again.wait(std::chrono::seconds(15)), 0) << again.log();
  EXPECT_GE(recording::StoreReader(db).count(dds::TaskStateTopic::name), rows);
}

TEST(LoggerCrash, UnwritableDirectoryIsRefusedAndAnnouncedAsAFault) {
  test::TempDir dir;
  test::write_file(dir.file("not-a-dir"), "x");
  const std::string bad = dir.file("not-a-dir") + "/sub/recording.db";
  dds::Participant p = test::make_participant("test-unwritable");
  test::LoggerHealth health(p);  // a monitor watching when the logger starts
  const auto r = test::run(test::bin("ceac-logger") + " --db " + bad + " --domain " +
                           std::to_string(test::test_domain()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
  ASSERT_TRUE(
      test::eventually([&] { return health.last_fault().has_value(); }, std::chrono::seconds(3)))
      << "no FAULT heartbeat from the logger";
  EXPECT_NE(health.last_fault()->detail().find(bad), std::string::npos)
      << health.last_fault()->detail();
  const auto s = test::run(test::bin("ceac-logger") + " --session-dir " + dir.file("not-a-dir") +
                           "/S1 --domain " + std::to_string(test::test_domain()));
  EXPECT_NE(s.exit_code, 0);
  EXPECT_NE(s.output.find("not-a-dir/S1"), std::string::npos) << s.output;
}

TEST(LoggerCrash, FullDiskIsAFaultAndTheLoggerKeepsCounting) {
  test::TempDir dir;
  test::write_file(dir.file("logger.yaml"), "test_max_db_pages: 30\n");
  test::Process logger(test::bin("ceac-logger"),
                       {"--db", dir.file("recording.db"), "--config", dir.file("logger.yaml"),
                        "--domain", std::to_string(test::test_domain())},
                       dir.file("logger.log"));
  dds::Participant p = test::make_participant("test-full");
  test::LoggerHealth health(p);
  dds::Writer<dds::SessionEventTopic> events(p);
  ASSERT_TRUE(test::matched(events)) << logger.log();
  // The heartbeat topic is volatile: a FAULT beat written before the logger's heartbeat writer
  // has matched this reader is not resent, and the fault may clear within 0.1 s. Provoke it
  // only once the logger's beats reach this reader (its events reader matching says nothing
  // about its heartbeat writer).
  ASSERT_TRUE(test::eventually([&] { return health.ok(); }, std::chrono::seconds(5)))
      << logger.log();
  msg::SessionEvent big = test::trial_event(test::K::kTrialStart, "x", util::wall_ns());
  big.detail(std::string(20000, 'x'));
  for (int i = 0; i < 20; ++i) events.write(big);
  // The fault may clear at once (a later, smaller batch still fits) and the FAULT beat be
  // followed by an OK one: what matters is that the FAULT was announced.
  ASSERT_TRUE(
      test::eventually([&] { return health.last_fault().has_value(); }, std::chrono::seconds(5)))
      << logger.log();
  EXPECT_NE(health.last_fault()->detail().find("full"), std::string::npos)
      << health.last_fault()->detail();
  // Counters follow the status within a counters period (0.2 s).
  EXPECT_TRUE(test::eventually([&] { return health.counter("write_errors") > 0; },
                               std::chrono::seconds(3)));
  for (int i = 0; i < 5; ++i) events.write(big);
  EXPECT_TRUE(
      test::eventually([&] { return health.counter("received") >= 25; }, std::chrono::seconds(5)));
  EXPECT_TRUE(logger.running());
  logger.kill(SIGINT);
  EXPECT_EQ(logger.wait(), 2) << "non-zero exit after write errors";
}

}  // namespace
}  // namespace ceac
