#include "pwm/sysfs_pwm.hpp"

#include <algorithm>
#include <filesystem>

#include "pwm/sysfs_io.hpp"

namespace ceac::hw::pwm {

SysfsPwm::SysfsPwm(const std::string& root, int chip, int channel)
    : chip_dir_(root + "/pwmchip" + std::to_string(chip)),
      channel_dir_(chip_dir_ + "/pwm" + std::to_string(channel)),
      channel_(channel) {}

util::Status SysfsPwm::open(int64_t period_ns, int export_timeout_ms) {
  std::error_code ec;
  if (!std::filesystem::is_directory(chip_dir_, ec))
    return util::error_status(
        "no PWM chip at " + chip_dir_ +
        " (on a Raspberry Pi enable it with 'dtoverlay=pwm' or 'dtoverlay=pwm-2chan' in "
        "config.txt and reboot; check the chip number with 'ls /sys/class/pwm')");
  if (auto npwm = read_attr(chip_dir_ + "/npwm")) {
    try {
      if (channel_ >= std::stoi(*npwm))
        return util::error_status(chip_dir_ + " has " + *npwm + " channel(s); channel " +
                                  std::to_string(channel_) + " does not exist");
    } catch (const std::exception&) {
      // An unreadable npwm is not fatal: the export below will tell.
    }
  }
  if (!std::filesystem::exists(channel_dir_ + "/enable", ec)) {
    if (auto s = write_attr(chip_dir_ + "/export", std::to_string(channel_)); !s)
      return s.context("cannot export PWM channel");
    if (!wait_for(channel_dir_ + "/enable", export_timeout_ms))
      return util::error_status("PWM channel " + channel_dir_ + " did not appear within " +
                                std::to_string(export_timeout_ms) + " ms of the export");
  }
  // Order matters to the kernel: duty 0 first (always <= any period), then the period.
  if (auto s = write_attr(channel_dir_ + "/duty_cycle", "0"); !s) return s;
  if (auto s = write_attr(channel_dir_ + "/period", std::to_string(period_ns)); !s) return s;
  period_ns_ = period_ns;
  duty_ns_ = 0;
  return enable(false);
}

util::Status SysfsPwm::set_duty_ns(int64_t duty_ns) {
  duty_ns = std::clamp<int64_t>(duty_ns, 0, period_ns_);
  if (duty_ns == duty_ns_) return util::ok_status();  // sysfs writes are syscalls: skip repeats
  auto s = write_attr(channel_dir_ + "/duty_cycle", std::to_string(duty_ns));
  duty_ns_ = s ? duty_ns : -1;
  return s;
}

util::Status SysfsPwm::enable(bool on) {
  return write_attr(channel_dir_ + "/enable", on ? "1" : "0");
}

}  // namespace ceac::hw::pwm
