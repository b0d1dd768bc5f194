// dds::TopicCapture (the logger's capture) against typed writers on real participants: the bytes
// it hands over are the writer's CDR as sent, which the typed Codec (`ceac play`, export) decodes
// to the written sample, for a reliable topic and for keyed ones (several instances), with the
// writer's identity and sequence numbers; no sample is decoded on the way.
#include <gtest/gtest.h>

#include <mutex>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/raw_capture.hpp"
#include "dds_support.hpp"
#include "recording/codec.hpp"
#include "support.hpp"
#include "synthetic.hpp"
#include "util/clock.hpp"

namespace ceac {
namespace {

using namespace std::chrono_literals;
using test::participant_options;

/// Everything one capture handed over.
class Captured {
 public:
  std::function<void(dds::CapturedSample&&)> sink() {
    return [this](dds::CapturedSample&& c) {
      std::lock_guard<std::mutex> lock(mutex_);
      all_.push_back(std::move(c));
    };
  }
  std::vector<dds::CapturedSample> all() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_;
  }
  size_t size() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_.size();
  }

 private:
  std::mutex mutex_;
  std::vector<dds::CapturedSample> all_;
};

TEST(RawCapture, TypeHasTheRealNameKeyKindAndBound) {
  dds::RawTopicType<dds::MocapFrameTopic> raw;
  dds::MocapFrameTopic::pubsub real;
  EXPECT_EQ(std::string(raw.getName()), std::string(real.getName()));
  EXPECT_EQ(raw.m_isGetKeyDefined, real.m_isGetKeyDefined);
  EXPECT_TRUE(raw.m_isGetKeyDefined);  // keyed by source: a mismatch would not match writers
  EXPECT_EQ(raw.m_typeSize, real.m_typeSize);
  dds::RawTopicType<dds::TaskStateTopic> unkeyed;
  EXPECT_EQ(unkeyed.m_isGetKeyDefined, dds::TaskStateTopic::pubsub().m_isGetKeyDefined);

  // The key of a raw sample (used only without the writer's key hash) is the real type's.
  recording::Codec<dds::MocapFrameTopic> codec;
  const msg::MocapFrame f = test::circle_frame(3, util::wall_ns());
  dds::RawSample sample;
  ASSERT_TRUE(codec.serialize(f, sample.bytes));
  eprosima::fastrtps::rtps::InstanceHandle_t from_raw, from_real;
  ASSERT_TRUE(raw.getKey(&sample, &from_raw, false));
  msg::MocapFrame copy = f;
  ASSERT_TRUE(real.getKey(&copy, &from_real, false));
  EXPECT_EQ(from_raw, from_real);
  dds::RawSample garbage;
  garbage.bytes = {0, 1, 0, 0, 0xff};
  EXPECT_FALSE(raw.getKey(&garbage, &from_raw, false));

  // deserialize() copies the payload as it is, padding included (a decode + encode would zero
  // the two alignment bytes after "abc-d\0" and keep its own length).
  const std::vector<uint8_t> odd = {0, 1, 0, 0, 6, 0, 0, 0, 'a', 'b', 'c', '-', 'd', 0, 0xee, 0xee};
  eprosima::fastrtps::rtps::SerializedPayload_t in(static_cast<uint32_t>(odd.size()));
  std::memcpy(in.data, odd.data(), odd.size());
  in.length = static_cast<uint32_t>(odd.size());
  dds::RawSample taken;
  ASSERT_TRUE(raw.deserialize(&in, &taken));
  EXPECT_EQ(taken.bytes, odd);

  // serialize() writes the bytes back as they are.
  eprosima::fastrtps::rtps::SerializedPayload_t payload(raw.getSerializedSizeProvider(&sample)());
  ASSERT_TRUE(raw.serialize(&sample, &payload));
  EXPECT_EQ(std::vector<uint8_t>(payload.data, payload.data + payload.length), sample.bytes);
}

