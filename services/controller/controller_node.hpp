#pragma once
// ceac-controller's node: everything the controller service does between its DDS readers and
// its DDS writers, with no DDS (ros2_control's controller manager, in small):
//
//   DDS callbacks ──push_trunk / push_parameters──▶ InboundQueue ──▶ iterate():
//       drain → parameter policy → read elbow → source lock + staleness → law → limits → write
//       → Iteration (what the service publishes, on its own publisher thread)
//   watchdog thread: a loop stalled past watchdog_s stops the motor without waiting for the loop
//
// The loop thread never calls DDS, never takes a lock that a DDS write holds, and reports its
// counters as atomics (NodeCounters) that the heartbeat thread reads. Every rule here has an
// in-process unit test (tests/controller/) on a fake clock and a fake elbow.
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "control/control_loop.hpp"
#include "controller_config.hpp"
#include "elbow/elbow_interface.hpp"
#include "elbow/elbow_supervisor.hpp"
#include "util/inbound_queue.hpp"
#include "util/loop_stats.hpp"
#include "util/queue_delay.hpp"
#include "util/source_lock.hpp"
#include "util/status.hpp"

namespace ceac::controller {

/// A trunk sample as it arrived (msg::TrunkAngle, filled in by the DDS callback).
struct TrunkInput {
  control::TrunkSample sample;
  int64_t sample_time_ns = 0;   ///< the tracker's arrival stamp of the pose (wall ns): latency
  std::string source_id;        ///< the sample's source_id field
  std::string writer;           ///< the writer's identity (DDS publication GUID); "" = unknown
  int64_t arrival_mono_ns = 0;  ///< set by push_trunk(): when it reached the node
};

/// A live parameter request (msg::ControllerParameters).
struct ParameterRequest {
  uint64_t request_id = 0;
  std::string mode;
  control::Parameters law;
};

/// Written by the loop (and watchdog) thread, read by the heartbeat thread: atomics, no lock.
struct NodeCounters {
  std::atomic<uint64_t> iterations{0};
  std::atomic<uint64_t> stops{0};
  std::atomic<uint64_t> reseeds{0};
  /// Input deadlines the followed source missed: each whole input.deadline_s without one of
  /// its samples counts once (the loop's own count on arrival times; the trunk reader requests
  /// no DDS deadline, whose per-sample timer restart sits on the receive path).
  std::atomic<uint64_t> input_deadline_missed{0};
  std::atomic<uint64_t> input_stale{0};            ///< iterations stopped for a stale input
  std::atomic<uint64_t> input_refused{0};          ///< invalid samples (NaN, |phi| too large)
  std::atomic<uint64_t> input_foreign_source{0};   ///< samples of a source not followed
  std::atomic<uint64_t> input_source_switches{0};  ///< a silent source released for another
  std::atomic<uint64_t> input_dropped{0};          ///< samples dropped by a full input queue
  std::atomic<uint64_t> input_late{0};  ///< samples that waited > the input deadline on the way
  std::atomic<uint64_t> elbow_read_failures{0};
  std::atomic<uint64_t> elbow_write_failures{0};
  std::atomic<uint64_t> parameters_accepted{0};
  std::atomic<uint64_t> parameters_refused{0};
  std::atomic<uint64_t> watchdog_trips{0};
  /// Every counter with its heartbeat name.
  std::vector<std::pair<const char*, const std::atomic<uint64_t>*>> named() const;
};

/// What one iteration decided, for the service to publish.
struct Iteration {
  uint64_t sequence = 0;
  int64_t applied_wall_ns = 0;       ///< when the command reached the elbow interface (wall ns)
  double command_deg_s = 0.0;        ///< extension velocity written (deg/s)
  bool enabled = false;              ///< the law is driving the elbow
  int64_t input_sample_time_ns = 0;  ///< sample_time_ns of the last sample used (0 = none)
  uint64_t input_sequence = 0;
  hw::ElbowReading reading;
  bool elbow_ok = false;
  control::LoopDecision decision;
  control::Mode mode = control::Mode::kCeac;
  control::Parameters law;
  double phi_ref0_deg = 0.0;
  uint64_t parameters_request_id = 0;
  bool parameters_accepted = true;
  std::string parameters_message;
  bool status_changed = false;  ///< decision.status differs from the previous iteration's
};

/// Why a live parameter request is refused (empty = acceptable): unknown mode, an invalid law,
/// or a value outside the configured live bounds.
std::optional<std::string> check_request(const ParameterRequest& request, const LiveBounds& bounds);

class ControllerNode {
 public:
  using Clock = std::function<int64_t()>;
  /// Called on the watchdog thread while the loop is stalled, once per watchdog tick
  /// (first_trip on the first): the service says "stopped" on its command topic.
  using WatchdogCallback = std::function<void(bool first_trip)>;

