// `ceac elbow calibrate` and `ceac elbow home` (the real executable) against the fake RoboClaw's
// E-TWO-like arm on a pseudo-terminal.
#include <gtest/gtest.h>

#include <cmath>

#include "fake_roboclaw.hpp"
#include "roboclaw/roboclaw_elbow.hpp"
#include "support.hpp"
#include "util/config.hpp"

using ceac::test::FakeRoboclaw;

namespace {
constexpr double kCpd = 23422.0;
FakeRoboclaw::Arm etwo_arm() {
  FakeRoboclaw::Arm arm;
  arm.stop_high_counts = 300000;                         // extension stop, flexion -2 deg
  arm.stop_low_counts = 300000 - kCpd * (140.0 - -2.0);  // flexion stop, 140 deg
  arm.duty_full_qpps = 4e7;
  return arm;
}
}  // namespace

TEST(ElbowCli, CalibrateWritesTheConfigAndHomeRestoresTheCount) {
  FakeRoboclaw fake;
  fake.set_arm(etwo_arm());
  ceac::test::TempDir tmp;
  const std::string out = tmp.file("elbow.yaml");
  const auto r = ceac::test::run(
      ceac::test::bin("ceac") + " elbow calibrate --device " + fake.slave_path() +
      " --yes --flexion-stop-deg 140 --max-flexion-deg 100 --out " + out + " < /dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node root = YAML::LoadFile(out);
  const auto c =
      ceac::hw::roboclaw_config_from(ceac::util::ConfigReader(root["elbow"]["roboclaw"], out));
  EXPECT_NEAR(c.counts_per_deg, kCpd, 0.5);
  EXPECT_EQ(c.encoder_sign, -1);
  EXPECT_EQ(c.offset_counts, 0);
  EXPECT_EQ(c.baud, 230400);
  EXPECT_DOUBLE_EQ(c.limits.min_flexion_deg, 0.0);
  EXPECT_DOUBLE_EQ(c.limits.max_flexion_deg, 100.0);
  EXPECT_NEAR(fake.encoder(), -kCpd * 140.0, 2);
  EXPECT_EQ(fake.commanded_qpps(), 0);

  fake.power_cycle();
  const auto h = ceac::test::run(ceac::test::bin("ceac") + " elbow home --config " + out +
                                 " --device " + fake.slave_path());
  ASSERT_EQ(h.exit_code, 0) << h.output;
  EXPECT_EQ(fake.encoder(), static_cast<int32_t>(std::lround(2.0 * kCpd)));

  // Without an angle and without a terminal to ask: a clear error, exit 1, nothing written.
  const auto bad = ceac::test::run(ceac::test::bin("ceac") + " elbow calibrate --device " +
                                   fake.slave_path() + " --yes --out " + tmp.file("x.yaml"));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("--flexion-stop-deg"), std::string::npos) << bad.output;
}
