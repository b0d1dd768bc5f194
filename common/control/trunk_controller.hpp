#pragma once
// CEAC (Compensation Effect Amplification Control) and its predecessor CCC.
//
// Both map the trunk flexion angle phi to an elbow extension velocity omega through a deadzone
// and a gain. CEAC uses a dynamic reference phi_ref, a first-order low-pass of phi:
//     phi_ref + tau * dphi_ref/dt = phi,   tau = 1 / (2 pi f_c)
// frozen so that it never goes below the calibrated upright reference phi_ref0. CCC uses the
// fixed reference phi_ref0.
//     eps = phi - phi_ref
//     omega = 0                            if |eps| <= zeta
//           = lambda (eps - zeta sign eps)  otherwise        (+ = extension)
//
// The class is a pure update(sample, dt) -> output with no I/O (ros2_control style).

#include <optional>
#include <string>

namespace ceac::control {

enum class Mode { kCeac, kCcc, kLocked };

/// "ceac" | "ccc" | "locked"; nullopt for anything else.
std::optional<Mode> parse_mode(const std::string& text);
const char* to_string(Mode mode);

/// Law parameters (paper defaults).
struct Parameters {
  double deadzone_deg = 2.0;  ///< zeta: half-width of the deadzone on eps (deg), >= 0
  double cutoff_hz = 0.1;     ///< f_c: cut-off of the reference low-pass (Hz), > 0
  double gain_per_s = 3.0;    ///< lambda: velocity gain (deg/s per deg = 1/s), >= 0

  /// tau = 1 / (2 pi f_c) (s).
  double tau_s() const;
};

/// Empty if valid, else a message naming the offending parameter and its value.
std::optional<std::string> validate(const Parameters& params);

/// The deadzone/gain law alone: omega for an error eps.
double deadzone_law(double error_deg, const Parameters& params);

struct Output {
  double phi_deg = 0.0;      ///< input used (deg)
  double phi_ref_deg = 0.0;  ///< reference after this step (deg)
  double error_deg = 0.0;    ///< eps = phi - phi_ref (deg)
  double omega_deg_s = 0.0;  ///< law output, + = extension (deg/s); no actuator limit applied
  bool outside_deadzone = false;
  bool reference_frozen = false;  ///< the freeze stopped phi_ref at phi_ref0 this step
};

class TrunkController {
 public:
  /// Throws std::invalid_argument if the parameters are invalid.
  explicit TrunkController(Parameters params = {}, Mode mode = Mode::kCeac);

  /// Refuses (returns the reason, state unchanged) invalid parameters.
  std::optional<std::string> set_parameters(const Parameters& params);
  const Parameters& parameters() const { return params_; }
  void set_mode(Mode mode);
  Mode mode() const { return mode_; }

  /// Capture the upright reference phi_ref0 = phi_ref = phi (start posture).
  void calibrate(double phi_deg);
  /// Forget the calibration; the next update() calibrates on its sample.
  void reset();
  /// After an input dropout: phi_ref = phi so that resuming does not make the elbow jump.
  /// CCC cannot move its fixed reference: it stays disarmed (omega = 0) until |eps| <= zeta.
  void reseed(double phi_deg);

  bool calibrated() const { return calibrated_; }
  double phi_ref0_deg() const { return phi_ref0_deg_; }
  double phi_ref_deg() const { return phi_ref_deg_; }

  /// One control step. dt_s is the time since the previous sample (s); the reference update is
  /// exact for a sample-and-hold input (the previous sample held over dt): alpha = 1 -
  /// exp(-dt/tau). The first update after construction / reset() calibrates on its sample and
  /// returns omega = 0. Non-finite phi or dt, or dt < 0, are not expected here (the caller guards
  /// its I/O edge); they yield omega = 0 and leave the state unchanged.
  Output update(double phi_deg, double dt_s);

 private:
  Parameters params_;
  Mode mode_;
  bool calibrated_ = false;
  bool ccc_armed_ = true;
  double phi_ref0_deg_ = 0.0;
  double phi_ref_deg_ = 0.0;
  double last_phi_deg_ = 0.0;  // held input for the sample-and-hold update
};

}  // namespace ceac::control
