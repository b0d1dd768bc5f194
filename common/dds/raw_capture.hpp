#pragma once
// Capture of a topic's samples exactly as they arrived: the CDR payload (with its encapsulation
// header), never decoded and encoded again. The logger records every topic this way.
//
// RawTopicType<TopicT> is a Fast DDS TopicDataType registered under the topic type's real name
// (so it matches every writer of the topic), with the real type's key kind and size bound; its
// deserialize() only copies the SerializedPayload's bytes into a RawSample. A participant cannot
// hold the typed and the raw type of one topic: capture on a participant of its own.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <functional>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/qos.hpp"

namespace ceac::dds {

/// One sample as received.
struct RawSample {
  std::vector<uint8_t> bytes;  ///< the serialized payload: encapsulation + CDR
};

template <typename TopicT>
class RawTopicType : public fdds::TopicDataType {
 public:
  using Real = typename TopicT::pubsub;

  RawTopicType() {
    Real real;
    setName(real.getName());
    m_typeSize = real.m_typeSize;
    m_isGetKeyDefined = real.m_isGetKeyDefined;
  }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto& bytes = static_cast<const RawSample*>(data)->bytes;
    if (bytes.size() < 4 || bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<uint32_t>(bytes.size());
    payload->encapsulation = bytes[1] == 0 ? CDR_BE : CDR_LE;  // encapsulation id 0x0000 / 0x0001
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    static_cast<RawSample*>(data)->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  /// Only for a sample that came without its key hash (Fast DDS writers send it): the key is
  /// the real type's, from the decoded bytes.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override {
    if (!m_isGetKeyDefined) return false;
    const auto& bytes = static_cast<const RawSample*>(data)->bytes;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<uint32_t>(bytes.size());
    Real real;
    typename TopicT::type sample;
    try {
      if (!real.deserialize(&payload, &sample)) return false;
    } catch (...) {  // Fast CDR throws on truncated input
      return false;
    }
    return real.getKey(&sample, handle, force_md5);
  }
};

/// A captured sample and where it came from.
struct CapturedSample {
  std::vector<uint8_t> payload;  ///< as received (RawSample::bytes)
  int64_t source_ns = 0;         ///< the writer's source timestamp
  std::array<uint8_t, 16> writer_guid{};
  int64_t seq = 0;  ///< the writer's sequence number
};

/// The topic-independent face of a capture, for a list of them.
class AnyCapture {
 public:
  virtual ~AnyCapture() = default;
  virtual uint64_t lost() const = 0;
  virtual uint64_t rejected() const = 0;
  virtual int32_t matched() const = 0;
  virtual uint64_t received() const = 0;
};

/// Every sample of one topic, handed to `on_sample` on the Fast DDS listener thread (keep it
/// short: enqueue). Counts lost / rejected samples and matched writers.
template <typename TopicT>
class TopicCapture : public AnyCapture, private fdds::DataReaderListener {
 public:
  using Callback = std::function<void(CapturedSample&&)>;

  /// Throws DdsError if the reader cannot be created.
  TopicCapture(Participant& p, Callback on_sample)
      : participant_(p), on_sample_(std::move(on_sample)) {
    fdds::Topic* topic = p.topic<RawTopicType<TopicT>>(TopicT::name);
    reader_ = p.subscriber()->create_datareader(topic, qos(p), this, fdds::StatusMask::all());
    if (reader_ == nullptr)
      throw DdsError(std::string("cannot create DDS capture reader on ") + TopicT::name);
  }
  ~TopicCapture() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  TopicCapture(const TopicCapture&) = delete;
  TopicCapture& operator=(const TopicCapture&) = delete;

  uint64_t lost() const override { return lost_.load(); }
  uint64_t rejected() const override { return rejected_.load(); }
  int32_t matched() const override { return matched_.load(); }
  uint64_t received() const override { return received_.load(); }

  /// KEEP_ALL, no deadline; reliable where the topic is (a RELIABLE reader would not match the
  /// BEST_EFFORT control-path writers). Durability stays the topic's: transient-local topics hand
  /// a late-starting capture their history. The resource limits are set here because KEEP_ALL
  /// needs max_samples >= max_instances x per-instance (keyed topics: several mocap sources, one
  /// heartbeat instance per service). An XML data_reader profile named like the topic gives
  /// reliability and durability (to match the deployment's writers), but never the history or
  /// the deadline: a capture keeps everything.
  static fdds::DataReaderQos qos(Participant& p) {
    EndpointOptions o;
    o.deadline_s = 0.0;  // none, even where a profile gives one (reader_qos)
    o.history_depth = 1;
    o.reliable = TopicT::qos.reliable ? 1 : 0;
    fdds::DataReaderQos q = reader_qos(p, TopicT::name, TopicT::qos, o);
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_instances = 100;
    q.resource_limits().max_samples_per_instance = 2000;
    q.resource_limits().max_samples = 200000;
    q.resource_limits().allocated_samples = 1000;
    return q;
  }

 private:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      CapturedSample c;
      c.payload = std::move(sample_.bytes);
      c.source_ns = static_cast<int64_t>(info.source_timestamp.seconds()) * 1'000'000'000 +
                    info.source_timestamp.nanosec();
      const auto& guid = info.sample_identity.writer_guid();
      std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, c.writer_guid.begin());
      std::copy(guid.entityId.value, guid.entityId.value + 4, c.writer_guid.begin() + 12);
      c.seq = static_cast<int64_t>(info.sample_identity.sequence_number().to64long());
      on_sample_(std::move(c));
    }
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    lost_.store(static_cast<uint64_t>(s.total_count));
  }
  void on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& s) override {
    rejected_.store(static_cast<uint64_t>(s.total_count));
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }

  Participant& participant_;
  Callback on_sample_;
  RawSample sample_;  // used only on the reader's listener thread
  std::atomic<uint64_t> lost_{0}, rejected_{0}, received_{0};
  std::atomic<int32_t> matched_{0};
  fdds::DataReader* reader_ = nullptr;
};

}  // namespace ceac::dds
