#pragma once
// Typed, checked DDS writers and readers for the topics of topics.hpp.
//
//   Writer<TrunkAngleTopic> out(participant);            out.write(sample);
//   Reader<TrunkAngleTopic> in(participant, [](const msg::TrunkAngle& s, const SampleInfo& i)
//   {...});
//
// Every writer has a DataWriterListener attached (Fast DDS 2.9.1 crashes on an offered deadline
// miss with only a participant listener). Status events are counted and optionally handed to
// callbacks, which run on a Fast DDS thread: keep them short and non-blocking.
#include <atomic>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <functional>
#include <string>

#include "dds/participant.hpp"
#include "dds/qos.hpp"
#include "dds/topics.hpp"

namespace ceac::dds {

struct WriterCounters {
  std::atomic<uint64_t> written{0};
  std::atomic<uint64_t> write_failures{0};
  std::atomic<uint64_t> deadline_missed{0};
  std::atomic<int32_t> matched{0};
};

template <typename TopicT>
class Writer : private fdds::DataWriterListener {
 public:
  using Sample = typename TopicT::type;

  /// Called (on a Fast DDS thread) with the total count of missed offered deadlines.
  using DeadlineCallback = std::function<void(uint32_t)>;

  /// Throws DdsError if the topic or the writer cannot be created.
  explicit Writer(Participant& participant, EndpointOptions options = {},
                  std::string topic_name = TopicT::name, DeadlineCallback on_deadline_missed = {})
      : participant_(participant), deadline_cb_(std::move(on_deadline_missed)) {
    fdds::Topic* topic = participant.topic<typename TopicT::pubsub>(topic_name);
    writer_ = participant.publisher()->create_datawriter(
        topic, writer_qos(participant, topic_name.c_str(), TopicT::qos, options), this,
        fdds::StatusMask::all());
    if (writer_ == nullptr) throw DdsError("cannot create DDS writer on " + topic_name);
  }
  ~Writer() override {
    writer_->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// False if DDS refused the sample (counted); never throws.
  bool write(const Sample& sample) {
    if (writer_->write(const_cast<Sample*>(&sample))) {
      counters_.written.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    counters_.write_failures.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  const WriterCounters& counters() const { return counters_; }
  int32_t matched() const { return counters_.matched.load(); }
  fdds::DataWriter* native() const { return writer_; }

 private:
  void on_offered_deadline_missed(fdds::DataWriter*,
                                  const fdds::OfferedDeadlineMissedStatus& status) override {
    counters_.deadline_missed.store(status.total_count);
    if (deadline_cb_) deadline_cb_(static_cast<uint32_t>(status.total_count));
  }
  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& status) override {
    counters_.matched.store(status.current_count);
  }

  Participant& participant_;
  DeadlineCallback deadline_cb_;  // set before the writer exists: no race with the listener
  fdds::DataWriter* writer_ = nullptr;
  WriterCounters counters_;
};

struct ReaderCounters {
  std::atomic<uint64_t> received{0};
  std::atomic<uint64_t> deadline_missed{0};
  std::atomic<uint64_t> samples_lost{0};
  std::atomic<uint64_t> samples_rejected{0};
  std::atomic<int32_t> matched{0};
};

template <typename TopicT>
class Reader : private fdds::DataReaderListener {
 public:
  using Sample = typename TopicT::type;
  using Callback = std::function<void(const Sample&, const fdds::SampleInfo&)>;

  /// Callbacks run on a Fast DDS thread; they are fixed at construction (no race with it).
  struct Callbacks {
    Callback on_sample;
    std::function<void(uint32_t)> on_deadline_missed;  ///< total missed requested deadlines
    std::function<void(int32_t)> on_matched;           ///< publications matched now
  };

  /// Throws DdsError if the topic or the reader cannot be created.
  Reader(Participant& participant, Callback on_sample, EndpointOptions options = {},
         std::string topic_name = TopicT::name)
      : Reader(participant, Callbacks{std::move(on_sample), {}, {}}, options,
               std::move(topic_name)) {}

  Reader(Participant& participant, Callbacks callbacks, EndpointOptions options = {},
         std::string topic_name = TopicT::name)
      : participant_(participant), callbacks_(std::move(callbacks)) {
    fdds::Topic* topic = participant.topic<typename TopicT::pubsub>(topic_name);
    reader_ = participant.subscriber()->create_datareader(
        topic, reader_qos(participant, topic_name.c_str(), TopicT::qos, options), this,
        fdds::StatusMask::all());
    if (reader_ == nullptr) throw DdsError("cannot create DDS reader on " + topic_name);
  }
  ~Reader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const ReaderCounters& counters() const { return counters_; }
  int32_t matched() const { return counters_.matched.load(); }
  fdds::DataReader* native() const { return reader_; }

 private:
  void on_data_available(fdds::DataReader* reader) override {
    Sample sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      counters_.received.fetch_add(1, std::memory_order_relaxed);
      if (callbacks_.on_sample) callbacks_.on_sample(sample, info);
    }
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus& status) override {
    counters_.deadline_missed.store(status.total_count);
    if (callbacks_.on_deadline_missed)
      callbacks_.on_deadline_missed(static_cast<uint32_t>(status.total_count));
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) override {
    counters_.samples_lost.store(status.total_count);
  }
  void on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& status) override {
    counters_.samples_rejected.store(status.total_count);
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    counters_.matched.store(status.current_count);
    if (callbacks_.on_matched) callbacks_.on_matched(status.current_count);
  }

  Participant& participant_;
  Callbacks callbacks_;
  fdds::DataReader* reader_ = nullptr;
  ReaderCounters counters_;
};

}  // namespace ceac::dds
