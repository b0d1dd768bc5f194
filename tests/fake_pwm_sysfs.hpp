#pragma once
// A PWM chip and a GPIO line laid out as the kernel's sysfs, in a temporary directory, for the
// real ceac-controller's pwm backend: channel 0 of pwmchip0, direction on gpio23. The process
// tests use it to see what the controller leaves on the output (duty 0 and disabled, or not).
#include <filesystem>
#include <string>

#include "support.hpp"

namespace ceac::test {

class FakePwmSysfs {
 public:
  explicit FakePwmSysfs(const std::filesystem::path& root)
      : pwm_root_(root / "pwm"), chip_(pwm_root_ / "pwmchip0"), gpio_(root / "gpio") {
    set("0", "0", false, false);
  }

  /// The output as a controller left it: period and duty (ns, as the files hold them), enable,
  /// and the direction line.
  void set(const std::string& period_ns, const std::string& duty_ns, bool enabled,
           bool direction_high) {
    namespace fs = std::filesystem;
    fs::create_directories(chip_ / "pwm0");
    write_file((chip_ / "npwm").string(), "2\n");
    write_file((chip_ / "export").string(), "");
    write_file((chip_ / "pwm0" / "period").string(), period_ns + "\n");
    write_file((chip_ / "pwm0" / "duty_cycle").string(), duty_ns + "\n");
    write_file((chip_ / "pwm0" / "enable").string(), enabled ? "1\n" : "0\n");
    fs::create_directories(gpio_ / "gpio23");
    write_file((gpio_ / "export").string(), "");
    write_file((gpio_ / "gpio23" / "direction").string(), "out\n");
    write_file((gpio_ / "gpio23" / "value").string(), direction_high ? "1\n" : "0\n");
  }

  /// A controller.yaml `elbow:` section that drives this output; `extra` (indented two spaces)
  /// goes in after `backend: pwm`.
  std::string elbow_yaml(const std::string& extra = "") const {
    return "elbow:\n  backend: pwm\n" + extra + "  pwm:\n    pwm_root: " + pwm_root_.string() +
           "\n    pwm_chip: 0\n    pwm_channel: 0\n    period_ns: 40000\n"
           "    direction_driver: sysfs\n    gpio_sysfs_root: " +
           gpio_.string() + "\n    gpio_line: 23\n";
  }

  /// A channel attribute as the file holds it ("period", "duty_cycle", "enable").
  std::string attr(const std::string& name) const {
    return read_file((chip_ / "pwm0" / name).string());
  }
  bool enabled() const { return attr("enable").substr(0, 1) == "1"; }

 private:
  std::filesystem::path pwm_root_, chip_, gpio_;
};

}  // namespace ceac::test
