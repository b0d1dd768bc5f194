#include "control/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include "control/soft_limit.hpp"

namespace ceac::control {

const char* to_string(LoopStatus status) {
  switch (status) {
    case LoopStatus::kRunning:
      return "running";
    case LoopStatus::kNoInput:
      return "no_input";
    case LoopStatus::kInvalidInput:
      return "invalid_input";
    case LoopStatus::kLocked:
      return "locked";
    case LoopStatus::kElbowFault:
      return "elbow_fault";
  }
  return "?";
}

ControlLoop::ControlLoop(TrunkController controller, LoopConfig config)
    : controller_(controller), config_(config) {}

double ControlLoop::limit(double omega, double flexion_deg, bool* at_limit) const {
  if (!std::isfinite(omega)) omega = 0.0;
  omega = std::clamp(omega, -config_.max_velocity_deg_s, config_.max_velocity_deg_s);
  // + omega extends (flexion decreases): slow down towards, and stop at, each soft limit.
  return soft_limited(omega, flexion_deg, config_.min_flexion_deg, config_.max_flexion_deg,
                      config_.braking_time_s, at_limit);
}

LoopDecision ControlLoop::step(const LoopInput& in) {
  LoopDecision d;
  d.law = last_law_;
  d.law.omega_deg_s = 0.0;

  // A non-finite reading would silently pass both soft-limit comparisons.
  if (!in.elbow_ok || !std::isfinite(in.elbow_flexion_deg)) {
    d.status = LoopStatus::kElbowFault;
    d.detail = in.elbow_ok ? "elbow reading is not a number" : "elbow read failed";
    halt();
    return d;
  }

  if (in.sample) {
    const TrunkSample& s = *in.sample;
    auto refuse = [&](std::string why) {
      d.status = LoopStatus::kInvalidInput;
      d.detail = std::move(why);
      halt();
      return d;
    };
    if (!s.valid || !std::isfinite(s.phi_deg) || !std::isfinite(s.device_time_s))
      return refuse("invalid trunk sample");
    if (std::fabs(s.phi_deg) > config_.max_abs_phi_deg)
      return refuse("trunk sample refused: phi " + std::to_string(s.phi_deg) +
                    " deg is not a trunk angle");
    const bool starts =
        !controller_.calibrated() || (have_last_ && s.calibration_id != last_.calibration_id);
    if (starts && config_.start_max_abs_phi_deg > 0.0 &&
        std::fabs(s.phi_deg) > config_.start_max_abs_phi_deg) {
      have_last_ = false;  // the start is this sample's successor: no dt across the wait
      controller_.reset();
      return refuse("waiting for the upright start posture: phi " + std::to_string(s.phi_deg) +
                    " deg, more than " + std::to_string(config_.start_max_abs_phi_deg) +
                    " deg from the tracker's calibration");
    }
    double dt = have_last_ ? s.device_time_s - last_.device_time_s : 0.0;
    if (have_last_ && (!(dt > 0.0) || dt > config_.max_dt_s)) need_reseed_ = true;
    if (have_last_ && s.calibration_id != last_.calibration_id) {
      controller_.reset();  // phi_ref0 and phi_ref start again from this sample
      need_reseed_ = true;
    }
    last_ = s;
    have_last_ = true;
    if (need_reseed_ || !controller_.calibrated()) {
      // With a start window, phi_ref0 is the tracker's calibration posture (phi = 0, the upright
      // start posture of the paper), and phi_ref starts at phi: no jump. Without one, the
      // first sample is taken as upright (the law's own calibrate()).
      if (!controller_.calibrated() && config_.start_max_abs_phi_deg > 0.0)
        controller_.calibrate(0.0);
      controller_.reseed(s.phi_deg);  // calibrates if not calibrated yet
      need_reseed_ = false;
      d.reseeded = true;
      dt = 0.0;
    }
    last_law_ = controller_.update(s.phi_deg, dt);
  } else if (in.input_stale || !have_last_) {
    d.status = LoopStatus::kNoInput;
    d.detail = have_last_ ? "trunk input stale (deadline missed)" : "no trunk sample yet";
    halt();
    return d;
  }
  if (in.input_stale) {  // a sample arrived but is late: still stop, and re-seed next time
    d.status = LoopStatus::kNoInput;
    d.detail = "trunk input stale (deadline missed)";
    halt();  // clears the held omega, which d.law reports
    d.law = last_law_;
    return d;
  }

  // Between samples the command is held (sample-and-hold, as the law assumes).
  d.law = last_law_;
  if (controller_.mode() == Mode::kLocked) {
    d.status = LoopStatus::kLocked;
    d.detail = "mode locked";
    return d;
  }
  d.status = LoopStatus::kRunning;
  d.command_deg_s = limit(last_law_.omega_deg_s, in.elbow_flexion_deg, &d.at_soft_limit);
  return d;
}

}  // namespace ceac::control
