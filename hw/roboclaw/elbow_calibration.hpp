#pragma once
// The E-TWO bench calibration on a RoboClaw (`ceac elbow calibrate`, `ceac elbow home`;
// docs/hardware.md): drive slowly, open loop (duty, like isir/SAM's Actuator::calibrate), into
// each mechanical end stop, detect the stall from the encoder no longer moving, and from the two
// counts and the operator's angles of the two stops derive counts per degree, the encoder sign,
// the offset and the ROM. Nothing here needs the calibration it measures.
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

#include "roboclaw/roboclaw_client.hpp"
#include "roboclaw/roboclaw_elbow.hpp"
#include "util/status.hpp"

namespace ceac::hw::roboclaw {

struct StallDetection {
  double sample_s = 0.02;        ///< encoder read period
  double settle_s = 0.5;         ///< no stall judged before this (SAM waits 0.5 s too)
  double window_s = 0.3;         ///< "not moving" is judged over this window
  double still_fraction = 0.05;  ///< moved less than this share of the free-running distance
  int32_t still_counts = 4;      ///< ... or fewer counts than this (noise floor)
  double max_s = 30.0;           ///< an end stop not reached in this time is an error
};

/// Drives M1 at `duty` (-32767..32767) until the encoder stops moving, then stops the motor
/// (duty 0, also on every error). Returns the count at the stop. `progress` gets one line a
/// second. `request_timeout_ns` bounds each request.
util::Expected<int32_t> drive_to_stop(Client& client, int16_t duty, const StallDetection& stall,
                                      const std::function<void(const std::string&)>& progress,
                                      int64_t request_timeout_ns = 100'000'000);

/// The two end stops as measured, and the operator's angles of them.
struct EndStops {
  int32_t extension_counts = 0;      ///< count at the extension end stop
  int32_t flexion_counts = 0;        ///< count at the flexion end stop
  double extension_stop_deg = -2.0;  ///< flexion angle of the extension stop (SAM: -2)
  double flexion_stop_deg = 0.0;     ///< flexion angle of the flexion stop (goniometer)
};

struct Calibration {
  double counts_per_deg = 0.0;
  int encoder_sign = 1;
  int32_t offset_counts = 0;     ///< count at 0 deg with the counts as they were measured
  double min_flexion_deg = 0.0;  ///< soft ROM: `margin_deg` inside each stop
  double max_flexion_deg = 0.0;
};

/// Counts per degree, sign, offset and ROM from the stops. `max_flexion_deg` (if finite) caps
/// the ROM's flexion end. Errors if the stops are not apart in counts or in degrees.
util::Expected<Calibration> solve_calibration(const EndStops& stops, double margin_deg,
                                              double max_flexion_deg);

/// The `elbow.roboclaw` section of the measured arm, as a controller configuration fragment
/// (YAML, comments saying what was measured): `base` gives the keys not measured.
std::string calibration_yaml(const RoboclawElbowConfig& base, const Calibration& cal,
                             const EndStops& stops, const std::string& firmware);

/// What the bench procedure asks the operator (the CLI prompts; tests answer directly).
struct Operator {
  std::function<void(const std::string&)> say;
  /// The arm rests at the stop reached second: is it the flexion stop? (false: the drive's
  /// forward flexes this arm, and the directions are swapped).
  std::function<bool()> confirm_flexed;
  /// The flexion angle of the stop the arm rests at (a goniometer reading, deg).
  std::function<double()> flexion_stop_deg;
};

struct BenchOptions {
  StallDetection stall;
  double duty_percent = 11.8;        ///< towards the extension stop first (+ = forward; SAM)
  double extension_stop_deg = -2.0;  ///< flexion angle of the extension stop (SAM: -2)
  double margin_deg = 2.0;           ///< soft ROM this far inside each stop (SAM: 0 vs -2)
  double max_flexion_deg = NAN;      ///< cap of the ROM's flexion end (SAM: 100); NaN: none
};

struct BenchResult {
  EndStops stops;
  Calibration calibration;     ///< offset_counts for the count set at the end (0 if it was set)
  RoboclawElbowConfig config;  ///< `base` with the measured keys
  std::string firmware;
  std::string yaml;  ///< calibration_yaml() of it
};

/// The whole bench procedure: extension stop, flexion stop, the operator's answers, the
/// solution; then the count at the flexion stop is set (command 22) so that offset_counts is 0,
/// the convention `ceac elbow home` restores after a power-up. The motor is left stopped.
util::Expected<BenchResult> calibrate_on_bench(Client& client, const RoboclawElbowConfig& base,
                                               const BenchOptions& options, const Operator& op);

/// After a drive power-up: drives at config.home_duty_percent to the extension stop and sets
/// the count there to what the configuration maps config.home_stop_flexion_deg to. Returns the
/// count set.
util::Expected<int32_t> home(Client& client, const RoboclawElbowConfig& config,
                             const StallDetection& stall,
                             const std::function<void(const std::string&)>& progress);

/// Duty for a percentage (+ = forward), clamped to ±100 %.
int16_t duty_from_percent(double percent);

}  // namespace ceac::hw::roboclaw
