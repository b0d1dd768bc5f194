// `ceac-controller --stop-motor`, systemd's ExecStopPost: a controller that was killed (a crash,
// the systemd watchdog) left the PWM output running at its last duty. The real executable, on a
// sysfs tree laid out as the kernel's, must leave it at duty 0 and disabled.
#include <gtest/gtest.h>

#include <filesystem>

#include "support.hpp"

using namespace ceac::test;
namespace fs = std::filesystem;

namespace {

// What a killed controller leaves behind: channel enabled at 50 % duty, direction set; and a
// controller.yaml whose elbow: drives it, followed by `rest` (other sections).
class KilledPwmController {
 public:
  explicit KilledPwmController(const std::string& rest = "", const std::string& elbow_extra = "") {
    fs::create_directories(pwm_ / "pwm0");
    write_file((pwm_ / "npwm").string(), "2\n");
    write_file((pwm_ / "export").string(), "");
    write_file((pwm_ / "pwm0" / "period").string(), "40000\n");
    write_file((pwm_ / "pwm0" / "duty_cycle").string(), "20000\n");
    write_file((pwm_ / "pwm0" / "enable").string(), "1\n");
    fs::create_directories(gpio_ / "gpio23");
    write_file((gpio_ / "export").string(), "");
    write_file((gpio_ / "gpio23" / "direction").string(), "out\n");
    write_file((gpio_ / "gpio23" / "value").string(), "1\n");
    write_file(tmp_.file("controller.yaml"),
               "elbow:\n  backend: pwm\n" + elbow_extra +
                   "  pwm:\n    pwm_root: " + (tmp_.path() / "pwm").string() +
                   "\n    pwm_chip: 0\n    pwm_channel: 0\n    period_ns: 40000\n"
                   "    direction_driver: sysfs\n    gpio_sysfs_root: " +
                   gpio_.string() + "\n    gpio_line: 23\n" + rest);
  }
  /// `ceac-controller --config controller.yaml --stop-motor`: its exit code.
  int stop_motor() {
    Process stop(bin("ceac-controller"), {"--config", tmp_.file("controller.yaml"), "--stop-motor"},
                 tmp_.file("stop.log"));
    return stop.wait(std::chrono::seconds(20));
  }
  std::string log() const { return read_file(tmp_.file("stop.log")); }
  std::string duty() const { return read_file((pwm_ / "pwm0" / "duty_cycle").string()); }
  std::string enable() const { return read_file((pwm_ / "pwm0" / "enable").string()); }

 private:
  TempDir tmp_;
  fs::path pwm_ = tmp_.path() / "pwm" / "pwmchip0";
  fs::path gpio_ = tmp_.path() / "gpio";
};

}  // namespace

TEST(StopMotor, AKilledControllersPwmOutputIsStoppedAndDisabled) {
  KilledPwmController killed;
  ASSERT_EQ(killed.stop_motor(), 0) << killed.log();
  EXPECT_EQ(killed.duty().substr(0, 1), "0");
  EXPECT_EQ(killed.enable().substr(0, 1), "0");
}

// A mistake outside elbow: (maybe what made the controller exit) must not keep ExecStopPost
// from stopping the motor: it is a warning, the output is stopped, exit 0.
TEST(StopMotor, AnErrorOutsideTheElbowSectionStillStopsTheMotor) {
  for (const std::string rest :
       {"law:\n  gain_per_s: \"fast\"\n", "input:\n  rate_hz: 0\n", "lwa:\n  gain_per_s: 2\n"}) {
    SCOPED_TRACE(rest);
    KilledPwmController killed(rest);
    ASSERT_EQ(killed.stop_motor(), 0) << killed.log();
    EXPECT_EQ(killed.duty().substr(0, 1), "0");
    EXPECT_EQ(killed.enable().substr(0, 1), "0");
  }
}

// A broken elbow: section leaves nothing to stop with: non-zero, and the key is named.
TEST(StopMotor, ABrokenElbowSectionFailsNamingTheKey) {
  KilledPwmController killed("", "  sim:\n    motor_time_constant_s: -1\n");
  EXPECT_NE(killed.stop_motor(), 0) << killed.log();
  EXPECT_NE(killed.log().find("elbow.sim.motor_time_constant_s"), std::string::npos)
      << killed.log();
}
