// The controller node's guards: stale / invalid input stops at once, resume re-seeds, dt guard,
// actuator clamp, soft ROM limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include "control/control_loop.hpp"

using namespace ceac::control;

namespace {
LoopInput sample(uint64_t seq, double phi, double t, bool valid = true, double flexion = 90.0) {
  LoopInput in;
  in.sample = TrunkSample{seq, phi, t, valid};
  in.elbow_flexion_deg = flexion;
  return in;
}
LoopInput nothing(bool stale, double flexion = 90.0) {
  LoopInput in;
  in.input_stale = stale;
  in.elbow_flexion_deg = flexion;
  return in;
}
// Drives the loop to a moving state: upright, then a lean.
void lean(ControlLoop& loop, double& t, double phi = 15.0) {
  loop.step(sample(0, 0.0, t));
  for (int i = 1; i <= 5; ++i) loop.step(sample(i, phi, t += 0.01));
}
}  // namespace

TEST(ControlLoop, NoSampleYetMeansNoMotion) {
  ControlLoop loop(TrunkController{});
  auto d = loop.step(nothing(false));
  EXPECT_EQ(d.status, LoopStatus::kNoInput);
  EXPECT_EQ(d.command_deg_s, 0.0);
}

TEST(ControlLoop, RunsAndHoldsTheCommandBetweenSamples) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  auto d = loop.step(nothing(false));
  EXPECT_EQ(d.status, LoopStatus::kRunning);
  EXPECT_GT(d.command_deg_s, 0.0);
}

TEST(ControlLoop, StaleInputStopsAtOnceAndResumeReseedsWithoutJump) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  auto d = loop.step(nothing(true));
  EXPECT_EQ(d.status, LoopStatus::kNoInput);
  EXPECT_EQ(d.command_deg_s, 0.0);
  // The user leaned further meanwhile: resuming does not turn that into motion.
  d = loop.step(sample(6, 30.0, t += 1.0));
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
  EXPECT_EQ(d.status, LoopStatus::kRunning);
  d = loop.step(sample(7, 40.0, t += 0.01));
  EXPECT_GT(d.command_deg_s, 0.0);  // and it reacts to new motion again
}

TEST(ControlLoop, InvalidSampleStopsAtOnce) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  for (auto bad :
       {sample(9, 15.0, t + 0.01, false), sample(9, NAN, t + 0.01), sample(9, 15.0, INFINITY)}) {
    auto d = loop.step(bad);
    EXPECT_EQ(d.status, LoopStatus::kInvalidInput);
    EXPECT_EQ(d.command_deg_s, 0.0);
  }
  auto d = loop.step(sample(10, 20.0, t += 0.02));
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
}

TEST(ControlLoop, TimeGoingBackwardsOrLongGapsAreDropoutsNotHugeSteps) {
  ControlLoop loop(TrunkController{});
  double t = 10;
  lean(loop, t);
  auto d = loop.step(sample(6, 25.0, t - 5.0));  // source restarted its clock
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
  d = loop.step(sample(7, 25.0, t + 100.0));  // 105 s gap
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
}

TEST(ControlLoop, CommandClampedToTheActuatorMaximum) {
  LoopConfig cfg;
  cfg.max_velocity_deg_s = 50.0;
  ControlLoop loop(TrunkController{Parameters{0.0, 0.1, 30.0}}, cfg);
  double t = 0;
  loop.step(sample(0, 0.0, t));
  auto d = loop.step(sample(1, 40.0, t += 0.01));
  EXPECT_GT(d.law.omega_deg_s, 50.0);       // the law is not saturated ...
  EXPECT_DOUBLE_EQ(d.command_deg_s, 50.0);  // ... the command is
  d = loop.step(sample(2, -40.0, t += 0.01));
  EXPECT_DOUBLE_EQ(d.command_deg_s, -50.0);
}

