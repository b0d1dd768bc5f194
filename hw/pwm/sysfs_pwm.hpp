#pragma once
// One channel of a hardware PWM through the Linux sysfs PWM ABI
// (Documentation/ABI/testing/sysfs-class-pwm):
//   <root>/pwmchipN/{npwm, export, unexport}, <root>/pwmchipN/pwmM/{period, duty_cycle, enable}
// Times are in nanoseconds; duty_cycle must never exceed period (the kernel refuses it).
// The root is configurable so that tests run against a temporary directory.
#include <cstdint>
#include <string>

#include "util/status.hpp"

namespace ceac::hw::pwm {

class SysfsPwm {
 public:
  SysfsPwm(const std::string& root, int chip, int channel);

  /// Exports the channel if needed (waiting up to export_timeout_ms for the kernel to create
  /// it), then sets duty 0, the period, and leaves it disabled.
  util::Status open(int64_t period_ns, int export_timeout_ms);
  /// Duty in ns, clamped to [0, period].
  util::Status set_duty_ns(int64_t duty_ns);
  util::Status enable(bool on);

  int64_t period_ns() const { return period_ns_; }
  int64_t duty_ns() const { return duty_ns_; }
  const std::string& chip_dir() const { return chip_dir_; }
  const std::string& channel_dir() const { return channel_dir_; }

 private:
  std::string chip_dir_;
  std::string channel_dir_;
  int channel_;
  int64_t period_ns_ = 0;
  int64_t duty_ns_ = -1;  // unknown until first written
};

}  // namespace ceac::hw::pwm
