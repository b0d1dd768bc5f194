// Tracker input: the lab's row format, validation by kind, simulated profiles; the E-TWO model.
#include <gtest/gtest.h>

#include <cmath>

#include "elbow/elbow_limits_config.hpp"
#include "elbow/elbow_supervisor.hpp"
#include "elbow/sim_elbow.hpp"
#include "kinematics/trunk_angle.hpp"
#include "tracker/pose.hpp"
#include "tracker/sources.hpp"

using namespace ceac::hw;

TEST(PoseRow, ParsesTheLabLayout) {
  auto p = parse_pose_row("17,12.5,0.1,1.4,-0.2,0.9998,-0.0175,0,0");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->index, 17u);
  EXPECT_DOUBLE_EQ(p->device_time_s, 12.5);
  EXPECT_DOUBLE_EQ(p->position_m[2], -0.2);
  EXPECT_DOUBLE_EQ(p->q_wxyz[1], -0.0175);
  EXPECT_FALSE(parse_pose_row("1,2,3"));
  EXPECT_FALSE(parse_pose_row("a,b,c,d,e,f,g,h,i"));
  EXPECT_FALSE(parse_pose_row("1,2,3,4,5,6,7,8,9,10"));
  EXPECT_FALSE(parse_pose_row(std::string(600, '1')));
  for (const std::string bad : {"1,2,3", "a,b,c,d,e,f,g,h,i", ",1,2,3,4,5,6,7,8"}) {
    const auto r = parse_pose_row(bad);
    EXPECT_FALSE(r.status().ok()) << bad;
    EXPECT_FALSE(r.status().message().empty()) << bad;  // says why, for the log
  }
  auto rows = split_rows("1,2\r\n\n3,4\n");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], "1,2");
}

TEST(PoseValidator, RejectsEachKind) {
  PoseValidator v;
  auto good = *parse_pose_row("0,1.0,0,1.4,0,1,0,0,0");
  EXPECT_FALSE(v.check(good));
  auto nan = *parse_pose_row("1,1.01,nan,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(nan), Rejection::kNonFinite);
  auto degenerate = *parse_pose_row("1,1.02,0,1.4,0,0,0,0,0");
  EXPECT_EQ(v.check(degenerate), Rejection::kDegenerateQuaternion);
  auto back = *parse_pose_row("1,0.5,0,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(back), Rejection::kTimeBackwards);
  auto jump = *parse_pose_row("1,1.03,2.0,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(jump), Rejection::kJump);
  // A relocalisation: accepted once the new pose has held for the hold-off (0.25 s), so that
  // the controller sees a gap longer than its max_dt and re-seeds.
  auto after = *parse_pose_row("1,1.04,2.01,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(after), Rejection::kJump);
  auto held = *parse_pose_row("1,1.29,2.01,1.4,0,1,0,0,0");
  EXPECT_FALSE(v.check(held));
  auto turn = *parse_pose_row("1,1.30,2.01,1.4,0,0.7071,0.7071,0,0");  // 90 deg in one sample
  EXPECT_EQ(v.check(turn), Rejection::kJump);
  // Back at the pose before that glitch: accepted at once; |q| = 1.01 is normalised.
  auto slightly = *parse_pose_row("1,1.31,2.01,1.4,0,1.01,0,0,0");
  EXPECT_FALSE(v.check(slightly));
  EXPECT_NEAR(slightly.q_wxyz[0], 1.0, 1e-12);
  auto resent = slightly;
  EXPECT_EQ(v.check(resent), Rejection::kDuplicate);  // a datagram sent twice
}

// Found in review: one bad time stamp, or a tracker PC whose clock reset, made every later pose
// "time going backwards" for good (the sender tool's --loop did it on its own each lap).
TEST(PoseValidator, RecoversFromAClockResetAndIgnoresALoneBadTimeStamp) {
  PoseValidator v;
  auto row = [](double t) {
    return *parse_pose_row("0," + std::to_string(t) + ",0,1.4,0,1,0,0,0");
  };
  for (int i = 0; i < 10; ++i) {
    auto p = row(1000.0 + 0.011 * i);
    ASSERT_FALSE(v.check(p));
  }
  auto outlier = row(1e12);  // one wild time stamp: refused, and the stream goes on
  EXPECT_EQ(v.check(outlier), Rejection::kTimeJump);
  auto next = row(1000.2);
  EXPECT_FALSE(v.check(next));
  // The clock resets to 0: three consistent samples establish the new base.
  auto a = row(0.0), b = row(0.011), c = row(0.022), d = row(0.033);
  EXPECT_EQ(v.check(a), Rejection::kTimeBackwards);
  EXPECT_EQ(v.check(b), Rejection::kTimeBackwards);
  EXPECT_FALSE(v.check(c));
  EXPECT_FALSE(v.check(d));
}

TEST(SimSource, ProfilesAndPosesGiveTheIntendedFlexion) {
  SimProfile p;
  p.kind = "step";
  p.sway_deg = 0.0;
  p.start_s = 1.0;
  p.amplitude_deg = 12.0;
  p.period_s = 0.0;
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 1.5), 12.0);
  p.kind = "ramp";
  p.ramp_deg_s = 4.0;
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 2.0), 4.0);
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 10.0), 12.0);
  ceac::kinematics::TrunkAngleEstimator est;
  auto upright = pose_for_flexion(0.0);
  est.calibrate(Eigen::Quaterniond(upright.q_wxyz[0], upright.q_wxyz[1], upright.q_wxyz[2],
                                   upright.q_wxyz[3]));
  auto bent = pose_for_flexion(23.0);
  EXPECT_NEAR(*est.flexion_deg(Eigen::Quaterniond(bent.q_wxyz[0], bent.q_wxyz[1], bent.q_wxyz[2],
                                                  bent.q_wxyz[3])),
              23.0, 1e-9);
  p.kind = "spiral";
  EXPECT_THROW(make_sim_source(p), std::invalid_argument);
}