TEST(ControlLoop, SoftRomLimitsStopMotionIntoThemButAllowLeaving) {
  LoopConfig cfg;
  cfg.min_flexion_deg = 5.0;
  cfg.max_flexion_deg = 135.0;
  ControlLoop loop(TrunkController{}, cfg);
  double t = 0;
  loop.step(sample(0, 0.0, t, true, 5.0));
  auto d = loop.step(sample(1, 15.0, t += 0.01, true, 4.0));  // extending at the extension limit
  EXPECT_EQ(d.command_deg_s, 0.0);
  EXPECT_TRUE(d.at_soft_limit);
  ControlLoop loop2(TrunkController{}, cfg);
  loop2.step(sample(0, 0.0, 0.0, true, 136.0));
  d = loop2.step(sample(1, 15.0, 0.01, true, 136.0));  // extending away from the flexion limit
  EXPECT_GT(d.command_deg_s, 0.0);
  EXPECT_FALSE(d.at_soft_limit);
  d = loop2.step(sample(2, -15.0, 0.02, true, 136.0));  // flexing into it
  EXPECT_EQ(d.command_deg_s, 0.0);
}

TEST(ControlLoop, ElbowFaultStopsAndLockedModeHolds) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  LoopInput in = nothing(false);
  in.elbow_ok = false;
  auto d = loop.step(in);
  EXPECT_EQ(d.status, LoopStatus::kElbowFault);
  EXPECT_EQ(d.command_deg_s, 0.0);
  ControlLoop locked(TrunkController{Parameters{}, Mode::kLocked});
  locked.step(sample(0, 0.0, 0.0));
  d = locked.step(sample(1, 30.0, 0.01));
  EXPECT_EQ(d.status, LoopStatus::kLocked);
  EXPECT_EQ(d.command_deg_s, 0.0);
}

// One garbage sample with a huge but finite phi used to pass as valid: the low-pass dragged
// phi_ref thousands of degrees off, and the elbow was driven for seconds (1e300: ~18 minutes).
TEST(ControlLoop, AnAngleNoTrunkCanHaveIsRefusedAndLeavesNoTrace) {
  for (double garbage : {1e6, -1e300, 121.0}) {
    ControlLoop loop(TrunkController{});
    double t = 0;
    for (int i = 0; i < 10; ++i) loop.step(sample(i, 0.0, t += 0.011));  // standing still
    auto d = loop.step(sample(10, garbage, t += 0.011));
    EXPECT_EQ(d.status, LoopStatus::kInvalidInput) << garbage;
    EXPECT_EQ(d.command_deg_s, 0.0) << garbage;
    EXPECT_NE(d.detail.find("not a trunk angle"), std::string::npos) << d.detail;
    // Standing still again: no motion at all afterwards, and the reference is where it was.
    for (int i = 11; i < 200; ++i) {
      d = loop.step(sample(i, 0.0, t += 0.011));
      ASSERT_EQ(d.command_deg_s, 0.0) << garbage << " at sample " << i;
    }
    EXPECT_NEAR(d.law.phi_ref_deg, 0.0, 1e-9) << garbage;
  }
  // The bound itself is a trunk angle, and it is configurable.
  LoopConfig cfg;
  cfg.max_abs_phi_deg = 60.0;
  ControlLoop loop(TrunkController{}, cfg);
  loop.step(sample(0, 0.0, 0.0));
  EXPECT_EQ(loop.step(sample(1, 59.0, 0.01)).status, LoopStatus::kRunning);
  EXPECT_EQ(loop.step(sample(2, 61.0, 0.02)).status, LoopStatus::kInvalidInput);
}

TEST(ControlLoop, ANonFiniteElbowReadingStopsInsteadOfDisablingTheSoftRom) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  for (double reading : {NAN, INFINITY, -INFINITY}) {
    auto d = loop.step(sample(20, 15.0, t += 0.01, true, reading));
    EXPECT_EQ(d.status, LoopStatus::kElbowFault) << reading;
    EXPECT_EQ(d.command_deg_s, 0.0) << reading;
  }
}

// After a stop (here: the watchdog's force_reseed) an iteration without a new sample must not
// re-apply the command held from before the stop.
TEST(ControlLoop, AStopClearsTheHeldCommand) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  lean(loop, t);
  ASSERT_GT(loop.step(nothing(false)).command_deg_s, 0.0);
  loop.force_reseed();
  auto d = loop.step(nothing(false));
  EXPECT_EQ(d.command_deg_s, 0.0);
  // Also after a refused sample, with the input otherwise fresh.
  ControlLoop loop2(TrunkController{});
  t = 0;
  lean(loop2, t);
  loop2.step(sample(9, NAN, t += 0.01));
  EXPECT_EQ(loop2.step(nothing(false)).command_deg_s, 0.0);
  // And the next valid sample resumes without a jump.
  d = loop2.step(sample(10, 15.0, t += 0.01));
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
}

