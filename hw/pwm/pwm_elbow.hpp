#pragma once
// The elbow motor behind an H-bridge on the Pi: speed = hardware PWM duty (sysfs PWM), direction
// = one GPIO (libgpiod). Duty = |v| / max_velocity_deg_s of the period; direction pin = sign.
//
// Open loop: there is no position sensor on this drive, so read() reports the position
// ESTIMATED by integrating the applied command from initial_flexion_deg (clamped to the ROM, and
// used for the soft ROM stop), and the commanded velocity as the measured one. Drift grows with
// time and load. If position_file is set (a potentiometer through an ADC, e.g. an IIO
// in_voltageN_raw file), read() measures flexion = (raw - adc_offset) / adc_counts_per_deg.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "elbow/elbow_interface.hpp"
#include "pwm/direction_pin.hpp"
#include "pwm/sysfs_pwm.hpp"

namespace ceac::util {
class ConfigReader;
}

namespace ceac::hw {

struct PwmElbowConfig {
  std::string pwm_root = "/sys/class/pwm";  ///< sysfs PWM class directory (tests: a temp dir)
  int pwm_chip = 0;                         ///< N of pwmchipN
  int pwm_channel = 0;                      ///< channel M of pwmchipN/pwmM (Pi: 0 = GPIO18)
  int64_t period_ns = 50'000;               ///< PWM period (ns); 50 us = 20 kHz, inaudible
  double max_velocity_deg_s = 50.0;         ///< joint velocity at 100 % duty (deg/s)
  std::string direction_driver = "gpiod";   ///< "gpiod" (libgpiod) or "sysfs" (/sys/class/gpio)
  std::string gpio_chip = "gpiochip0";      ///< libgpiod chip name or /dev path
  unsigned gpio_line = 23;                  ///< direction line (gpiod offset / sysfs number)
  std::string gpio_sysfs_root = "/sys/class/gpio";  ///< for direction_driver: sysfs
  int extend_level = 1;                             ///< direction pin level that EXTENDS the elbow
  ElbowLimits limits;                 ///< velocity clamp and soft ROM (on the estimate)
  double initial_flexion_deg = 90.0;  ///< assumed start position of the open-loop estimate
  std::string position_file;          ///< optional ADC raw-value file; empty = open loop
  double adc_counts_per_deg = 10.0;   ///< ADC counts per degree (negative if inverted)
  double adc_offset = 0.0;            ///< ADC value at flexion 0 deg
  int export_timeout_ms = 1000;       ///< wait for the kernel to create exported nodes
};

/// Reads the keys of a `pwm:` section (see docs/hardware.md). Throws util::ConfigError.
PwmElbowConfig pwm_config_from(const util::ConfigReader& reader, PwmElbowConfig defaults = {});

class PwmElbow : public ElbowInterface {
 public:
  /// `pin` overrides the direction pin built from the config (tests).
  explicit PwmElbow(PwmElbowConfig config, std::unique_ptr<pwm::DirectionPin> pin = nullptr);
  ~PwmElbow() override;

  util::Status configure() override;
  util::Status activate() override;
  void deactivate() override;
  /// Disables the PWM output: under the device lock if it is free, else by writing 0 to the
  /// channel's `enable` file directly (an independent sysfs write; no shared state touched).
  bool emergency_stop() override;
  util::Status read(ElbowReading& out) override;
  util::Status write(double extension_velocity_deg_s) override;
  const char* backend() const override { return "pwm"; }

  bool open_loop() const { return cfg_.position_file.empty(); }

 private:
  /// Advances the open-loop estimate to `now_ns` with the velocity applied since the last call.
  void integrate(int64_t now_ns);

  PwmElbowConfig cfg_;
  pwm::SysfsPwm pwm_;
  std::unique_ptr<pwm::DirectionPin> pin_;
  // The controller's watchdog may call deactivate() while the loop is inside read() or write():
  // every call holds this, so device exchanges never interleave (they are bounded by their own
  // timeouts, so the wait is too).
  std::mutex io_mutex_;
  void deactivate_locked();
  std::atomic<bool> configured_{false};
  bool active_ = false;
  int direction_ = 0;          // last level written: +1 extend, -1 flex, 0 unknown
  double applied_v_ = 0.0;     // extension velocity now applied (deg/s)
  double estimate_deg_ = 0.0;  // open-loop flexion estimate (or last measurement)
  int64_t estimate_t_ns_ = 0;
  double last_measured_deg_ = 0.0;
  int64_t last_measured_t_ns_ = 0;
  bool have_measurement_ = false;
};

}  // namespace ceac::hw
