#pragma once
// Every process reports its own health: a heartbeat on ceac/health/heartbeat at a fixed rate,
// from its own thread, with the service's counters and loop statistics.
//
// Real-time safe for its callers: set_status(), set_counter(), add_counter() and set_loop() only
// update memory under a mutex that is never held across a DDS call (the heartbeat thread copies
// the state under it, then writes outside it), and a status change wakes the heartbeat thread
// instead of publishing on the caller's thread. A control loop can also hand its counters over
// as atomics (add_counter_source): the heartbeat thread reads them, the loop takes no lock at
// all for them. So a heartbeat write that blocks (a reliable writer waiting on a slow reader,
// a stalled transport) never stalls the caller.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "util/loop_stats.hpp"

namespace ceac::dds {

class HealthReporter {
 public:
  using CounterMap = std::map<std::string, uint64_t>;
  /// Publishes one heartbeat; the DDS writer by default. Tests inject one that blocks.
  using Sink = std::function<void(const msg::Heartbeat&)>;

  /// Throws DdsError if the writer cannot be created. Starts publishing at once.
  HealthReporter(Participant& participant, std::string service, double period_s = 0.5);
  /// The same, publishing through `sink` instead of the heartbeat topic (no DDS entity).
  HealthReporter(Sink sink, std::string service, double period_s = 0.5);
  ~HealthReporter();  ///< publishes a last SERVICE_STOPPING heartbeat

  /// Never blocks on DDS. A change (status or detail) is published by the heartbeat thread
  /// at once, in addition to the periodic beat. Every change gets a beat of its own, in order,
  /// even when the next change follows before the thread wakes: a FAULT that lasts a
  /// millisecond still reaches the monitors. While the writer is blocked at most
  /// kMaxPendingChanges wait; beyond that the oldest non-FAULT one is dropped (and counted).
  void set_status(msg::ServiceStatus status, std::string detail = {});
  msg::ServiceStatus status() const;
  void set_counter(const std::string& name, uint64_t value);
  void add_counter(const std::string& name, uint64_t delta = 1);
  /// A counter the heartbeat thread reads itself at every beat (e.g. a loop's atomic): the
  /// owner of `value` keeps it alive as long as this reporter.
  void add_counter_source(const std::string& name, const std::atomic<uint64_t>* value);
  void set_loop(const util::LoopSnapshot& loop);
  /// Publishes now, on the caller's thread, and returns once it is written (e.g. a last FAULT
  /// before the process exits). Not for a control loop: it waits for the DDS write.
  void publish_now();

  uint64_t beats() const { return sequence_.load(); }
  /// Status or detail changes so far (each one is published by the heartbeat thread).
  uint64_t status_changes() const { return status_changes_.load(); }
  /// Changes that were never published on their own because kMaxPendingChanges were waiting.
  uint64_t status_changes_dropped() const { return status_changes_dropped_.load(); }
  static constexpr size_t kMaxPendingChanges = 16;
  /// Heartbeat readers matched (e.g. a running `ceac monitor`); 0 with a custom sink.
  int32_t matched() const { return writer_ ? writer_->matched() : 0; }

 private:
  void start();
  void run();
  struct StatusChange {
    msg::ServiceStatus status;
    std::string detail;
  };
  /// Copies the state under the mutex (short), then publishes outside it; with `change`, that
  /// status and detail instead of the current ones.
  void publish(const StatusChange* change = nullptr);

  std::unique_ptr<Writer<HeartbeatTopic>> writer_;
  Sink sink_;
  std::string service_;
  std::string host_;
  double period_s_;
  int64_t start_ns_;
  mutable std::mutex mutex_;  // the state below; never held across a DDS call
  std::condition_variable wake_;
  bool stop_ = false;
  std::deque<StatusChange> pending_;  // changes not yet published, oldest first
  msg::ServiceStatus status_ = msg::SERVICE_STARTING;
  std::string detail_;
  CounterMap counters_;
  std::vector<std::pair<std::string, const std::atomic<uint64_t>*>> counter_sources_;
  util::LoopSnapshot loop_;
  std::mutex publish_mutex_;  // one heartbeat write at a time (thread + publish_now)
  std::atomic<uint64_t> sequence_{0};
  std::atomic<uint64_t> status_changes_{0};
  std::atomic<uint64_t> status_changes_dropped_{0};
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
