#pragma once
// The controller node's decision for one iteration, with every guard of the I/O edge, kept pure
// (no DDS, no hardware) so that each safety rule has a unit test:
//   - no sample yet, a stale input (deadline missed / timeout) or an invalid sample: omega = 0
//     at once, and the next valid sample re-seeds the law (no jump on resume); invalid includes
//     a trunk angle no trunk can have (garbage: one such sample would drag phi_ref far off);
//   - a stop also clears the held command: between samples only a command computed after the
//     stop is held;
//   - dt from the source's timestamps, clamped: dt <= 0 or > max_dt is a dropout (re-seed);
//   - the source recalibrated (phi jumps to the new zero): the law recalibrates on that sample,
//     omega = 0 (a calibration taken while leaning must not turn into elbow motion);
//   - the law starts only near the calibration posture (start_max_abs_phi_deg), so that a
//     controller restarted mid-lean does not take the lean as its upright reference;
//   - the command is clamped to the actuator maximum and to the soft ROM limits.
#include <cstdint>
#include <optional>
#include <string>

#include "control/trunk_controller.hpp"

namespace ceac::control {

struct LoopConfig {
  double max_velocity_deg_s = 50.0;  ///< actuator maximum, both directions (deg/s)
  double min_flexion_deg = 5.0;      ///< soft ROM limit on the extension side (deg)
  double max_flexion_deg = 135.0;    ///< soft ROM limit on the flexion side (deg)
  double braking_time_s = 0.25;      ///< towards a limit, speed <= distance / this (soft_limit.hpp)
  double max_dt_s = 0.2;             ///< a gap between samples longer than this is a dropout (s)
  double max_abs_phi_deg = 120.0;    ///< |phi| beyond this is not a trunk angle: refused (deg)
  /// > 0: the law starts only on a sample within this of the tracker's calibration posture
  /// (deg), and takes that posture (phi = 0) as its upright phi_ref0, phi_ref starting at phi.
  /// A controller (re)started while the wearer leans must not take the lean as upright, or
  /// standing up drives the elbow to its limit. 0: the first sample is upright (offline use).
  double start_max_abs_phi_deg = 0.0;
};

struct TrunkSample {
  uint64_t sequence = 0;
  double phi_deg = 0.0;        ///< trunk flexion (deg)
  double device_time_s = 0.0;  ///< source timestamp (s): dt is taken from it
  bool valid = false;
  uint32_t calibration_id = 0;  ///< the source's calibration; a new one is a new start posture
};

enum class LoopStatus { kRunning, kNoInput, kInvalidInput, kLocked, kElbowFault };
const char* to_string(LoopStatus status);

struct LoopInput {
  std::optional<TrunkSample> sample;  ///< a new sample this iteration, if any
  bool input_stale = false;           ///< no fresh sample within the deadline
  bool elbow_ok = true;               ///< the elbow read succeeded
  double elbow_flexion_deg = 90.0;    ///< measured flexion (deg)
};

struct LoopDecision {
  double command_deg_s = 0.0;  ///< extension velocity to write (deg/s), after all limits
  LoopStatus status = LoopStatus::kNoInput;
  std::string detail;  ///< why stopped (empty when running)
  Output law;          ///< the law's last output (omega before limits)
  bool at_soft_limit = false;
  bool reseeded = false;  ///< this iteration re-seeded the law
};

class ControlLoop {
 public:
  explicit ControlLoop(TrunkController controller, LoopConfig config = {});

  LoopDecision step(const LoopInput& input);

  TrunkController& controller() { return controller_; }
  const LoopConfig& config() const { return config_; }
  /// Recalibrates on the next valid sample (operator request).
  void recalibrate() { controller_.reset(); }
  /// Treats the next sample as a resume after a dropout (e.g. the motor was stopped by the
  /// watchdog): re-seeds the law so that nothing jumps.
  void force_reseed() { halt(); }

 private:
  double limit(double omega, double flexion_deg, bool* at_limit) const;
  /// Stops: the held command is cleared and the next valid sample re-seeds the law.
  void halt() {
    need_reseed_ = true;
    last_law_.omega_deg_s = 0.0;
  }

  TrunkController controller_;
  LoopConfig config_;
  bool need_reseed_ = false;
  bool have_last_ = false;
  TrunkSample last_;
  Output last_law_;
};

}  // namespace ceac::control
