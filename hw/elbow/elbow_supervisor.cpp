#include "elbow/elbow_supervisor.hpp"

namespace ceac::hw {

ElbowSupervisor::Service ElbowSupervisor::service(int64_t now_ns) {
  Service s;
  if (!disabled_ || now_ns < next_try_ns_) return s;
  if (auto e = elbow_.activate()) {
    next_try_ns_ = now_ns + retry_ns_;
    s.error = std::move(e);
    return s;
  }
  disabled_ = false;
  s.reactivated = true;
  return s;
}

bool ElbowSupervisor::write(double extension_velocity_deg_s, int64_t now_ns) {
  if (disabled_) return true;  // nothing to write: the motor is off
  if (elbow_.write(extension_velocity_deg_s)) return true;
  elbow_.deactivate();
  disabled_ = true;
  next_try_ns_ = now_ns + retry_ns_;
  return false;
}

}  // namespace ceac::hw