// The tracker recalibrated while the person leant 20 deg forward: phi jumps 20 -> 0 in one
// sample, with a normal dt. That used to reverse the elbow (omega +42 -> -6 deg/s) although
// nobody moved; the loop now recalibrates on the new calibration and stops.
TEST(ControlLoop, ANewCalibrationOfTheSourceIsANewStartNotAMovement) {
  ControlLoop loop(TrunkController{});
  double t = 0;
  loop.step(sample(0, 0.0, t));
  LoopDecision d;
  for (int i = 1; i <= 30; ++i) d = loop.step(sample(i, 20.0, t += 0.011));
  ASSERT_GT(d.command_deg_s, 0.0);  // leaning: the elbow extends
  LoopInput recalibrated = sample(31, 0.0, t += 0.011);
  recalibrated.sample->calibration_id = 1;
  d = loop.step(recalibrated);
  EXPECT_TRUE(d.reseeded);
  EXPECT_EQ(d.command_deg_s, 0.0);
  EXPECT_NEAR(loop.controller().phi_ref0_deg(), 0.0, 1e-12);  // the new upright
  for (int i = 32; i < 60; ++i) {
    LoopInput in = sample(i, 0.0, t += 0.011);
    in.sample->calibration_id = 1;
    ASSERT_EQ(loop.step(in).command_deg_s, 0.0) << i;
  }
}

// A controller (re)started while the wearer leans (the independent probe of 18 Dec: started at
// +20 deg, the wearer then stood upright): with the first sample as upright, phi_ref0 was the
// lean, the freeze held phi_ref there, and standing up flexed the elbow to its soft limit at up
// to 30 deg/s. With a start window the law waits for the upright posture of the tracker's
// calibration and takes that as phi_ref0.
TEST(ControlLoop, AStartMidLeanWaitsForTheUprightPostureAndNeverTakesTheLeanAsUpright) {
  LoopConfig cfg;
  cfg.start_max_abs_phi_deg = 5.0;
  double t = 0;
  auto run_start_mid_lean = [&](LoopConfig c) {
    ControlLoop loop(TrunkController{}, c);
    double flexion = 90.0, worst_flex_rate = 0.0;
    uint64_t seq = 0;
    std::vector<LoopDecision> decisions;
    auto at = [&](double phi) {
      const LoopDecision d = loop.step(sample(++seq, phi, t += 0.011, true, flexion));
      flexion -= d.command_deg_s * 0.011;  // + extends
      worst_flex_rate = std::min(worst_flex_rate, d.command_deg_s);
      decisions.push_back(d);
    };
    for (int i = 0; i < 90; ++i) at(20.0);                   // 1 s held at +20 deg
    for (int i = 0; i <= 90; ++i) at(20.0 - 20.0 * i / 90);  // 1 s back to upright
    for (int i = 0; i < 270; ++i) at(0.0);                   // 3 s upright
    return std::make_tuple(flexion, worst_flex_rate, decisions, loop.controller().phi_ref0_deg());
  };
  const auto [flexion, worst_rate, decisions, ref0] = run_start_mid_lean(cfg);
  for (int i = 0; i < 90; ++i) {
    EXPECT_EQ(decisions[i].status, LoopStatus::kInvalidInput) << i;
    EXPECT_EQ(decisions[i].command_deg_s, 0.0) << i;
    EXPECT_NE(decisions[i].detail.find("upright start posture"), std::string::npos);
  }
  EXPECT_EQ(ref0, 0.0);              // the tracker's upright, not the lean
  EXPECT_NEAR(flexion, 90.0, 10.0);  // a CEAC transient at most, never the limit
  EXPECT_GT(worst_rate, -10.0);      // the start at <= 5 deg bounds it: lambda (5 - zeta)
  // The same start without the window (the old rule): the lean becomes upright.
  const auto [old_flexion, old_rate, old_decisions, old_ref0] = run_start_mid_lean(LoopConfig{});
  EXPECT_EQ(old_ref0, 20.0);
  EXPECT_GT(old_flexion, 125.0);  // driven towards the 135 deg soft limit
  // A new calibration of the tracker while leaning gives phi ~ 0 at once: it starts at once.
  ControlLoop loop(TrunkController{}, cfg);
  EXPECT_EQ(loop.step(sample(1, 0.3, 0.0)).status, LoopStatus::kRunning);
}
