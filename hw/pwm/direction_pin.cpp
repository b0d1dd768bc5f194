#include "pwm/direction_pin.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "pwm/sysfs_io.hpp"
#include "util/errno_text.hpp"

namespace ceac::hw::pwm {

GpiodDirectionPin::GpiodDirectionPin(std::string chip, unsigned line, std::string consumer)
    : chip_name_(std::move(chip)), offset_(line), consumer_(std::move(consumer)) {}

GpiodDirectionPin::~GpiodDirectionPin() { release(); }

std::string GpiodDirectionPin::describe() const {
  return chip_name_ + " line " + std::to_string(offset_);
}

util::Status GpiodDirectionPin::open() {
  release();
  chip_ = chip_name_.rfind('/', 0) == 0 ? gpiod_chip_open(chip_name_.c_str())
                                        : gpiod_chip_open_by_name(chip_name_.c_str());
  if (chip_ == nullptr)
    return util::error_status("cannot open GPIO chip '" + chip_name_ +
                              "': " + util::errno_text(errno) +
                              " (list chips with 'gpiodetect'; user needs access to "
                              "/dev/gpiochip*)");
  line_ = gpiod_chip_get_line(chip_, offset_);
  if (line_ == nullptr) {
    const int err = errno;
    release();
    return util::error_status("GPIO chip '" + chip_name_ + "' has no line " +
                              std::to_string(offset_) + ": " + util::errno_text(err));
  }
  if (gpiod_line_request_output(line_, consumer_.c_str(), 0) != 0) {
    const int err = errno;
    line_ = nullptr;
    release();
    return util::error_status("cannot claim " + describe() +
                              " as an output: " + util::errno_text(err) +
                              " (in use by another program? see 'gpioinfo')");
  }
  return util::ok_status();
}

util::Status GpiodDirectionPin::set(bool high) {
  if (line_ == nullptr) return util::error_status(describe() + ": not open");
  if (gpiod_line_set_value(line_, high ? 1 : 0) != 0)
    return util::error_status("cannot set " + describe() + ": " + util::errno_text(errno));
  return util::ok_status();
}

void GpiodDirectionPin::release() {
  if (line_ != nullptr) {
    gpiod_line_set_value(line_, 0);
    gpiod_line_release(line_);
    line_ = nullptr;
  }
  if (chip_ != nullptr) {
    gpiod_chip_close(chip_);
    chip_ = nullptr;
  }
}

SysfsDirectionPin::SysfsDirectionPin(std::string root, unsigned gpio, int export_timeout_ms)
    : root_(std::move(root)), gpio_(gpio), export_timeout_ms_(export_timeout_ms) {}

std::string SysfsDirectionPin::describe() const { return root_ + "/gpio" + std::to_string(gpio_); }

util::Status SysfsDirectionPin::open() {
  const std::string dir = describe();
  std::error_code ec;
  if (!std::filesystem::exists(dir + "/value", ec)) {
    if (!std::filesystem::is_directory(root_, ec))
      return util::error_status("no sysfs GPIO directory " + root_ +
                                " (kernel without CONFIG_GPIO_SYSFS? use "
                                "direction_driver: gpiod)");
    if (auto s = write_attr(root_ + "/export", std::to_string(gpio_)); !s)
      return s.context("cannot export GPIO " + std::to_string(gpio_));
    if (!wait_for(dir + "/value", export_timeout_ms_))
      return util::error_status(dir + " did not appear within " +
                                std::to_string(export_timeout_ms_) + " ms of the export");
  }
  // "low" = output, initially low, in one step (no glitch), per the sysfs GPIO ABI.
  if (auto s = write_attr(dir + "/direction", "low"); !s) return s;
  open_ = true;
  return set(false);
}

util::Status SysfsDirectionPin::set(bool high) {
  if (!open_) return util::error_status(describe() + ": not open");
  return write_attr(describe() + "/value", high ? "1" : "0");
}

void SysfsDirectionPin::release() {
  if (open_) (void)set(false);  // best effort: the line is given back either way
  open_ = false;
}

}  // namespace ceac::hw::pwm
