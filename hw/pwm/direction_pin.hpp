#pragma once
// The H-bridge direction input: one GPIO output. libgpiod on the Pi; the legacy sysfs GPIO ABI
// (/sys/class/gpio, also what tests fake in a temporary directory); or anything a test injects.
#include <memory>
#include <string>

#include "util/status.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace ceac::hw::pwm {

class DirectionPin {
 public:
  virtual ~DirectionPin() = default;
  /// Claims the line as an output, driven low. The error names the line.
  virtual util::Status open() = 0;
  /// Drives the line.
  virtual util::Status set(bool high) = 0;
  /// Drives it low and gives it back. Safe to call more than once, or before open().
  virtual void release() = 0;
  virtual std::string describe() const = 0;
};

/// libgpiod 1.6 (Debian 12): gpiod_chip_open_by_name / _get_line / _line_request_output.
class GpiodDirectionPin : public DirectionPin {
 public:
  /// `chip`: "gpiochip0" (a name) or "/dev/gpiochip0" (a path); `line`: offset on that chip
  /// (on a Pi, the BCM GPIO number).
  GpiodDirectionPin(std::string chip, unsigned line, std::string consumer = "ceac-elbow");
  ~GpiodDirectionPin() override;
  util::Status open() override;
  util::Status set(bool high) override;
  void release() override;
  std::string describe() const override;

 private:
  std::string chip_name_;
  unsigned offset_;
  std::string consumer_;
  gpiod_chip* chip_ = nullptr;
  gpiod_line* line_ = nullptr;
};

/// The deprecated sysfs GPIO ABI: <root>/export, <root>/gpioN/{direction, value}.
class SysfsDirectionPin : public DirectionPin {
 public:
  SysfsDirectionPin(std::string root, unsigned gpio, int export_timeout_ms = 1000);
  util::Status open() override;
  util::Status set(bool high) override;
  void release() override;
  std::string describe() const override;

 private:
  std::string root_;
  unsigned gpio_;
  int export_timeout_ms_;
  bool open_ = false;
};

}  // namespace ceac::hw::pwm
