// Gap records (issue 17): the detector on a fake clock, the store's table `gaps`, the recorder's
// detection on its writer thread, and the logger-restart gap. No DDS.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "recording/gaps.hpp"
#include "recording/recorder.hpp"
#include "recording/store.hpp"
#include "support.hpp"

namespace ceac {
namespace {

using recording::GapConfig;
using recording::GapDetector;
using recording::GapRecord;

constexpr int64_t kT0 = 1'700'000'000'000'000'000LL;
constexpr int64_t kMs = 1'000'000LL;
constexpr int64_t kSecond = 1'000 * kMs;
const std::string kGuid = std::string(24, 'a') + "00000103";
const std::string kTopic = "ceac/controller/state";

/// A periodic stream on a fake clock: one sample every `period_ns` (seq +1 each).
struct FakeStream {
  FakeStream(GapDetector& d, int64_t period) : detector(d), period_ns(period) {}
  GapDetector& detector;
  int64_t period_ns;
  int64_t now_ns = kT0;
  int64_t seq = 0;
  std::vector<GapRecord> gaps;
  /// `n` samples; `jitter(i)` moves each off its nominal time.
  void run(int n, const std::function<int64_t(int)>& jitter = {}) {
    for (int i = 0; i < n; ++i) {
      now_ns += period_ns;
      if (auto g = detector.on_sample(kTopic, kGuid, ++seq, now_ns + (jitter ? jitter(i) : 0)))
        gaps.push_back(*g);
    }
  }
  void silence(int64_t ns, int64_t samples_unsent = 0) {
    now_ns += ns;
    seq += samples_unsent;
  }
};

TEST(GapDetector, FiveSecondSilenceIsOneGapOfFiveSeconds) {
  GapDetector detector;
  FakeStream s{detector, 10 * kMs};  // 100 Hz
  s.run(200);
  const int64_t last_ns = s.now_ns;
  s.silence(5 * kSecond, 499);  // the writer kept counting: 499 samples never arrived
  s.run(200);
  ASSERT_EQ(s.gaps.size(), 1u);
  const GapRecord& g = s.gaps[0];
  EXPECT_EQ(g.kind, "silence");
  EXPECT_EQ(g.topic, kTopic);
  EXPECT_EQ(g.writer_guid, kGuid);
  EXPECT_EQ(g.start_ns, last_ns);
  EXPECT_NEAR(g.duration_s(), 5.01, 1e-6);
  EXPECT_NEAR(g.period_s, 0.010, 1e-9);
  EXPECT_DOUBLE_EQ(g.threshold_s, 1.0);  // 5 periods = 50 ms < gap_min_s
  EXPECT_EQ(g.samples_lost, 499);
  EXPECT_EQ(g.seq_after - g.seq_before, 500);
  EXPECT_TRUE(detector.close(s.now_ns + 10 * kMs).empty());  // it resumed: nothing open
}

TEST(GapDetector, JitterBelowTheThresholdIsNoGap) {
  GapDetector detector;
  FakeStream s{detector, 500 * kMs};  // heartbeats, 2 Hz: threshold 5 x 0.5 s = 2.5 s
  // Up to +-0.2 s off the nominal time, then one beat 1.5..1.9 s late: below the threshold.
  std::mt19937 random(17);
  std::uniform_int_distribution<int64_t> jitter(-200 * kMs, 200 * kMs);
  s.run(100, [&](int) { return jitter(random); });
  s.silence(1'200 * kMs);
  s.run(20);
  EXPECT_TRUE(s.gaps.empty());
  EXPECT_EQ(detector.silent(s.now_ns + 2 * kSecond), 0u);
  // Just above it: a gap.
  s.silence(2'600 * kMs);
  s.run(5);
  ASSERT_EQ(s.gaps.size(), 1u);
  EXPECT_NEAR(s.gaps[0].threshold_s, 2.5, 1e-9);
  EXPECT_NEAR(s.gaps[0].duration_s(), 3.1, 1e-6);
}

TEST(GapDetector, AStreamThatNeverResumesIsAnOpenGapAtClose) {
  GapDetector detector;
  FakeStream s{detector, 100 * kMs};
  s.run(50);
  const int64_t last_ns = s.now_ns;
  EXPECT_EQ(detector.silent(last_ns + 900 * kMs), 0u);
  EXPECT_EQ(detector.silent(last_ns + 1'100 * kMs), 1u);  // in progress, seen by the heartbeat
  const auto open = detector.close(last_ns + 7 * kSecond);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].kind, "open");
  EXPECT_EQ(open[0].start_ns, last_ns);
  EXPECT_NEAR(open[0].duration_s(), 7.0, 1e-9);
  EXPECT_EQ(open[0].seq_before, 50);
  EXPECT_EQ(open[0].samples_lost, -1);
  EXPECT_EQ(detector.streams(), 0u);
}

TEST(GapDetector, ThresholdFollowsTheConfigAndTheStreamsPeriod) {
  GapConfig config;
  config.periods = 3;
  config.min_s = 0.2;
  GapDetector detector(config);
  FakeStream s{detector, 100 * kMs};
  s.run(20);
  s.silence(250 * kMs);  // 350 ms interval > 3 x 100 ms
  s.run(3);
  ASSERT_EQ(s.gaps.size(), 1u);
  EXPECT_NEAR(s.gaps[0].threshold_s, 0.3, 1e-9);
  // The silence stays out of the period: the next one is measured against 100 ms again.
  s.silence(250 * kMs);
  s.run(1);
  EXPECT_EQ(s.gaps.size(), 2u);
}

TEST(GapDetector, FewSamplesOrAStoppedServiceAreNoGap) {
  GapDetector detector;
  // Two samples 10 s apart: not a periodic stream.
  EXPECT_FALSE(detector.on_sample("ceac/session/events", kGuid, 1, kT0));
  EXPECT_FALSE(detector.on_sample("ceac/session/events", kGuid, 2, kT0 + 10 * kSecond));
  // A service that said it stops (last heartbeat): its silence is no open gap; its name is kept.
  FakeStream s{detector, 10 * kMs};
  s.run(100);
  detector.describe_participant(std::string(24, 'a'), "ceac-controller", "pi");
  detector.participant_stopped(std::string(24, 'a'));
  EXPECT_TRUE(detector.close(s.now_ns + 60 * kSecond).empty());
  // Service and host of the writer's participant are in its gaps.
  GapDetector named;
  named.describe_participant(std::string(24, 'a'), "ceac-controller", "pi");
  FakeStream t{named, 10 * kMs};
  t.run(10);
  t.silence(2 * kSecond);
  t.run(1);
  ASSERT_EQ(t.gaps.size(), 1u);
  EXPECT_EQ(t.gaps[0].service, "ceac-controller");
  EXPECT_EQ(t.gaps[0].host, "pi");
  // Duplicates (a reliable re-send) do not count as the stream's rhythm or end a gap.
  EXPECT_FALSE(named.on_sample(kTopic, kGuid, t.seq, t.now_ns + 5 * kSecond));
}

// A service restarted (crash + supervisor): its new instance is a new participant, so its old
// streams never resume; they end with a "restart" gap at the new instance's first sample, and
// are no open gaps at close (which would flag every later trial).
TEST(GapDetector, ARestartedServiceEndsItsOldStreamsWithARestartGap) {
  const std::string old_prefix(24, 'a'), new_prefix(24, 'c');
  const std::string new_guid = new_prefix + "00000103";
  for (const bool heartbeat_first : {true, false}) {
    SCOPED_TRACE(heartbeat_first ? "heartbeat first" : "data first");
    GapDetector detector;
    detector.describe_participant(old_prefix, "ceac-controller", "pi");
    FakeStream s(detector, 10 * kMs);
    s.run(100);
    const int64_t last_ns = s.now_ns;
    const int64_t first_ns = last_ns + 3 * kSecond;  // the crash, and the restart 3 s later
    std::vector<GapRecord> gaps;
    if (heartbeat_first) {
      detector.describe_participant(new_prefix, "ceac-controller", "pi");
      EXPECT_TRUE(detector.take_ready().empty());
      EXPECT_EQ(detector.silent(first_ns - 1), 1u);  // still silent until the new one publishes
      if (auto g = detector.on_sample(kTopic, new_guid, 1, first_ns)) gaps.push_back(*g);
    } else {
      EXPECT_FALSE(detector.on_sample(kTopic, new_guid, 1, first_ns));
      EXPECT_FALSE(detector.on_sample(kTopic, new_guid, 2, first_ns + 10 * kMs));
      detector.describe_participant(new_prefix, "ceac-controller", "pi");
      gaps = detector.take_ready();
    }
    ASSERT_EQ(gaps.size(), 1u);
    EXPECT_EQ(gaps[0].kind, "restart");
    EXPECT_EQ(gaps[0].writer_guid, kGuid);  // the old instance's stream
    EXPECT_EQ(gaps[0].service, "ceac-controller");
    EXPECT_EQ(gaps[0].start_ns, last_ns);
    EXPECT_EQ(gaps[0].end_ns, first_ns);
    EXPECT_EQ(gaps[0].samples_lost, -1);
    EXPECT_EQ(detector.silent(first_ns + 20 * kMs), 0u);
    EXPECT_TRUE(detector.take_ready().empty());
    EXPECT_TRUE(detector.close(first_ns + 50 * kMs).empty());
  }
  // The same service name on another host is another service: the silent one stays open.
  GapDetector detector;
  detector.describe_participant(old_prefix, "ceac-controller", "pi");
  FakeStream s(detector, 10 * kMs);
  s.run(100);
  detector.describe_participant(new_prefix, "ceac-controller", "laptop");
  EXPECT_FALSE(detector.on_sample(kTopic, new_guid, 1, s.now_ns + 3 * kSecond));
  const auto open = detector.close(s.now_ns + 4 * kSecond);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].kind, "open");
  EXPECT_EQ(open[0].writer_guid, kGuid);
}

TEST(GapStore, RecorderStoresSilenceAndOpenGaps) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  {
    recording::StoreWriter store(db);
    const int64_t watched = store.topic_id(kTopic, "ceac::msg::ControllerState");
    const int64_t other = store.topic_id("ceac/task/state", "ceac::msg::TaskState");
    recording::RecorderConfig config;
    config.commit_period_s = 0.005;
    config.gap_topics = {{watched, kTopic}};
    recording::Recorder recorder(store, config);
    // Sample i of a 100 Hz writer: received at T0 + i x 10 ms, sequence number i + 1.
    auto sample = [&](int64_t topic, const std::string& guid, int i) {
      recording::Record r;
      r.topic_id = topic;
      r.source_ns = r.receipt_ns = kT0 + (int64_t{i} * 10 * kMs);
      r.writer_guid = guid;
      r.seq = i + 1;
      r.payload = {0, 1, 0, 0};
      recorder.enqueue(std::move(r));
    };
    const std::string other_guid = std::string(24, 'b') + "00000103";
    for (int i = 0; i < 100; ++i) sample(watched, kGuid, i);
    for (int i = 0; i < 100; ++i) sample(watched, other_guid, i);
    for (int i = 0; i < 100; ++i) sample(other, kGuid, i);  // not watched
    for (int i = 700; i < 710; ++i) sample(other, kGuid, i);
    recorder.flush();
    for (int i = 600; i < 610; ++i) sample(watched, kGuid, i);  // 5 s on: 500 never arrived
    recorder.flush();
    EXPECT_EQ(recorder.counters().gaps, 1u);
    // other_guid never came back; kGuid's last sample is 0.41 s old, below its threshold.
    ASSERT_TRUE(recorder.close_gaps(kT0 + 6'500 * kMs));
    EXPECT_EQ(recorder.counters().gaps, 2u);
  }
  const auto gaps = recording::StoreReader(db).gaps();
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0].kind, "silence");
  EXPECT_EQ(gaps[0].writer_guid, kGuid);
  EXPECT_NEAR(gaps[0].duration_s(), 5.01, 1e-6);
  EXPECT_EQ(gaps[0].samples_lost, 500);
  EXPECT_EQ(gaps[1].kind, "open");
  EXPECT_EQ(gaps[1].topic, kTopic);
  EXPECT_EQ(gaps[1].end_ns, kT0 + 6'500 * kMs);
  EXPECT_EQ(gaps[1].writer_guid, std::string(24, 'b') + "00000103");
  EXPECT_NEAR(gaps[1].period_s, 0.01, 1e-9);
}

TEST(GapStore, LoggerRestartIsALoggerGap) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  {
    recording::StoreWriter store(db);
    const int64_t run1 = store.begin_logger_run(kT0, "v");
    store.end_logger_run(run1, kT0 + 2 * kSecond);
    store.begin_logger_run(kT0 + 5 * kSecond, "v");  // clean stop, 3 s later a restart
    // The second run dies (no stop); its last sample was at +7 s; a third run starts at +10 s.
    recording::Record r;
    r.topic_id = store.topic_id(kTopic, "ceac::msg::ControllerState");
    r.source_ns = r.receipt_ns = kT0 + 7 * kSecond;
    r.writer_guid = kGuid;
    r.seq = 1;
    r.payload = {0, 1, 0, 0};  // an empty blob binds as NULL, which the table refuses
    ASSERT_EQ(store.write_batch({r}).inserted, 1u);
    store.begin_logger_run(kT0 + 10 * kSecond, "v");
  }
  const auto gaps = recording::StoreReader(db).gaps();
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0].kind, "logger");
  EXPECT_EQ(gaps[0].start_ns, kT0 + 2 * kSecond);
  EXPECT_EQ(gaps[0].end_ns, kT0 + 5 * kSecond);
  EXPECT_EQ(gaps[0].topic, "");
  EXPECT_EQ(gaps[1].kind, "logger");
  EXPECT_EQ(gaps[1].start_ns, kT0 + 7 * kSecond);
  EXPECT_NEAR(gaps[1].duration_s(), 3.0, 1e-9);
}

}  // namespace
}  // namespace ceac
