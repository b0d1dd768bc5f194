#pragma once
// The clock probe on DDS (docs/deployment.md "Clocks"): ClockResponder answers time requests
// with its host's clock (one per host: ceac-clock), ClockProber sends them and keeps the
// offset and round trip of every host that answers (`ceac monitor`; the laptop's
// ceac-clock --reference also publishes them as ClockOffset, which the logger records).
//
// Neither does any work on a DDS thread beyond a clock reading and a queue push: the answer and
// the maths run on the object's own thread (util::InboundQueue + Doorbell).
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "clock/clock_offset.hpp"
#include "dds/endpoint.hpp"
#include "util/inbound_queue.hpp"

namespace ceac::dds {

/// This machine's hostname ("unknown" if it cannot be read): what heartbeats and probes name.
std::string local_hostname();

class ClockResponder {
 public:
  /// Throws DdsError if an endpoint cannot be created. `host` names this host in the answers.
  ClockResponder(Participant& participant, std::string host,
                 clock::WallClock clock = clock::WallClock());
  ~ClockResponder();
  ClockResponder(const ClockResponder&) = delete;
  ClockResponder& operator=(const ClockResponder&) = delete;

  uint64_t answered() const { return answered_.load(); }
  uint64_t dropped() const { return queue_.dropped(); }

 private:
  struct Pending {
    msg::TimeRequest request;
    int64_t t2_ns = 0;
  };
  void run();

  std::string host_;
  clock::WallClock clock_;
  util::Doorbell bell_;
  util::InboundQueue<Pending> queue_{64, &bell_};
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> answered_{0};
  Writer<TimeResponseTopic> writer_;
  Reader<TimeRequestTopic> reader_;
  std::thread thread_;
};

/// What a prober knows of one host's clock.
struct HostClock {
  std::string host;
  clock::OffsetEstimate estimate;  ///< the window's best probe (the offset to use)
  clock::OffsetEstimate last;      ///< the latest probe
  uint64_t responses = 0;
  uint64_t refused = 0;               ///< impossible probes (a clock stepped mid-probe)
  double last_response_age_s = -1.0;  ///< since the last answer (monotonic, s); -1 never
};

class ClockProber {
 public:
  struct Options {
    double period_s = 1.0;  ///< one request to every host per period
    size_t window = 8;      ///< probes per host the estimate is taken from
    /// Publish each host's estimate on ClockOffset (the reference host's ceac-clock).
    bool publish_offsets = false;
    std::string reference_host;  ///< ClockOffset.reference_host; empty = local_hostname()
  };

  /// Throws DdsError if an endpoint cannot be created. `requester` must be unique among the
  /// probers of the domain (e.g. "ceac-monitor@laptop/1234").
  ClockProber(Participant& participant, std::string requester, clock::WallClock clock,
              Options options);
  ~ClockProber();
  ClockProber(const ClockProber&) = delete;
  ClockProber& operator=(const ClockProber&) = delete;

  std::vector<HostClock> hosts() const;
  uint64_t sent() const { return sent_.load(); }
  const std::string& requester() const { return requester_; }
  const clock::WallClock& clock() const { return clock_; }

 private:
  struct Answer {
    msg::TimeResponse response;
    int64_t t4_ns = 0;
    int64_t arrival_mono_ns = 0;
  };
  struct Host {
    clock::OffsetEstimator estimator;
    uint64_t responses = 0;
    int64_t last_mono_ns = 0;
  };
  void run();
  void take(const Answer& a);

  std::string requester_;
  clock::WallClock clock_;
  Options options_;
  util::Doorbell bell_;
  util::InboundQueue<Answer> queue_{256, &bell_};
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> sent_{0};
  mutable std::mutex mutex_;  // hosts_; never held across a DDS call
  std::map<std::string, Host> hosts_;
  Writer<TimeRequestTopic> requests_;
  std::unique_ptr<Writer<ClockOffsetTopic>> offsets_;
  Reader<TimeResponseTopic> responses_;
  std::thread thread_;
};

}  // namespace ceac::dds
