#pragma once
// Keeps any elbow backend safe across failures, for the controller's loop:
//   - a failed write disables the motor (deactivate): no backend is left applying the command it
//     had before (a PWM duty, a RoboClaw speed);
//   - while disabled nothing is written, and re-activation is retried every retry interval;
//   - another thread (the watchdog) may report that it deactivated the elbow.
// The caller re-seeds its control law when service() reports a re-activation.
#include <atomic>
#include <cstdint>

#include "elbow/elbow_interface.hpp"
#include "util/status.hpp"

namespace ceac::hw {

class ElbowSupervisor {
 public:
  explicit ElbowSupervisor(ElbowInterface& elbow, int64_t retry_interval_ns = 500'000'000)
      : elbow_(elbow), retry_ns_(retry_interval_ns) {}

  struct Service {
    bool reactivated = false;  ///< the elbow was re-activated now: re-seed the law
    util::Status error;        ///< a re-activation attempt failed now (its reason); else ok
  };
  /// Call once per iteration before read(): tries a due re-activation.
  Service service(int64_t now_ns);
  /// Writes the command, or nothing while disabled (ok). An error if this write failed: the
  /// elbow is then disabled and will be re-activated later.
  util::Status write(double extension_velocity_deg_s, int64_t now_ns);
  /// The elbow was deactivated elsewhere (thread-safe): re-activate it before writing again.
  void mark_deactivated() { disabled_ = true; }
  bool disabled() const { return disabled_; }

 private:
  ElbowInterface& elbow_;
  int64_t retry_ns_;
  std::atomic<bool> disabled_{false};
  int64_t next_try_ns_ = 0;
};

}  // namespace ceac::hw
