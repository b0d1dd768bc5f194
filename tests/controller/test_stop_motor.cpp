// `ceac-controller --stop-motor`, systemd's ExecStopPost: a controller that was killed (a crash,
// the systemd watchdog) left the PWM output running at its last duty. The real executable, on a
// sysfs tree laid out as the kernel's, must leave it at duty 0 and disabled.
#include <gtest/gtest.h>

#include "fake_pwm_sysfs.hpp"
#include "support.hpp"

using namespace ceac::test;

namespace {

// What a killed controller leaves behind: channel enabled at 50 % duty, direction set; and a
// controller.yaml whose elbow: drives it, followed by `rest` (other sections).
class KilledPwmController {
 public:
  explicit KilledPwmController(const std::string& rest = "", const std::string& elbow_extra = "") {
    pwm_.set("40000", "20000", true, true);
    write_file(tmp_.file("controller.yaml"), pwm_.elbow_yaml(elbow_extra) + rest);
  }
  /// `ceac-controller --config controller.yaml --stop-motor`: its exit code.
  int stop_motor() {
    Process stop(bin("ceac-controller"), {"--config", tmp_.file("controller.yaml"), "--stop-motor"},
                 tmp_.file("stop.log"));
    return stop.wait(std::chrono::seconds(20));
  }
  std::string log() const { return read_file(tmp_.file("stop.log")); }
  std::string duty() const { return pwm_.attr("duty_cycle"); }
  std::string enable() const { return pwm_.attr("enable"); }

 private:
  TempDir tmp_;
  FakePwmSysfs pwm_{tmp_.path()};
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
