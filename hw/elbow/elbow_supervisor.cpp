#include "elbow/elbow_supervisor.hpp"

namespace ceac::hw {

ElbowSupervisor::Service ElbowSupervisor::service(int64_t now_ns) {
  Service s;
  if (!disabled_ || now_ns < next_try_ns_) return s;
  if (auto e = elbow_.activate(); !e) {
    next_try_ns_ = now_ns + retry_ns_;
    s.error = std::move(e);
    return s;
  }
  disabled_ = false;
  s.reactivated = true;
  return s;
}

util::Status ElbowSupervisor::write(double extension_velocity_deg_s, int64_t now_ns) {
  if (disabled_) return util::ok_status();  // nothing to write: the motor is off
  auto s = elbow_.write(extension_velocity_deg_s);
  if (s) return s;
  elbow_.deactivate();
  disabled_ = true;
  next_try_ns_ = now_ns + retry_ns_;
  return s;
}

}  // namespace ceac::hw