TEST(EtwoModel, LagSaturationAndHardStops) {
  EtwoModelParams params;
  params.position_noise_deg = 0.0;
  params.initial_flexion_deg = 90.0;
  EtwoModel m(params);
  m.step(0.05, 30.0);  // one time constant: 63 % of the command
  EXPECT_NEAR(m.extension_velocity_deg_s(), 30.0 * (1 - std::exp(-1.0)), 1e-9);
  for (int i = 0; i < 200; ++i) m.step(0.005, -500.0);  // flexing against gravity: capped at 50
  EXPECT_NEAR(m.extension_velocity_deg_s(), -50.0, 1e-6);
  for (int i = 0; i < 2000; ++i) m.step(0.005, -50.0);
  EXPECT_DOUBLE_EQ(m.flexion_deg(), params.hard_max_flexion_deg);  // hard stop
  for (int i = 0; i < 4000; ++i) m.step(0.005, 60.0);
  EXPECT_DOUBLE_EQ(m.flexion_deg(), params.hard_min_flexion_deg);
}

namespace {
/// A noise-free simulated E-TWO on a manual clock (`now`, ns), configured, not yet active.
struct ManualSimElbow {
  explicit ManualSimElbow(double initial_flexion_deg = 90.0, ElbowLimits limits = {})
      : elbow(
            params(initial_flexion_deg), [this] { return now; }, limits) {
    EXPECT_FALSE(elbow.configure());
  }
  static EtwoModelParams params(double initial_flexion_deg) {
    EtwoModelParams p;
    p.position_noise_deg = 0.0;
    p.initial_flexion_deg = initial_flexion_deg;
    return p;
  }
  int64_t now = 0;
  SimElbow elbow;
};
}  // namespace

TEST(SimElbow, FollowsCommandsThroughTheInterfaceAndStopsWhenDeactivated) {
  ManualSimElbow sim;
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  EXPECT_FALSE(elbow.write(10.0));  // not active yet
  ASSERT_FALSE(elbow.activate());
  ASSERT_TRUE(elbow.write(20.0));
  now += 1'000'000'000;
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));
  EXPECT_NEAR(r.flexion_deg, 90.0 - 20.0 * (1.0 - 0.05), 0.2);  // 1 s at 20 deg/s, minus the lag
  elbow.deactivate();
  const double at_stop = elbow.true_flexion_deg();
  now += 1'000'000'000;
  EXPECT_NEAR(elbow.true_flexion_deg(), at_stop, 1.1);  // only the lag's coast remains
  elbow.inject_fault(true);
  EXPECT_FALSE(elbow.read(r));
  EXPECT_TRUE(r.fault);
}

