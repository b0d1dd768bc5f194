// The real ceac-logger records a synthetic session published on DDS: every sample of the reliable
// topics, and on loopback at a modest rate every best-effort sample too; then `ceac export` and
// `ceac report` read it.
#include <gtest/gtest.h>

#include <fstream>

#include "logger_harness.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "synthetic.hpp"
#include "util/clock.hpp"

namespace ceac {
namespace {
using dds::ReturnCode_t;

// max_queued: 1e30 (or 0.5) started a logger that dropped every sample ("1 received, 0
// committed, 1 dropped") with exit 0. Refused at start-up, naming the key; no DDS reached.
TEST(Logger, AQueueSizeThatWouldDropEverythingIsRefused) {
  test::TempDir dir;
  for (const char* bad : {"max_queued: 1e30", "max_queued: 0.5", "test_max_db_pages: 1e30"}) {
    test::write_file(dir.file("logger.yaml"), std::string(bad) + "\n");
    const auto r = test::run(test::bin("ceac-logger") + " --config " + dir.file("logger.yaml") +
                             " --db " + dir.file("r.db") + " --domain 232 --duration 0.2");
    EXPECT_EQ(r.exit_code, 1) << bad << ": " << r.output;
    const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
    EXPECT_NE(r.output.find("key '" + key + "'"), std::string::npos) << bad << ": " << r.output;
  }
}

TEST(Logger, RecordsEverySampleAndExports) {
  test::TempDir dir;
  const std::string session = dir.file("S-P01");
  test::Process logger(test::bin("ceac-logger"),
                       {"--session-dir", session, "--domain", std::to_string(test::test_domain())},
                       dir.file("logger.log"));
  dds::Participant p = test::make_participant("test-session");
  test::LoggerHealth health(p);
  dds::Writer<dds::SessionEventTopic> events(p);
  dds::Writer<dds::MocapFrameTopic> frames(p);
  dds::Writer<dds::TaskStateTopic> states(p);
  dds::Writer<dds::ControllerStateTopic> controller(p);
  dds::Writer<dds::TaskCommandTopic> commands(p);
  ASSERT_TRUE(test::matched(events) && test::matched(frames) && test::matched(states) &&
              test::matched(controller) && test::matched(commands))
      << logger.log();
  ASSERT_TRUE(test::eventually([&] { return health.ok(); }, std::chrono::seconds(5)));
  // Discovery is asymmetric: the writers above can match the logger's readers before those have
  // matched them, and what is written meanwhile is lost to the recording. A reliable sample on a
  // topic this test does not count, from a writer created after the others, recorded by the
  // logger, shows that it has discovered this participant's writers (announced in order).
  dds::Writer<dds::TrackerCommandTopic> priming(p);
  ASSERT_TRUE(test::matched(priming)) << logger.log();
  ASSERT_TRUE(priming.write(msg::TrackerCommand{}));
  ASSERT_TRUE(test::eventually(
      [&] {
        return recording::StoreReader(session + "/recording.db")
                   .count(dds::TrackerCommandTopic::name) >= 1;
      },
      std::chrono::seconds(10)))
      << logger.log();

  const std::string trial = "prosthesis-drawing-large-MEDIUM-2";
  constexpr int kFrames = 400;  // 400 Hz for 1 s: "modest" for best effort on loopback
  msg::TaskCommand cmd;
  cmd.request_id(1);
  cmd.action(contracts::to_string(contracts::TaskAction::kStart));
  cmd.trial_id(trial);
  ASSERT_TRUE(commands.write(cmd));
  ASSERT_TRUE(events.write(test::trial_event(test::K::kTrialStart, trial, util::wall_ns())));
  // Not a synchronisation: the samples' source times lie strictly inside the trial's span.
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  for (int i = 0; i < kFrames; ++i) {
    const int64_t now = util::wall_ns();
    ASSERT_TRUE(states.write(test::task_state(i, now, 0)));
    ASSERT_TRUE(controller.write(test::controller_state(i, now, i % 3 ? 10.0 : 0.0)));
    ASSERT_TRUE(frames.write(test::circle_frame(i, now)));
    std::this_thread::sleep_for(std::chrono::microseconds(2500));  // the stimulus: 400 Hz
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // strictly inside the span
  ASSERT_TRUE(
      events.write(test::trial_event(test::K::kTrialEnd, trial, util::wall_ns(),
                                     {{"completion_time_s", 1.0}, {"result", "finished"}})));
  ASSERT_TRUE(events.write(test::trial_event(test::K::kTrialSkip, "prosthesis-drawing-large-FAST-1",
                                             util::wall_ns(), {{"reason", "fatigue"}})));
  // Reliable: acknowledged = in the logger's reader. Best effort: wait until the store has them
  // (read while the logger writes: WAL); "committed" alone counts the logger's own heartbeats too.
  for (auto* w : {events.native(), states.native(), commands.native()})
    EXPECT_EQ(w->wait_for_acknowledgments(dds::to_duration(5.0)), ReturnCode_t::RETCODE_OK);
  const std::string db = session + "/recording.db";
  EXPECT_TRUE(test::eventually(
      [&] {
        const recording::StoreReader store(db);
        const auto n = static_cast<uint64_t>(kFrames);
        return store.count(dds::MocapFrameTopic::name) >= n &&
               store.count(dds::ControllerStateTopic::name) >= n &&
               store.count(dds::TaskStateTopic::name) >= n &&
               store.count(dds::SessionEventTopic::name) >= 3;
      },
      std::chrono::seconds(5)))
      << "committed " << health.counter("committed");
  logger.kill(SIGINT);
  EXPECT_EQ(logger.wait(), 0) << logger.log();
  EXPECT_EQ(health.counter("lost"), 0u);
  EXPECT_EQ(health.counter("rejected"), 0u);
  EXPECT_EQ(health.counter("dropped_queue_full"), 0u);
  EXPECT_EQ(health.counter("write_errors"), 0u);

  recording::StoreReader store(session + "/recording.db");
  EXPECT_EQ(store.integrity_check(), "ok");
  // Reliable topics: exactly what was written. Best effort: equal on loopback at this rate.
  EXPECT_EQ(store.count(dds::TaskCommandTopic::name), 1u);
  EXPECT_EQ(store.count(dds::SessionEventTopic::name), 3u);
  EXPECT_EQ(store.count(dds::TaskStateTopic::name), static_cast<uint64_t>(kFrames));
  EXPECT_EQ(store.count(dds::MocapFrameTopic::name), static_cast<uint64_t>(kFrames));
  EXPECT_EQ(store.count(dds::ControllerStateTopic::name), static_cast<uint64_t>(kFrames));
  EXPECT_GT(store.count(dds::HeartbeatTopic::name), 0u);  // the logger's own, at least
  size_t table_topics = 0;  // every topic of the table is registered, recorded or not
  recording::for_each_topic([&](auto) { ++table_topics; });
  EXPECT_EQ(store.topics().size(), table_topics);
  // Self-describing: the IDL of every recorded type, and this logger run with its clean stop.
  for (const auto& t : store.topics()) {
    bool described = false;
    for (const auto& idl : store.idl())
      described =
          described || ("," + idl.types + ",").find("," + t.type + ",") != std::string::npos;
    EXPECT_TRUE(described) << t.type << " has no IDL in the recording";
  }
  const auto runs = store.logger_runs();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_GT(runs[0].start_ns, 0);
  EXPECT_GT(runs[0].stop_ns, runs[0].start_ns);
  // Samples carry the writer identity, sequence numbers and both timestamps.
  recording::Codec<dds::TaskStateTopic> codec;
  recording::SampleQuery q;
  q.topics = {dds::TaskStateTopic::name};
  int64_t expected_seq = 1;
  std::string guid;
  store.for_each(q, [&](const recording::TopicRow&, const recording::Record& r) {
    msg::TaskState s;
    EXPECT_TRUE(codec.deserialize(r.payload, s));
    EXPECT_EQ(s.request_id(), static_cast<uint64_t>(expected_seq - 1));
    EXPECT_EQ(r.seq, expected_seq++);
    EXPECT_EQ(r.writer_guid.size(), 32u);
    if (guid.empty()) guid = r.writer_guid;
    EXPECT_EQ(r.writer_guid, guid);
    EXPECT_GT(r.source_ns, 0);
    EXPECT_GE(r.receipt_ns, r.source_ns - 1'000'000);
    return true;
  });

  // Export and report.
  const auto exported = test::run(test::bin("ceac") + " export " + session);
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  std::ifstream csv(session + "/trials/" + trial + ".csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,", 0), 0u);
  size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, static_cast<size_t>(kFrames));
  const std::string index = test::read_file(session + "/trials.csv");
  EXPECT_NE(index.find(trial + ",P01,prosthesis,drawing"), std::string::npos) << index;
  EXPECT_EQ(index.find("FAST-1"), std::string::npos) << "skipped trials are not exported";
  EXPECT_NE(test::read_file(session + "/export.json").find("fatigue"), std::string::npos);
  const auto report = test::run(test::bin("ceac") + " report --no-figures --out " +
                                dir.file("report") + " " + session);
  EXPECT_TRUE(report.exit_code == 0 || report.exit_code == 3) << report.output;
  EXPECT_NE(test::read_file(dir.file("report/metrics.csv")).find(trial), std::string::npos);
}

}  // namespace
}  // namespace ceac
