#pragma once
// The prosthetic elbow (Hosmer E-TWO) behind a small hardware interface, ros2_control style:
//   configure -> activate -> { read -> (controller update) -> write }* -> deactivate
// Convention: flexion angle in degrees (0 = straight); the command is an EXTENSION velocity
// (deg/s, + extends = flexion decreases), as the control law produces it.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "control/control_loop.hpp"
#include "control/soft_limit.hpp"
#include "util/status.hpp"

namespace ceac::hw {

struct ElbowReading {
  double flexion_deg = 0.0;               ///< measured flexion (deg)
  double extension_velocity_deg_s = 0.0;  ///< measured extension velocity (deg/s)
  bool fault = false;                     ///< drive / sensor fault
  std::string fault_detail;
};

/// Limits the interface enforces on every write, whatever the backend.
struct ElbowLimits {
  double max_velocity_deg_s = 50.0;  ///< E-TWO: about 50 deg/s flexing against gravity
  double min_flexion_deg = 5.0;      ///< soft ROM limit, extension side (deg)
  double max_flexion_deg = 135.0;    ///< soft ROM limit, flexion side (deg)
  /// Towards a soft limit, speed <= distance / braking_time_s (control/soft_limit.hpp): at
  /// least 4x the drive's velocity lag plus one loop period, so the limit is never passed (s).
  double braking_time_s = 0.25;
};

/// The control loop's copy of the limits (control::LoopConfig holds the same four fields, so
/// the loop and the backend enforce one set); the loop's other settings stay.
inline void set_loop_limits(control::LoopConfig& loop, const ElbowLimits& limits) {
  loop.max_velocity_deg_s = limits.max_velocity_deg_s;
  loop.min_flexion_deg = limits.min_flexion_deg;
  loop.max_flexion_deg = limits.max_flexion_deg;
  loop.braking_time_s = limits.braking_time_s;
}

/// The backend side of the limits, the same in every backend: NaN -> 0, clamp to
/// ±max_velocity_deg_s, then the soft ROM with its braking margin from `flexion_deg`
/// (control::soft_limited; leaving a limit is allowed).
inline double limited_velocity(double extension_velocity_deg_s, double flexion_deg,
                               const ElbowLimits& limits) {
  double v = std::isfinite(extension_velocity_deg_s) ? extension_velocity_deg_s : 0.0;
  v = std::clamp(v, -limits.max_velocity_deg_s, limits.max_velocity_deg_s);
  return control::soft_limited(v, flexion_deg, limits.min_flexion_deg, limits.max_flexion_deg,
                               limits.braking_time_s);
}

/// Every call that can fail returns a util::Status whose message names the device and what went
/// wrong ("roboclaw: no reply to command 16 within the deadline"); an ok Status costs nothing.
class ElbowInterface {
 public:
  virtual ~ElbowInterface() = default;
  /// Opens the device. A failure at start-up: the service exits non-zero with the message.
  virtual util::Status configure() = 0;
  /// Enables the motor (stopped).
  virtual util::Status activate() = 0;
  /// Stops and disables the motor. Must be safe to call at any time, more than once, and from
  /// another thread while read() or write() runs (the controller's watchdog does).
  virtual void deactivate() = 0;
  /// The watchdog's stop: stops the motor now, from any thread, WITHOUT waiting for a read() or
  /// write() in progress (deactivate() may wait for one). Returns true if the motor is stopped
  /// (or disabled) by this call; false if the backend cannot act while a driver call holds the
  /// device, in which case its hardware-side timeout is the documented last resort (RoboClaw:
  /// drive_serial_timeout_s). The caller re-activates before writing again. (A yes/no answer,
  /// not a failure with a reason: nothing is left for the caller to report.)
  virtual bool emergency_stop() = 0;
  /// Reads the joint into `out`. On a failure the caller stops the motor.
  virtual util::Status read(ElbowReading& out) = 0;
  /// Applies an extension velocity (deg/s), already limited by the caller.
  virtual util::Status write(double extension_velocity_deg_s) = 0;
  virtual const char* backend() const = 0;
};

}  // namespace ceac::hw
