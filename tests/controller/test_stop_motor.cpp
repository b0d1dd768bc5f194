// `ceac-controller --stop-motor`, systemd's ExecStopPost: a controller that was killed (a crash,
// the systemd watchdog) left the PWM output running at its last duty. The real executable, on a
// sysfs tree laid out as the kernel's, must leave it at duty 0 and disabled.
#include <gtest/gtest.h>

#include <filesystem>

#include "support.hpp"

using namespace ceac::test;
namespace fs = std::filesystem;

TEST(StopMotor, AKilledControllersPwmOutputIsStoppedAndDisabled) {
  TempDir tmp;
  // What a killed controller leaves behind: channel enabled at 50 % duty, direction set.
  const fs::path pwm = tmp.path() / "pwm" / "pwmchip0";
  fs::create_directories(pwm / "pwm0");
  write_file((pwm / "npwm").string(), "2\n");
  write_file((pwm / "export").string(), "");
  write_file((pwm / "pwm0" / "period").string(), "40000\n");
  write_file((pwm / "pwm0" / "duty_cycle").string(), "20000\n");
  write_file((pwm / "pwm0" / "enable").string(), "1\n");
  const fs::path gpio = tmp.path() / "gpio";
  fs::create_directories(gpio / "gpio23");
  write_file((gpio / "export").string(), "");
  write_file((gpio / "gpio23" / "direction").string(), "out\n");
  write_file((gpio / "gpio23" / "value").string(), "1\n");
  write_file(tmp.file("controller.yaml"),
             "elbow:\n  backend: pwm\n  pwm:\n    pwm_root: " + (tmp.path() / "pwm").string() +
                 "\n    pwm_chip: 0\n    pwm_channel: 0\n    period_ns: 40000\n"
                 "    direction_driver: sysfs\n    gpio_sysfs_root: " +
                 gpio.string() + "\n    gpio_line: 23\n");
  Process stop(bin("ceac-controller"), {"--config", tmp.file("controller.yaml"), "--stop-motor"},
               tmp.file("stop.log"));
  ASSERT_EQ(stop.wait(std::chrono::seconds(20)), 0) << read_file(tmp.file("stop.log"));
  EXPECT_EQ(read_file((pwm / "pwm0" / "duty_cycle").string()).substr(0, 1), "0");
  EXPECT_EQ(read_file((pwm / "pwm0" / "enable").string()).substr(0, 1), "0");
}
