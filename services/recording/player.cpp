#include "recording/player.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

#include "dds/endpoint.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"

namespace ceac::recording {

namespace {

class AnyWriter {
 public:
  virtual ~AnyWriter() = default;
  /// 0 ok, 1 undecodable, 2 write refused.
  virtual int write(const std::vector<uint8_t>& payload) = 0;
  virtual void wait_acks(double timeout_s) = 0;
};

template <typename TopicT>
class TypedWriter : public AnyWriter {
 public:
  explicit TypedWriter(dds::Participant& p) : writer_(p) {}
  int write(const std::vector<uint8_t>& payload) override {
    if (!codec_.deserialize(payload, sample_)) return 1;
    return writer_.write(sample_) ? 0 : 2;
  }
  void wait_acks(double timeout_s) override {
    writer_.native()->wait_for_acknowledgments(dds::to_duration(timeout_s));
  }

 private:
  dds::Writer<TopicT> writer_;
  Codec<TopicT> codec_;
  typename TopicT::type sample_;
};

}  // namespace

PlayResult play(dds::Participant& participant, const std::string& db_path,
                const PlayOptions& options, const std::function<bool()>& stop) {
  StoreReader store(db_path);
  std::vector<std::string> wanted = options.topics;
  std::vector<std::string> known;
  for_each_topic([&](auto tag) { known.push_back(decltype(tag)::name); });
  if (wanted.empty()) {
    for (const auto& t : store.topics())
      if (t.name != dds::HeartbeatTopic::name) wanted.push_back(t.name);
  } else {
    for (const auto& w : wanted)
      if (std::find(known.begin(), known.end(), w) == known.end())
        throw StoreError("unknown topic '" + w + "' (not in the topic table)");
  }
  std::map<std::string, std::unique_ptr<AnyWriter>> writers;
  for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    if (std::find(wanted.begin(), wanted.end(), Tag::name) != wanted.end())
      writers[Tag::name] = std::make_unique<TypedWriter<Tag>>(participant);
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(options.discovery_wait_s));

  PlayResult result;
  SampleQuery q;
  q.topics = wanted;
  q.order_by_receipt = true;
  const auto start = std::chrono::steady_clock::now();
  int64_t first_ns = -1;
  store.for_each(q, [&](const TopicRow& topic, const Record& r) {
    if (stop && stop()) return false;
    auto it = writers.find(topic.name);
    if (it == writers.end()) {
      ++result.unknown_topics;
      return true;
    }
    if (first_ns < 0) first_ns = r.receipt_ns;
    if (options.speed > 0) {
      const double offset_s = static_cast<double>(r.receipt_ns - first_ns) * 1e-9 / options.speed;
      const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(offset_s));
      // Sleep in short slices so a stop request is honoured during long gaps.
      while (std::chrono::steady_clock::now() < due) {
        if (stop && stop()) return false;
        std::this_thread::sleep_until(
            std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(100)));
      }
    }
    switch (it->second->write(r.payload)) {
      case 0:
        ++result.published[topic.name];
        break;
      case 1:
        ++result.undecodable;
        break;
      default:
        ++result.write_failures;
    }
    return true;
  });
  for (auto& [name, w] : writers) w->wait_acks(options.ack_timeout_s);
  result.duration_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ceac::recording
