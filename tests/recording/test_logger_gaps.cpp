// The real ceac-logger records a gap (issue 17): a service's heartbeats stop for 2 s and resume ->
// one "silence" row in table `gaps`, named by the service's heartbeats; a service that falls
// silent and never returns -> an "open" row when the logger stops; a service that says it stops
// (SERVICE_STOPPING) -> none; a service killed and started again (a new participant) -> one
// "restart" row, not an open one. Real Fast DDS on loopback.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <memory>

#include "logger_harness.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "util/clock.hpp"

namespace ceac {
namespace {

/// A service's heartbeats from a participant of its own (its own GUID prefix).
struct FakeService {
  explicit FakeService(const std::string& name)
      : participant(test::make_participant(name)), writer(participant) {
    beat.service(name);
    beat.host("pi-test");
  }
  bool publish(msg::ServiceStatus status = msg::SERVICE_OK) {
    beat.sequence_number(beat.sequence_number() + 1);
    beat.wall_time_ns(util::wall_ns());
    beat.status(status);
    return writer.write(beat);
  }
  dds::Participant participant;
  dds::Writer<dds::HeartbeatTopic> writer;
  msg::Heartbeat beat;
};

/// Heartbeats of `service` in the recording.
size_t recorded_beats(const std::string& db, const std::string& service) {
  recording::Codec<dds::HeartbeatTopic> codec;
  size_t n = 0;
  recording::SampleQuery q;
  q.topics = {dds::HeartbeatTopic::name};
  recording::StoreReader(db).for_each(
      q, [&](const recording::TopicRow&, const recording::Record& r) {
        msg::Heartbeat b;
        if (codec.deserialize(r.payload, b) && b.service() == service) ++n;
        return true;
      });
  return n;
}

TEST(LoggerGaps, SilenceRestartAndNeverResumedAreGaps) {
  test::TempDir dir;
  const std::string session = dir.file("S-P01"), db = session + "/recording.db";
  // Heartbeats only, at 10 Hz here: the threshold is gap_min_s (1 s), above 5 periods.
  test::write_file(dir.file("logger.yaml"),
                   "gap_topics: [ceac/health/heartbeat]\ngap_periods: 5\ngap_min_s: 1.0\n");
  test::Process logger(test::bin("ceac-logger"),
                       {"--session-dir", session, "--config", dir.file("logger.yaml"), "--domain",
                        std::to_string(test::test_domain())},
                       dir.file("logger.log"));
  dds::Participant observer = test::make_participant("test-observer");
  test::LoggerHealth health(observer);
  FakeService pi("test-pi"), gone("test-gone"), stopping("test-stopping");
  auto restarted = std::make_unique<FakeService>("test-restart");
  ASSERT_TRUE(test::matched(pi.writer) && test::matched(gone.writer) &&
              test::matched(stopping.writer) && test::matched(restarted->writer))
      << logger.log();
  ASSERT_TRUE(test::eventually([&] { return health.ok(); }, std::chrono::seconds(5)));
  // 10 Hz until the logger has recorded a few of each (it has discovered every writer).
  const auto beat_10hz = [] { std::this_thread::sleep_for(std::chrono::milliseconds(100)); };
  ASSERT_TRUE(test::eventually(
      [&] {
        pi.publish();
        gone.publish();
        stopping.publish();
        restarted->publish();
        beat_10hz();
        return recorded_beats(db, "test-pi") >= 10 && recorded_beats(db, "test-gone") >= 10 &&
               recorded_beats(db, "test-stopping") >= 10 &&
               recorded_beats(db, "test-restart") >= 10;
      },
      std::chrono::seconds(15)))
      << logger.log();
  EXPECT_EQ(health.counter("silent_streams"), 0u);
  // test-stopping says it stops; test-gone just stops; test-restart dies (no last heartbeat) and
  // comes back as a new participant; test-pi pauses 2 s (the deliberate pause), during which
  // the logger's heartbeat shows the three silent streams.
  ASSERT_TRUE(stopping.publish(msg::SERVICE_STOPPING));
  restarted.reset();
  const auto paused = std::chrono::steady_clock::now();
  EXPECT_TRUE(test::eventually([&] { return health.counter("silent_streams") == 3; },
                               std::chrono::seconds(5)))
      << "silent_streams " << health.counter("silent_streams");
  std::this_thread::sleep_until(paused + std::chrono::seconds(2));
  restarted = std::make_unique<FakeService>("test-restart");
  ASSERT_TRUE(test::matched(restarted->writer));
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(pi.publish());
    ASSERT_TRUE(restarted->publish());
    beat_10hz();
  }
  // The silence and restart rows are written when the streams resume, while the logger runs.
  ASSERT_TRUE(test::eventually([&] { return recording::StoreReader(db).gaps().size() == 2; },
                               std::chrono::seconds(5)))
      << logger.log();
  EXPECT_TRUE(
      test::eventually([&] { return health.counter("gaps") == 2; }, std::chrono::seconds(5)));
  logger.kill(SIGINT);
  ASSERT_EQ(logger.wait(), 0) << logger.log();

  auto gaps = recording::StoreReader(db).gaps();
  ASSERT_EQ(gaps.size(), 3u);
  std::sort(gaps.begin(), gaps.end(), [](const auto& a, const auto& b) {
    return a.service < b.service;  // test-gone, test-pi, test-restart
  });
  const recording::GapRecord& silence = gaps[1];
  EXPECT_EQ(silence.kind, "silence");
  EXPECT_EQ(silence.topic, dds::HeartbeatTopic::name);
  EXPECT_EQ(silence.service, "test-pi");
  EXPECT_EQ(silence.host, "pi-test");
  EXPECT_GE(silence.duration_s(), 1.9);  // 2 s pause plus one period, on the logger's clock
  EXPECT_LT(silence.duration_s(), 3.5);
  EXPECT_NEAR(silence.period_s, 0.1, 0.05);
  EXPECT_DOUBLE_EQ(silence.threshold_s, 1.0);
  EXPECT_EQ(silence.samples_lost, 0);  // nothing was written during the pause
  EXPECT_EQ(silence.seq_after, silence.seq_before + 1);
  const recording::GapRecord& restart = gaps[2];
  EXPECT_EQ(restart.kind, "restart");
  EXPECT_EQ(restart.service, "test-restart");
  EXPECT_GE(restart.duration_s(), 1.9);
  EXPECT_EQ(restart.samples_lost, -1);
  std::cout << "[logger-gaps] silence " << silence.duration_s() << " s (period " << silence.period_s
            << " s), restart " << restart.duration_s() << " s, open " << gaps[0].duration_s()
            << " s" << std::endl;
  const recording::GapRecord& open = gaps[0];
  EXPECT_EQ(open.kind, "open");
  EXPECT_EQ(open.service, "test-gone");
  EXPECT_GT(open.duration_s(), 2.0);
  EXPECT_EQ(open.samples_lost, -1);
  const auto runs = recording::StoreReader(db).logger_runs();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(open.end_ns <= runs[0].stop_ns && open.end_ns > silence.end_ns, true);
}

}  // namespace
}  // namespace ceac
