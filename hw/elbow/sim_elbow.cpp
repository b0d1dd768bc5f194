#include "elbow/sim_elbow.hpp"

#include <algorithm>
#include <cmath>

#include "util/clock.hpp"

namespace ceac::hw {

EtwoModel::EtwoModel(EtwoModelParams params)
    : params_(params),
      flexion_deg_(params.initial_flexion_deg),
      rng_(params.seed),
      noise_(0.0, std::max(params.position_noise_deg, 0.0)) {}

void EtwoModel::step(double dt_s, double command) {
  if (!(dt_s > 0.0) || !std::isfinite(command)) return;
  // The motor saturates: extension up to its max, flexion (against gravity) up to its max.
  command = std::clamp(command, -params_.max_flexion_velocity_deg_s,
                       params_.max_extension_velocity_deg_s);
  // Exact first-order lag over the step.
  const double a = 1.0 - std::exp(-dt_s / params_.motor_time_constant_s);
  const double v0 = velocity_deg_s_;
  velocity_deg_s_ += a * (command - velocity_deg_s_);
  flexion_deg_ -= 0.5 * (v0 + velocity_deg_s_) * dt_s;  // + extension decreases flexion
  if (flexion_deg_ <= params_.hard_min_flexion_deg) {
    flexion_deg_ = params_.hard_min_flexion_deg;
    velocity_deg_s_ = std::min(velocity_deg_s_, 0.0);
  } else if (flexion_deg_ >= params_.hard_max_flexion_deg) {
    flexion_deg_ = params_.hard_max_flexion_deg;
    velocity_deg_s_ = std::max(velocity_deg_s_, 0.0);
  }
}

double EtwoModel::measured_flexion_deg() {
  return params_.position_noise_deg > 0 ? flexion_deg_ + noise_(rng_) : flexion_deg_;
}

SimElbow::SimElbow(EtwoModelParams params, Clock clock, ElbowLimits limits)
    : model_(params),
      clock_(clock ? std::move(clock) : Clock(util::monotonic_ns)),
      limits_(limits) {}

util::Status SimElbow::configure() {
  std::lock_guard<std::mutex> lock(mutex_);
  last_ns_ = clock_();
  return util::ok_status();
}

util::Status SimElbow::activate() {
  std::lock_guard<std::mutex> lock(mutex_);
  advance_locked();
  command_ = 0.0;
  active_ = true;
  return util::ok_status();
}

void SimElbow::deactivate() {
  std::lock_guard<std::mutex> lock(mutex_);
  advance_locked();
  command_ = 0.0;
  active_ = false;
}

void SimElbow::advance_locked() {
  const int64_t now = clock_();
  const double dt = util::ns_to_s(now - last_ns_);
  last_ns_ = now;
  // Sub-step long gaps so the lag and the stops stay accurate.
  double remaining = std::min(dt, 10.0);
  while (remaining > 1e-9) {
    const double h = std::min(remaining, 0.005);
    model_.step(h, active_ ? command_ : 0.0);
    remaining -= h;
  }
}

util::Status SimElbow::read(ElbowReading& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  advance_locked();
  if (fault_) {
    out.fault = true;
    out.fault_detail = "simulated fault";
    return util::error_status("sim: simulated fault");
  }
  out.flexion_deg = model_.measured_flexion_deg();
  out.extension_velocity_deg_s = model_.extension_velocity_deg_s();
  out.fault = false;
  out.fault_detail.clear();
  return util::ok_status();
}

util::Status SimElbow::write(double extension_velocity_deg_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  advance_locked();
  if (fault_) return util::error_status("sim: simulated fault");
  if (!active_) return util::error_status("sim: write while not active");
  command_ = limited_velocity(extension_velocity_deg_s, model_.flexion_deg(), limits_);
  return util::ok_status();
}

void SimElbow::inject_fault(bool fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  fault_ = fault;
  if (fault) command_ = 0.0;
}

double SimElbow::true_flexion_deg() {
  std::lock_guard<std::mutex> lock(mutex_);
  advance_locked();
  return model_.flexion_deg();
}

double SimElbow::commanded_deg_s() {
  std::lock_guard<std::mutex> lock(mutex_);
  return command_;
}

}  // namespace ceac::hw