TEST(RawCapture, HandsOverTheWrittenBytesExactly) {
  dds::Participant writer_side(participant_options("test-raw-writer"));
  dds::Participant capture_side(participant_options("test-raw-capture"));
  Captured states, frames, beats;
  dds::TopicCapture<dds::TaskStateTopic> state_capture(capture_side, states.sink());
  dds::TopicCapture<dds::MocapFrameTopic> frame_capture(capture_side, frames.sink());
  dds::TopicCapture<dds::HeartbeatTopic> beat_capture(capture_side, beats.sink());
  dds::Writer<dds::TaskStateTopic> state_out(writer_side);
  dds::Writer<dds::MocapFrameTopic> frame_out(writer_side);
  dds::Writer<dds::HeartbeatTopic> beat_out(writer_side);
  ASSERT_TRUE(test::eventually(
      [&] {
        return state_out.matched() > 0 && frame_out.matched() > 0 && beat_out.matched() > 0 &&
               state_capture.matched() > 0 && frame_capture.matched() > 0 &&
               beat_capture.matched() > 0;
      },
      10s));

  constexpr int kN = 50;
  std::vector<msg::TaskState> sent_states;
  std::vector<msg::MocapFrame> sent_frames;
  std::vector<msg::Heartbeat> sent_beats;
  for (int i = 0; i < kN; ++i) {
    msg::TaskState s = test::task_state(static_cast<uint64_t>(i), util::wall_ns(), i % 4);
    s.trial_id("trial-" + std::to_string(i % 7));  // strings of several lengths (padding)
    s.event(i % 5 == 0 ? "finished" : "");
    ASSERT_TRUE(state_out.write(s));
    sent_states.push_back(s);
    msg::MocapFrame f = test::circle_frame(static_cast<uint64_t>(i), util::wall_ns());
    f.source_id(i % 2 ? "sim" : "optitrack-b");  // two instances
    ASSERT_TRUE(frame_out.write(f));
    sent_frames.push_back(f);
    msg::Heartbeat h;
    h.service(i % 3 ? "svc-a" : "service-b");
    h.detail(std::string(static_cast<size_t>(i % 9), 'x'));
    ASSERT_TRUE(beat_out.write(h));
    sent_beats.push_back(h);
    std::this_thread::sleep_for(1ms);  // best-effort mocap on loopback: a modest rate
  }
  ASSERT_TRUE(test::eventually(
      [&] { return states.size() == kN && frames.size() == kN && beats.size() == kN; }, 10s))
      << states.size() << " " << frames.size() << " " << beats.size();

  // The writer's bytes, except the CDR alignment padding after a string: Fast CDR leaves those
  // bytes as they were in the writer's reused payload buffer (a fresh encode has zeros there).
  // So: the same length, the same sample when decoded, the same bytes once re-encoded, and
  // byte-identical where no padding varies (TaskState's trial ids here are all 7 characters).
  auto check = [](auto topic, const auto& sent, std::vector<dds::CapturedSample> got,
                  bool identical) {
    using Topic = decltype(topic);
    recording::Codec<Topic> codec;
    ASSERT_EQ(got.size(), sent.size());
    for (size_t i = 0; i < sent.size(); ++i) {
      std::vector<uint8_t> expected;
      ASSERT_TRUE(codec.serialize(sent[i], expected));
      EXPECT_EQ(got[i].payload.size(), expected.size()) << Topic::name << " sample " << i;
      if (identical) {
        EXPECT_EQ(got[i].payload, expected) << Topic::name << " sample " << i;
      }
      typename Topic::type decoded;
      ASSERT_TRUE(codec.deserialize(got[i].payload, decoded));
      EXPECT_EQ(decoded, sent[i]) << Topic::name << " sample " << i;
      std::vector<uint8_t> again;
      ASSERT_TRUE(codec.serialize(decoded, again));
      EXPECT_EQ(again, expected) << Topic::name << " sample " << i;
      EXPECT_EQ(got[i].seq, static_cast<int64_t>(i + 1));
      EXPECT_GT(got[i].source_ns, 0);
      EXPECT_EQ(got[i].writer_guid, got[0].writer_guid);
    }
  };
  check(dds::TaskStateTopic{}, sent_states, states.all(), true);
  check(dds::MocapFrameTopic{}, sent_frames, frames.all(), false);
  check(dds::HeartbeatTopic{}, sent_beats, beats.all(), false);
  EXPECT_EQ(state_capture.received(), static_cast<uint64_t>(kN));
  EXPECT_EQ(state_capture.lost(), 0u);
  EXPECT_EQ(state_capture.rejected(), 0u);
}

}  // namespace
}  // namespace ceac
