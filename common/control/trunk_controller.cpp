#include "control/trunk_controller.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ceac::control {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

std::string describe(const char* name, double value, const char* rule) {
  std::ostringstream out;
  out << name << " = " << value << " is invalid: it must be " << rule;
  return out.str();
}
}  // namespace

std::optional<Mode> parse_mode(const std::string& text) {
  if (text == "ceac") return Mode::kCeac;
  if (text == "ccc") return Mode::kCcc;
  if (text == "locked") return Mode::kLocked;
  return std::nullopt;
}

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::kCeac:
      return "ceac";
    case Mode::kCcc:
      return "ccc";
    case Mode::kLocked:
      return "locked";
  }
  return "?";
}

double Parameters::tau_s() const { return 1.0 / (kTwoPi * cutoff_hz); }

std::optional<std::string> validate(const Parameters& p) {
  if (!std::isfinite(p.deadzone_deg) || p.deadzone_deg < 0.0)
    return describe("deadzone_deg (zeta)", p.deadzone_deg, "finite and >= 0");
  if (!std::isfinite(p.cutoff_hz) || p.cutoff_hz <= 0.0)
    return describe("cutoff_hz (f_c)", p.cutoff_hz, "finite and > 0");
  if (!std::isfinite(p.gain_per_s) || p.gain_per_s < 0.0)
    return describe("gain_per_s (lambda)", p.gain_per_s, "finite and >= 0");
  return std::nullopt;
}

double deadzone_law(double error_deg, const Parameters& p) {
  if (std::fabs(error_deg) <= p.deadzone_deg) return 0.0;
  const double sign = error_deg > 0.0 ? 1.0 : -1.0;
  return p.gain_per_s * (error_deg - p.deadzone_deg * sign);
}

TrunkController::TrunkController(Parameters params, Mode mode) : mode_(mode) {
  if (auto error = validate(params)) throw std::invalid_argument(*error);
  params_ = params;
}

std::optional<std::string> TrunkController::set_parameters(const Parameters& params) {
  if (auto error = validate(params)) return error;
  params_ = params;
  return std::nullopt;
}

void TrunkController::set_mode(Mode mode) {
  if (mode == mode_) return;
  mode_ = mode;
  // Switching law mid-run must not make the elbow jump: restart from the current posture.
  if (calibrated_) reseed(last_phi_deg_);
}

void TrunkController::calibrate(double phi_deg) {
  phi_ref0_deg_ = phi_deg;
  phi_ref_deg_ = phi_deg;
  last_phi_deg_ = phi_deg;
  calibrated_ = true;
  ccc_armed_ = true;
}

void TrunkController::reset() {
  calibrated_ = false;
  ccc_armed_ = true;
}

void TrunkController::reseed(double phi_deg) {
  if (!std::isfinite(phi_deg)) return;
  if (!calibrated_) {
    calibrate(phi_deg);
    return;
  }
  last_phi_deg_ = phi_deg;
  if (mode_ == Mode::kCcc) {
    ccc_armed_ = false;  // re-armed once the user is back inside the deadzone
  } else {
    phi_ref_deg_ = phi_deg;
  }
}

Output TrunkController::update(double phi_deg, double dt_s) {
  Output out;
  out.phi_deg = phi_deg;
  out.phi_ref_deg = phi_ref_deg_;
  if (!std::isfinite(phi_deg) || !std::isfinite(dt_s) || dt_s < 0.0) return out;
  if (!calibrated_) {
    calibrate(phi_deg);
    out.phi_ref_deg = phi_ref_deg_;
    return out;
  }

  if (mode_ == Mode::kCcc) {
    phi_ref_deg_ = phi_ref0_deg_;
  } else {
    // Exact discretisation of phi_ref + tau dphi_ref/dt = phi for the previous sample held
    // over dt.
    const double alpha = 1.0 - std::exp(-dt_s / params_.tau_s());
    const double next = phi_ref_deg_ + alpha * (last_phi_deg_ - phi_ref_deg_);
    // The freeze: a downward update never takes phi_ref below phi_ref0. (After a re-seed below
    // phi_ref0 the reference stays where it is until phi rises: it never moves further down.)
    const double floor = std::fmin(phi_ref_deg_, phi_ref0_deg_);
    if (next < floor) {
      phi_ref_deg_ = floor;
      out.reference_frozen = true;
    } else {
      phi_ref_deg_ = next;
    }
  }
  last_phi_deg_ = phi_deg;

  out.phi_ref_deg = phi_ref_deg_;
  out.error_deg = phi_deg - phi_ref_deg_;
  out.outside_deadzone = std::fabs(out.error_deg) > params_.deadzone_deg;

  if (mode_ == Mode::kCcc && !ccc_armed_) {
    if (!out.outside_deadzone) ccc_armed_ = true;
    return out;  // omega = 0 until re-armed
  }
  if (mode_ == Mode::kLocked) return out;
  out.omega_deg_s = deadzone_law(out.error_deg, params_);
  return out;
}

}  // namespace ceac::control
