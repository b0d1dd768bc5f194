#pragma once
// Every process reports its own health: a heartbeat on ceac/health/heartbeat at a fixed rate,
// from its own thread, with the service's counters and loop statistics.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "dds/endpoint.hpp"
#include "util/loop_stats.hpp"

namespace ceac::dds {

class HealthReporter {
 public:
  using CounterMap = std::map<std::string, uint64_t>;

  /// Throws DdsError if the writer cannot be created. Starts publishing at once.
  HealthReporter(Participant& participant, std::string service, double period_s = 0.5);
  ~HealthReporter();  ///< publishes a last SERVICE_STOPPING heartbeat

  void set_status(msg::ServiceStatus status, std::string detail = {});
  msg::ServiceStatus status() const;
  void set_counter(const std::string& name, uint64_t value);
  void add_counter(const std::string& name, uint64_t delta = 1);
  void set_loop(const util::LoopSnapshot& loop);
  /// Publishes now (e.g. on a state change) in addition to the periodic beat.
  void publish_now();

  uint64_t beats() const { return sequence_.load(); }
  /// Heartbeat readers matched (e.g. a running `ceac monitor`).
  int32_t matched() const { return writer_.matched(); }

 private:
  void run();
  void publish_locked();

  Writer<HeartbeatTopic> writer_;
  std::string service_;
  std::string host_;
  double period_s_;
  int64_t start_ns_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  msg::ServiceStatus status_ = msg::SERVICE_STARTING;
  std::string detail_;
  CounterMap counters_;
  util::LoopSnapshot loop_;
  std::atomic<uint64_t> sequence_{0};
  std::thread thread_;
};

/// The status of a service that relays an input stream: `flowing` (OK) once samples arrive,
/// `quiet` (DEGRADED) while none has come for quiet_after_ns. Before the first sample the
/// start-up status stays. Sets the status on changes only, so it can be updated every iteration.
class InputHealth {
 public:
  InputHealth(HealthReporter& health, std::string flowing, std::string quiet,
              int64_t quiet_after_ns = 500'000'000)
      : health_(health),
        flowing_(std::move(flowing)),
        quiet_(std::move(quiet)),
        quiet_after_ns_(quiet_after_ns) {}
  /// last_sample_mono_ns: when the newest sample arrived (0 = none yet).
  void update(int64_t last_sample_mono_ns, int64_t now_mono_ns);

 private:
  enum class State { kNone, kFlowing, kQuiet };
  HealthReporter& health_;
  std::string flowing_, quiet_;
  int64_t quiet_after_ns_;
  State state_ = State::kNone;
};

}  // namespace ceac::dds
