#pragma once
// Lossless CDR (de)serialization of a topic's samples with the topic's generated PubSubType, and
// the list of every topic of common/dds/topics.hpp (the logger records all of them).
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <string>
#include <vector>

#include "dds/topics.hpp"

namespace ceac::recording {

/// Serializer of one topic's type; keep one per thread (the PubSubType is not thread-safe).
template <typename TopicT>
class Codec {
 public:
  using Sample = typename TopicT::type;

  /// The CDR bytes (with the 4-byte encapsulation header) of `sample`, into `out`. False on error.
  bool serialize(const Sample& sample, std::vector<uint8_t>& out) {
    void* data = const_cast<Sample*>(&sample);
    const uint32_t size = pubsub_.getSerializedSizeProvider(data)();
    eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
    if (!pubsub_.serialize(data, &payload)) return false;
    out.assign(payload.data, payload.data + payload.length);
    return true;
  }
  /// False if the bytes are not a valid `Sample`.
  bool deserialize(const std::vector<uint8_t>& bytes, Sample& out) {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<uint32_t>(bytes.size());
    try {
      return pubsub_.deserialize(&payload, &out);
    } catch (...) {  // Fast CDR throws NotEnoughMemoryException on truncated input
      return false;
    }
  }
  std::string type_name() const { return pubsub_.getName(); }

 private:
  typename TopicT::pubsub pubsub_;
};

/// Calls f(Tag{}) for every topic of topics.hpp. Keep in step with topics.hpp (a test counts the
/// CEAC_TOPIC lines there and checks that this list has them all).
template <typename F>
void for_each_topic(F&& f) {
  f(dds::TrackerPoseTopic{});
  f(dds::TrunkAngleTopic{});
  f(dds::TrackerCommandTopic{});
  f(dds::ElbowCommandTopic{});
  f(dds::ElbowStateTopic{});
  f(dds::ControllerStateTopic{});
  f(dds::ControllerParametersTopic{});
  f(dds::HeartbeatTopic{});
  f(dds::MocapFrameTopic{});
  f(dds::TaskCommandTopic{});
  f(dds::TaskStateTopic{});
  f(dds::SessionEventTopic{});
  f(dds::TimeRequestTopic{});
  f(dds::TimeResponseTopic{});
  f(dds::ClockOffsetTopic{});
}

}  // namespace ceac::recording