// The interface's promise: every backend enforces the limits on its own, the simulated one too
// (it used to accept write(1000) and drive the model into its hard stop).
TEST(SimElbow, EnforcesTheVelocityClampAndTheSoftRomOnItsOwn) {
  ManualSimElbow sim(70.0, ElbowLimits{30.0, 5.0, 135.0});
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  ASSERT_FALSE(elbow.activate());
  ASSERT_TRUE(elbow.write(1000.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 30.0);
  ASSERT_TRUE(elbow.write(-1000.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), -30.0);
  // Extend into the 5 deg limit: the command is refused once the elbow is there.
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(elbow.write(30.0));
    now += 5'000'000;
  }
  EXPECT_GE(elbow.true_flexion_deg(), 5.0);  // stopped at the soft limit, not the 0 deg stop
  EXPECT_LT(elbow.true_flexion_deg(), 5.5);
  ASSERT_TRUE(elbow.write(30.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 0.0);
  ASSERT_TRUE(elbow.write(-10.0));  // leaving the limit is allowed
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), -10.0);
}

// A failed write used to be only counted: a PWM output kept its last duty with enable=1. Now the
// motor is disabled at once, nothing is written while it is, and re-activation is retried.
TEST(ElbowSupervisor, AFailedWriteDisablesTheMotorUntilItCanBeReactivated) {
  ManualSimElbow sim;
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  ASSERT_FALSE(elbow.activate());
  ceac::hw::ElbowSupervisor supervisor(elbow, 500'000'000);
  ASSERT_TRUE(supervisor.write(20.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 20.0);

  elbow.inject_fault(true);  // the cable is pulled
  EXPECT_FALSE(supervisor.write(20.0, now));
  EXPECT_TRUE(supervisor.disabled());
  elbow.inject_fault(false);
  now += 100'000'000;
  EXPECT_FALSE(supervisor.service(now).reactivated);  // not yet due
  EXPECT_TRUE(supervisor.write(20.0, now));           // nothing written while disabled ...
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 0.0);     // ... and the motor is off
  now += 500'000'000;
  EXPECT_TRUE(supervisor.service(now).reactivated);
  EXPECT_FALSE(supervisor.disabled());
  ASSERT_TRUE(supervisor.write(10.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 10.0);

  // Deactivated from another thread (the watchdog): the same path back.
  elbow.deactivate();
  supervisor.mark_deactivated();
  EXPECT_TRUE(supervisor.service(now).reactivated);
  ASSERT_TRUE(supervisor.write(5.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 5.0);
}

// The controller combined its top-level limits with a backend's own by overwriting the latter:
// a ROM narrowed for one participant under elbow.pwm.limits was silently lost.
TEST(ElbowLimits, TheTighterOfTwoSetsApplies) {
  const ElbowLimits top{50.0, 5.0, 135.0}, backend{40.0, 20.0, 150.0};
  const ElbowLimits t = tighter(top, backend, "limits and elbow.pwm.limits");
  EXPECT_DOUBLE_EQ(t.max_velocity_deg_s, 40.0);
  EXPECT_DOUBLE_EQ(t.min_flexion_deg, 20.0);
  EXPECT_DOUBLE_EQ(t.max_flexion_deg, 135.0);
  try {
    tighter(top, ElbowLimits{50.0, 140.0, 145.0}, "limits and elbow.pwm.limits");
    ADD_FAILURE() << "disjoint ROMs accepted";
  } catch (const ceac::util::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("elbow.pwm.limits"), std::string::npos) << e.what();
  }
}

// Finding 10 of issue 16: the simulated E-TWO coasted to 137.7 deg for a 135 deg limit (the
// limit was checked on the position only, with no braking margin for the motor's lag). Driven
// at full speed into either limit, it now stops inside the ROM.
TEST(SimElbow, FullSpeedIntoASoftLimitNeverPassesIt) {
  for (const double v : {-50.0, 50.0}) {
    ManualSimElbow sim(70.0, ElbowLimits{50.0, 5.0, 135.0});
    ASSERT_FALSE(sim.elbow.activate());
    double lowest = 1e9, highest = -1e9;
    for (int i = 0; i < 1000; ++i) {  // 5 s at 200 Hz: far enough to reach either limit
      ASSERT_TRUE(sim.elbow.write(v));
      sim.now += 5'000'000;
      lowest = std::min(lowest, sim.elbow.true_flexion_deg());
      highest = std::max(highest, sim.elbow.true_flexion_deg());
    }
    if (v < 0) {
      EXPECT_LE(highest, 135.0) << "flexing at 50 deg/s";
      EXPECT_GT(highest, 133.0);  // it got there
    } else {
      EXPECT_GE(lowest, 5.0) << "extending at 50 deg/s";
      EXPECT_LT(lowest, 7.0);
    }
  }
}
