#include "recording/player.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/participant_prefix.hpp"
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

using Prefix = dds::ParticipantPrefix;

/// Listens for controllers on the domain: their heartbeats, and the elbow backend their
/// participant (same GUID prefix) publishes on ceac/elbow/state.
class ControllerWatch {
 public:
  explicit ControllerWatch(dds::Participant& p)
      : self_(dds::participant_prefix(p)),
        beats_(p, [this](const msg::Heartbeat& h,
                         const dds::fdds::SampleInfo& info) { on_beat(h, info); }),
        states_(
            p,
            [this](const msg::ElbowState& s, const dds::fdds::SampleInfo& info) {
              on_state(s, info);
            },
            no_deadline()) {}

  /// Live controllers not known to be simulated.
  std::vector<LiveController> unsafe() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<LiveController> out;
    for (const auto& [prefix, seen] : seen_)
      if (seen.controller && seen.live && !seen.c.simulated()) out.push_back(seen.c);
    return out;
  }

 private:
  struct Seen {
    LiveController c;
    bool controller = false;  // a ceac-controller heartbeat came from this participant
    bool live = false;        // its last heartbeat was not SERVICE_STOPPING
  };
  static dds::EndpointOptions no_deadline() {
    dds::EndpointOptions o;
    o.deadline_s = 0.0;
    return o;
  }
  void on_beat(const msg::Heartbeat& h, const dds::fdds::SampleInfo& info) {
    if (h.service().rfind(kControllerService, 0) != 0) return;
    const Prefix from = dds::writer_participant(info);
    if (from == self_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    Seen& s = seen_[from];
    s.controller = true;
    s.live = h.status() != msg::SERVICE_STOPPING;
    s.c.host = h.host();
    s.c.pid = h.pid();
  }
  void on_state(const msg::ElbowState& e, const dds::fdds::SampleInfo& info) {
    const Prefix from = dds::writer_participant(info);
    if (from == self_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    seen_[from].c.backend = e.backend();
  }

  const Prefix self_;
  mutable std::mutex mutex_;
  std::map<Prefix, Seen> seen_;
  // Last: their callbacks use the members above, from the moment they exist.
  dds::Reader<dds::HeartbeatTopic> beats_;
  dds::Reader<dds::ElbowStateTopic> states_;
};

std::string describe(const std::vector<LiveController>& controllers) {
  std::string out;
  for (const auto& c : controllers) out += (out.empty() ? "" : "; ") + c.describe();
  return out;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

const std::vector<std::string>& control_topics() {
  static const std::vector<std::string> topics{dds::TrunkAngleTopic::name,
                                               dds::ControllerParametersTopic::name,
                                               dds::TrackerCommandTopic::name};
  return topics;
}

bool is_control_topic(const std::string& name) {
  const auto& c = control_topics();
  return std::find(c.begin(), c.end(), name) != c.end();
}

std::string LiveController::describe() const {
  return std::string(kControllerService) + " pid " + std::to_string(pid) + " on host '" + host +
         "', elbow backend " + (backend.empty() ? "not heard" : "'" + backend + "'");
}

PlayResult play(dds::Participant& participant, const std::string& db_path,
                const PlayOptions& options, const std::function<bool()>& stop) {
  StoreReader store(db_path);
  PlayResult result;
  std::vector<std::string> wanted = options.topics;
  std::vector<std::string> known;
  for_each_topic([&](auto tag) { known.push_back(decltype(tag)::name); });
  auto add = [&](const std::string& name) {
    if (std::find(wanted.begin(), wanted.end(), name) == wanted.end()) wanted.push_back(name);
  };
  if (wanted.empty()) {
    for (const auto& t : store.topics()) {
      if (t.name == dds::HeartbeatTopic::name) continue;
      if (is_control_topic(t.name) && !options.control_topics) {
        result.control_topics_left_out.push_back(t.name);
        continue;
      }
      wanted.push_back(t.name);
    }
  } else {
    for (const auto& w : wanted)
      if (std::find(known.begin(), known.end(), w) == known.end())
        throw StoreError("unknown topic '" + w + "' (not in the topic table)");
    if (options.control_topics)
      for (const auto& t : store.topics())
        if (is_control_topic(t.name)) add(t.name);
  }

  // Before any writer exists: a control-path topic is played only where no controller but a
  // simulated one listens.
  std::vector<std::string> control_wanted;
  for (const auto& w : wanted)
    if (is_control_topic(w)) control_wanted.push_back(w);
  std::unique_ptr<ControllerWatch> watch;
  if (!control_wanted.empty()) {
    watch = std::make_unique<ControllerWatch>(participant);
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(options.controller_wait_s));
    while (std::chrono::steady_clock::now() < until && !(stop && stop()))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (const auto live = watch->unsafe(); !live.empty())
      throw LiveControllerError(
          "refusing to play the control-path topics " + join(control_wanted) +
          ": a controller not known to be simulated is live on the domain (" + describe(live) +
          "). A real controller follows a replayed trunk angle once its own tracker has been "
          "silent for 1 s. Its heartbeat does not say sim or real: only a controller whose elbow "
          "states say backend 'sim' is taken as simulated. Stop it, or play on another --domain");
  }
  std::map<std::string, std::unique_ptr<AnyWriter>> writers;
  for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    if (std::find(wanted.begin(), wanted.end(), Tag::name) != wanted.end())
      writers[Tag::name] = std::make_unique<TypedWriter<Tag>>(participant);
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(options.discovery_wait_s));

  SampleQuery q;
  q.topics = wanted;
  q.order_by_receipt = true;
  const auto start = std::chrono::steady_clock::now();
  int64_t first_ns = -1;
  // Set when a controller that is not simulated appears while control-path topics play.
  auto controller_appeared = [&] {
    if (!watch) return false;
    const auto live = watch->unsafe();
    if (live.empty()) return false;
    result.stopped_for_controller = describe(live);
    return true;
  };
  store.for_each(q, [&](const TopicRow& topic, const Record& r) {
    if ((stop && stop()) || controller_appeared()) return false;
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
        if ((stop && stop()) || controller_appeared()) return false;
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
