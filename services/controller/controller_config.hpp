#pragma once
// ceac-controller's configuration (deploy/controller.yaml): plain structs with defaults, one
// line of doc per field, read and checked in one place.
#include <memory>
#include <optional>
#include <string>

#include "control/control_loop.hpp"
#include "control/trunk_controller.hpp"
#include "elbow/elbow_interface.hpp"
#include "elbow/sim_elbow.hpp"
#include "pwm/pwm_elbow.hpp"
#include "roboclaw/roboclaw_elbow.hpp"

namespace ceac::controller {

/// Upper bounds on live parameter requests (ceac/controller/parameters): a request outside
/// them is refused with the reason, whoever sent it. The paper's gains sit well inside.
struct LiveBounds {
  double max_deadzone_deg = 10.0;  ///< zeta above this is refused (deg)
  double max_gain_per_s = 10.0;    ///< lambda above this is refused (1/s)
  double min_cutoff_hz = 0.01;     ///< f_c below this is refused (Hz)
  double max_cutoff_hz = 1.0;      ///< f_c above this is refused (Hz)
};

/// A law value outside the live bounds: which, by how much, against which bound.
struct LiveBoundBreach {
  const char* parameter;  ///< "deadzone_deg", "gain_per_s" or "cutoff_hz"
  double value;
  const char* rule;   ///< "above" or "below"
  const char* bound;  ///< the LiveBounds field: "max_gain_per_s", ...
  double limit;
};
/// The first of the law's values outside `bounds`, if any: one rule for the configured law
/// (checked at start-up) and for live parameter requests.
std::optional<LiveBoundBreach> outside_live_bounds(const control::Parameters& law,
                                                   const LiveBounds& bounds);

/// Real-time scheduling of the control thread (Linux). Off by default; refused at start-up with
/// the reason when the system does not permit it (no CAP_SYS_NICE / RLIMIT_RTPRIO, no memlock).
struct RealtimeConfig {
  int priority = 0;          ///< SCHED_FIFO priority 1..99 of the control thread; 0 = off
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop
};

/// What the node itself needs (no backend details).
struct NodeConfig {
  std::string mode = "ceac";  ///< ceac | ccc | locked
  control::Parameters law;    ///< zeta, f_c, lambda (paper defaults)
  /// Actuator max, soft ROM limits, max dt, max |phi|; the law starts only within 5 deg of the
  /// tracker's calibration posture (input.start_max_abs_phi_deg).
  control::LoopConfig limits = [] {
    control::LoopConfig l;
    l.start_max_abs_phi_deg = 5.0;
    return l;
  }();
  /// Trunk input older than this stops the elbow (s). Default: input.deadline_periods periods
  /// of the tracker's input.rate_hz (5 / 90 Hz = 55.6 ms); input.deadline_s sets it directly.
  double input_deadline_s = 5.0 / 90.0;
  std::string input_source_id;  ///< follow only this trunk source; empty = the first heard
  /// A followed trunk source silent for the deadline plus this long is released: the next
  /// source heard is followed (a restarted tracker, or the real one after a stray one) (s).
  double input_release_s = 1.0;
  double loop_period_s = 0.005;  ///< the loop runs at least this often, and on every sample (s)
  double watchdog_s = 0.1;       ///< loop stalled longer than this: motor stopped (s)
  LiveBounds live;               ///< bounds on live parameter requests
};

/// No elbow backend may claim to move faster than this (deg/s): about twice the E-TWO's
/// ~50 deg/s flexing against gravity (55.3 deg/s at the RoboClaw's QPPS). A larger figure in
/// elbow.pwm.max_velocity_deg_s or elbow.roboclaw.max_qpps / counts_per_deg is a unit mistake.
inline constexpr double kElbowSpeedCeilingDegS = 120.0;

/// The E-TWO's mechanical range (hw::EtwoModelParams' hard stops, deg): every flexion angle of
/// the controller's config (soft ROM, the simulated start posture) must lie in it.
inline constexpr double kElbowMinFlexionDeg = 0.0;
inline constexpr double kElbowMaxFlexionDeg = 145.0;

struct ControllerConfig {
  std::string source = "(defaults)";  ///< the file read, for messages
  NodeConfig node;
  RealtimeConfig realtime;
  std::string backend = "sim";       ///< elbow backend: sim | roboclaw | pwm (docs/hardware.md)
  hw::EtwoModelParams sim;           ///< elbow.sim: the simulated E-TWO
  hw::RoboclawElbowConfig roboclaw;  ///< elbow.roboclaw (docs/hardware.md)
  hw::PwmElbowConfig pwm;            ///< elbow.pwm (docs/hardware.md)
};

/// Reads `path` (empty = defaults). Throws util::ConfigError naming the file, key and value.
ControllerConfig load_config(const std::string& path);

/// Only the `elbow:` section of `path` (empty = defaults), the rest of the file unread: what
/// `--stop-motor` needs, so that a mistake elsewhere cannot keep it from stopping the motor.
/// Throws util::ConfigError naming the file, key and value.
ControllerConfig load_elbow_config(const std::string& path);

/// The fastest the configured backend can move the elbow (deg/s): sim, the slower of the
/// model's flexion and extension speeds; roboclaw, max_qpps / counts_per_deg (the drive clamps
/// to its QPPS); pwm, max_velocity_deg_s (100 % duty).
double backend_max_velocity_deg_s(const ControllerConfig& c);

/// The limits in force: the tighter of the top-level `limits:` and the backend's own
/// `elbow.<backend>.limits:` (a ROM narrowed for one participant on either is kept). The
/// controller and the drive then enforce the same ones. Throws util::ConfigError if they do not
/// overlap, or if a velocity limit is above backend_max_velocity_deg_s() (refused, not clamped:
/// a limit the elbow cannot reach is a config mistake the user must see), or the backend's own
/// maximum is above kElbowSpeedCeilingDegS. Nothing is changed when it throws.
void apply_tighter_limits(ControllerConfig& c);

hw::ElbowLimits elbow_limits(const control::LoopConfig& c);

/// The configured backend, not yet configured().
std::unique_ptr<hw::ElbowInterface> make_elbow(const ControllerConfig& c);

}  // namespace ceac::controller
