// ceac play republishes a recording: a subscriber receives the same samples, in order, at the
// recording's timing scaled by --speed.
#include <gtest/gtest.h>

#include <mutex>

#include "logger_harness.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "synthetic.hpp"

namespace ceac {
namespace {

TEST(Play, RepublishesInOrderAtTheRecordedTiming) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  constexpr int kStates = 200;
  constexpr int64_t kSpacingNs = 5'000'000;  // 1 s of recording
  {
    recording::StoreWriter store(db);
    recording::Codec<dds::TaskStateTopic> codec;
    recording::Codec<dds::MocapFrameTopic> frames;
    const int64_t id = store.topic_id(dds::TaskStateTopic::name, codec.type_name());
    const int64_t fid = store.topic_id(dds::MocapFrameTopic::name, frames.type_name());
    std::vector<recording::Record> batch;
    for (int i = 0; i < kStates; ++i) {
      recording::Record r;
      r.topic_id = id;
      r.source_ns = r.receipt_ns = 1'000'000'000 + i * kSpacingNs;
      r.writer_guid = std::string(32, 'b');
      r.seq = i + 1;
      codec.serialize(test::task_state(1000 + i, r.source_ns, i % 9), r.payload);
      batch.push_back(r);
      r.topic_id = fid;
      frames.serialize(test::circle_frame(i, r.source_ns), r.payload);
      batch.push_back(std::move(r));
    }
    ASSERT_TRUE(store.write_batch(batch).ok);
  }
  dds::Participant p = test::make_participant("test-play");
  std::mutex mutex;
  std::vector<msg::TaskState> received;
  std::vector<std::chrono::steady_clock::time_point> times;
  dds::EndpointOptions keep_all;
  keep_all.history_depth = 0;
  dds::Reader<dds::TaskStateTopic> reader(
      p,
      [&](const msg::TaskState& s, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        received.push_back(s);
        times.push_back(std::chrono::steady_clock::now());
      },
      keep_all);
  std::atomic<int> frames_received{0};
  dds::Reader<dds::MocapFrameTopic> frame_reader(
      p, [&](const msg::MocapFrame&, const dds::fdds::SampleInfo&) { ++frames_received; });
  test::Process play(test::bin("ceac"),
                     {"play", dir.path().string(), "--speed", "2", "--wait", "1.5", "--domain",
                      std::to_string(test::test_domain()), "--topics", "ceac/task/state"},
                     dir.file("play.log"));
  EXPECT_EQ(play.wait(std::chrono::seconds(20)), 0) << play.log();
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(received.size(), static_cast<size_t>(kStates)) << play.log();
  for (int i = 0; i < kStates; ++i) {
    EXPECT_EQ(received[i], test::task_state(1000 + i, 1'000'000'000 + i * kSpacingNs, i % 9))
        << "sample " << i;
  }
  // 1 s recorded at speed 2: about 0.5 s between first and last.
  const double span_s = std::chrono::duration<double>(times.back() - times.front()).count();
  EXPECT_GT(span_s, 0.4);
  EXPECT_LT(span_s, 0.9);
  EXPECT_EQ(frames_received.load(), 0) << "--topics filters";
}

}  // namespace
}  // namespace ceac