  /// `elbow` must be configured (not yet activated) and outlive the node. The clocks are
  /// monotonic and wall ns (fakes in tests).
  ControllerNode(const NodeConfig& config, hw::ElbowInterface& elbow, Clock monotonic_ns,
                 Clock wall_ns, WatchdogCallback on_watchdog = {});
  ~ControllerNode();  ///< stop()
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  // ---- any thread (DDS callbacks): never block beyond one queue move
  void push_trunk(TrunkInput input);
  void push_parameters(ParameterRequest request);

  // ---- the loop thread
  /// Activates the elbow and starts the watchdog. The reason on failure.
  util::Status start();
  /// Waits for input up to one loop period (returns at once if some is pending).
  void wait_for_input();
  /// One read -> update -> write.
  Iteration iterate();
  /// Stops and disables the motor, joins the watchdog. Idempotent; any thread but the
  /// watchdog's.
  void stop();
  /// Loop thread. While `reason` is not empty every iteration writes 0 (status kLocked with
  /// `reason`); "" resumes, re-seeded as after a dropout (no jump). For a second controller on
  /// the domain (peer_watch.hpp).
  void set_hold(std::string reason) { hold_reason_ = std::move(reason); }

  const NodeCounters& counters() const { return counters_; }
  util::LoopSnapshot loop_snapshot() const { return stats_.snapshot(); }
  const util::SourceLock& source() const { return source_; }  ///< loop thread only
  bool watchdog_tripped() const { return watchdog_tripped_.load(); }

 private:
  /// Whether this parameter request gets a log line (at most kParamLogsPerSecond a second).
  bool log_parameter_request();
  void apply_parameters(Iteration& it);
  /// Adds the whole input deadlines elapsed since the followed source's last arrival.
  void count_missed_deadlines(int64_t now);
  void watchdog_run();

  NodeConfig cfg_;
  hw::ElbowInterface& elbow_;
  Clock mono_, wall_;
  WatchdogCallback on_watchdog_;
  control::ControlLoop loop_;
  hw::ElbowSupervisor supervisor_;
  util::Doorbell doorbell_;
  util::InboundQueue<TrunkInput> trunk_in_;
  util::InboundQueue<ParameterRequest> params_in_;
  std::vector<TrunkInput> trunk_batch_;  // reserved once: draining does not allocate
  std::vector<ParameterRequest> params_batch_;
  util::SourceLock source_;
  util::QueueDelay queue_delay_;  // the followed source's samples' wait on the way
  util::LoopStats stats_;
  NodeCounters counters_;

  // The elbow is shared with the watchdog thread: the loop's hardware calls hold this; the
  // watchdog only tries it and otherwise uses the backend's emergency_stop().
  std::timed_mutex elbow_mutex_;
  std::atomic<int64_t> last_iteration_mono_{0};
  std::atomic<bool> watchdog_tripped_{false};
  std::atomic<bool> running_{false};
  std::string hold_reason_;  // loop thread only
  bool held_last_ = false;   // the last iteration was held: re-seed on release
  std::thread watchdog_;
  bool stopped_ = false;

  // Loop-thread state.
  uint64_t sequence_ = 0;
  int64_t last_accepted_arrival_ns_ = 0;  // 0 = none yet
  uint64_t deadlines_missed_in_gap_ = 0;  // already counted since last_accepted_arrival_ns_
  control::LoopStatus previous_status_ = control::LoopStatus::kNoInput;
  bool previous_status_known_ = true;  // false: report the next status whatever it is
  uint64_t last_request_id_ = 0;
  bool last_accepted_ = true;
  std::string last_param_message_;
  int64_t param_log_window_ns_ = 0;  // start of the second whose request log lines are counted
  int param_logs_in_window_ = 0;
  uint64_t param_logs_suppressed_ = 0;  // requests not logged in that second (a flood)
  bool activation_error_logged_ = false;
  int64_t last_refusal_log_ns_ = 0;
  int64_t last_late_log_ns_ = 0;
  int64_t last_read_failure_log_ns_ = 0;  ///< when an elbow read failure was last logged
};

}  // namespace ceac::controller
