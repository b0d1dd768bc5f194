// The control core against the paper's equations and properties.
#include <gtest/gtest.h>

#include <cmath>

#include "control/trunk_controller.hpp"

using ceac::control::Mode;
using ceac::control::Parameters;
using ceac::control::TrunkController;

namespace {
constexpr double kPi = 3.14159265358979323846;

// Integrates omega (held between samples) over a phi(t) profile; returns the elbow travel.
template <typename Profile>
double integrate(TrunkController& c, Profile phi, double duration_s, double rate_hz,
                 double* max_abs_omega = nullptr) {
  const double dt = 1.0 / rate_hz;
  double theta = 0.0, omega = 0.0, max_omega = 0.0;
  c.update(phi(0.0), 0.0);
  const int n = static_cast<int>(std::lround(duration_s * rate_hz));
  for (int i = 1; i <= n; ++i) {
    theta += omega * dt;
    omega = c.update(phi(i * dt), dt).omega_deg_s;
    max_omega = std::fmax(max_omega, std::fabs(omega));
  }
  if (max_abs_omega) *max_abs_omega = max_omega;
  return theta;
}
}  // namespace

TEST(Parameters, PaperDefaults) {
  Parameters p;
  EXPECT_DOUBLE_EQ(p.deadzone_deg, 2.0);
  EXPECT_DOUBLE_EQ(p.cutoff_hz, 0.1);
  EXPECT_DOUBLE_EQ(p.gain_per_s, 3.0);
  EXPECT_NEAR(p.tau_s(), 1.0 / (2 * kPi * 0.1), 1e-12);  // ~1.59 s, "tau ~ 1.6 s"
}

TEST(Parameters, InvalidOnesAreRefusedNamingTheParameter) {
  using ceac::control::validate;
  EXPECT_FALSE(validate(Parameters{}));
  EXPECT_FALSE(validate(Parameters{0.0, 0.1, 0.0}));  // zeta = 0 and lambda = 0 are allowed
  auto e = validate(Parameters{-1.0, 0.1, 3.0});
  ASSERT_TRUE(e);
  EXPECT_NE(e->find("deadzone_deg"), std::string::npos);
  e = validate(Parameters{2.0, 0.0, 3.0});
  ASSERT_TRUE(e);
  EXPECT_NE(e->find("cutoff_hz"), std::string::npos);
  e = validate(Parameters{2.0, 0.1, -3.0});
  ASSERT_TRUE(e);
  EXPECT_NE(e->find("gain_per_s"), std::string::npos);
  EXPECT_TRUE(validate(Parameters{NAN, 0.1, 3.0}));
  EXPECT_TRUE(validate(Parameters{2.0, INFINITY, 3.0}));
  EXPECT_TRUE(validate(Parameters{2.0, 0.1, NAN}));
  EXPECT_THROW(TrunkController(Parameters{2.0, -0.1, 3.0}), std::invalid_argument);

  TrunkController c;
  EXPECT_TRUE(c.set_parameters(Parameters{2.0, -1.0, 3.0}));
  EXPECT_DOUBLE_EQ(c.parameters().cutoff_hz, 0.1);  // unchanged after a refusal
  EXPECT_FALSE(c.set_parameters(Parameters{1.0, 0.2, 2.0}));
  EXPECT_DOUBLE_EQ(c.parameters().cutoff_hz, 0.2);
}

TEST(DeadzoneLaw, MatchesThePiecewiseDefinition) {
  Parameters p{2.0, 0.1, 3.0};
  using ceac::control::deadzone_law;
  EXPECT_DOUBLE_EQ(deadzone_law(0.0, p), 0.0);
  EXPECT_DOUBLE_EQ(deadzone_law(2.0, p), 0.0);  // |eps| <= zeta
  EXPECT_DOUBLE_EQ(deadzone_law(-2.0, p), 0.0);
  EXPECT_DOUBLE_EQ(deadzone_law(5.0, p), 9.0);    // 3 * (5 - 2)
  EXPECT_DOUBLE_EQ(deadzone_law(-5.0, p), -9.0);  // 3 * (-5 + 2)
}

TEST(Ceac, FirstSampleCalibratesAndGivesNoMotion) {
  TrunkController c;
  const auto out = c.update(7.0, 0.0);
  EXPECT_TRUE(c.calibrated());
  EXPECT_DOUBLE_EQ(c.phi_ref0_deg(), 7.0);
  EXPECT_DOUBLE_EQ(out.omega_deg_s, 0.0);
}

TEST(Ceac, StepGivesDeltaThetaEqualLambdaTauDeltaPhiWithoutDeadzone) {
  for (double rate : {60.0, 90.0, 1000.0}) {
    Parameters p{0.0, 0.1, 3.0};
    TrunkController c(p);
    const double step = 10.0;
    const double theta = integrate(
        c, [&](double t) { return t > 0 ? step : 0.0; }, 40.0, rate);
    const double expected = p.gain_per_s * p.tau_s() * step;  // 47.7 deg
    EXPECT_NEAR(theta, expected, 0.01 * expected) << "rate " << rate;
  }
}

TEST(Ceac, ExtensionForForwardLeanFlexionForBackward) {
  TrunkController c;
  c.update(0.0, 0.0);
  EXPECT_GT(c.update(10.0, 0.01).omega_deg_s, 0.0);  // forward lean -> extension (+)
  TrunkController d;
  d.update(10.0, 0.0);
  d.update(20.0, 1.0);  // raise phi_ref above phi_ref0
  for (int i = 0; i < 200; ++i) d.update(20.0, 0.05);
  EXPECT_LT(d.update(12.0, 0.01).omega_deg_s, 0.0);  // lean back -> flexion (-)
}

TEST(Ceac, TrunkSlowerThanNoEffectSpeedNeverMovesTheElbow) {
  Parameters p;  // zeta 2 deg, f_c 0.1 Hz: no-effect speed 2 pi f_c zeta = 1.257 deg/s
  const double no_effect = 2 * kPi * p.cutoff_hz * p.deadzone_deg;
  double max_omega = 0;
  TrunkController slow(p);
  integrate(
      slow, [&](double t) { return 0.95 * no_effect * t; }, 60.0, 90.0, &max_omega);
  EXPECT_EQ(max_omega, 0.0);
  // ... and just above it the elbow does move (the bound is tight).
  TrunkController fast(p);
  integrate(
      fast, [&](double t) { return 1.1 * no_effect * t; }, 60.0, 90.0, &max_omega);
  EXPECT_GT(max_omega, 0.0);
}

TEST(Ceac, SwayInsideTheDeadzoneNeverMovesTheElbow) {
  // Symmetric sway: the freeze rectifies it (phi_ref rides up on forward halves, stops at phi_ref0
  // on backward ones), so the margin is amplitude + mean lift < zeta, not amplitude < zeta.
  double max_omega = 0;
  TrunkController c;
  integrate(
      c, [](double t) { return 1.5 * std::sin(2 * kPi * 0.5 * t); }, 30.0, 90.0, &max_omega);
  EXPECT_EQ(max_omega, 0.0);
}

TEST(Ceac, ReferenceNeverGoesBelowTheUprightReference) {
  TrunkController c;
  c.update(0.0, 0.0);
  for (int i = 0; i < 300; ++i) c.update(10.0, 0.01);  // lean forward: phi_ref rises
  EXPECT_GT(c.phi_ref_deg(), 1.0);
  bool frozen_seen = false;
  for (int i = 0; i < 3000; ++i) {  // lean backward past upright for 30 s
    const auto out = c.update(-5.0, 0.01);
    EXPECT_GE(out.phi_ref_deg, 0.0);
    frozen_seen |= out.reference_frozen;
  }
  EXPECT_TRUE(frozen_seen);
  EXPECT_DOUBLE_EQ(c.phi_ref_deg(), 0.0);  // stopped exactly at phi_ref0
  // Backward lean against the frozen reference flexes the elbow: lambda (eps + zeta).
  EXPECT_NEAR(c.update(-5.0, 0.01).omega_deg_s, 3.0 * (-5.0 + 2.0), 1e-9);
  // It follows phi again as soon as phi rises above phi_ref0.
  c.update(4.0, 0.01);
  const auto out = c.update(4.0, 0.01);
  EXPECT_GT(out.phi_ref_deg, 0.0);
  EXPECT_FALSE(out.reference_frozen);
}

TEST(Ceac, ReferenceIsAFirstOrderLowPassExactForHeldInput) {
  Parameters p{0.0, 0.1, 3.0};
  TrunkController c(p);
  c.update(0.0, 0.0);
  c.update(10.0, 0.0);     // the step arrives; held from here on
  const double dt = 0.37;  // variable, coarse dt: exactness does not depend on it
  c.update(10.0, dt);
  EXPECT_NEAR(c.phi_ref_deg(), 10.0 * (1 - std::exp(-dt / p.tau_s())), 1e-12);
  c.update(10.0, 1.0);
  EXPECT_NEAR(c.phi_ref_deg(), 10.0 * (1 - std::exp(-(dt + 1.0) / p.tau_s())), 1e-12);
}

TEST(Ccc, FixedReferenceAtTheCalibratedPosture) {
  TrunkController c(Parameters{}, Mode::kCcc);
  c.update(3.0, 0.0);
  for (int i = 0; i < 1000; ++i) {
    const auto out = c.update(13.0, 0.01);
    EXPECT_DOUBLE_EQ(out.phi_ref_deg, 3.0);
    EXPECT_DOUBLE_EQ(out.omega_deg_s, 3.0 * (10.0 - 2.0));  // never decays, unlike CEAC
  }
  // Stopping needs a return to the reference (within the deadzone).
  EXPECT_DOUBLE_EQ(c.update(4.5, 0.01).omega_deg_s, 0.0);
  // Going back needs bending behind it.
  EXPECT_LT(c.update(0.0, 0.01).omega_deg_s, 0.0);
}

TEST(Ceac, ForwardLeanHeldDecaysToZeroUnlikeCcc) {
  TrunkController ceac;
  ceac.update(0.0, 0.0);
  for (int i = 0; i < 2000; ++i) ceac.update(10.0, 0.01);
  EXPECT_DOUBLE_EQ(ceac.update(10.0, 0.01).omega_deg_s, 0.0);  // the reference caught up
}

TEST(Reseed, ResumingAfterADropoutDoesNotMoveTheElbow) {
  TrunkController c;
  c.update(0.0, 0.0);
  for (int i = 0; i < 50; ++i) c.update(2.0, 0.01);
  // Dropout: the user leaned far forward meanwhile.
  c.reseed(25.0);
  const auto out = c.update(25.0, 0.01);
  EXPECT_DOUBLE_EQ(out.omega_deg_s, 0.0);
  EXPECT_NEAR(out.phi_ref_deg, 25.0, 1e-9);
  EXPECT_DOUBLE_EQ(c.phi_ref0_deg(), 0.0);  // the upright reference is kept
  // Further forward lean moves the elbow again as usual.
  EXPECT_GT(c.update(35.0, 0.01).omega_deg_s, 0.0);
}

TEST(Reseed, BelowTheUprightReferenceHoldsThereWithoutMotion) {
  TrunkController c;
  c.update(0.0, 0.0);
  c.reseed(-6.0);
  for (int i = 0; i < 100; ++i) {
    const auto out = c.update(-6.0, 0.01);
    EXPECT_DOUBLE_EQ(out.omega_deg_s, 0.0);
    EXPECT_DOUBLE_EQ(out.phi_ref_deg, -6.0);  // never moves further down
  }
}

TEST(Reseed, CccStaysDisarmedUntilBackInsideTheDeadzone) {
  TrunkController c(Parameters{}, Mode::kCcc);
  c.update(0.0, 0.0);
  c.reseed(15.0);
  EXPECT_DOUBLE_EQ(c.update(15.0, 0.01).omega_deg_s, 0.0);  // no jump on resume
  EXPECT_DOUBLE_EQ(c.update(1.0, 0.01).omega_deg_s, 0.0);   // back at upright: re-armed
  EXPECT_GT(c.update(15.0, 0.01).omega_deg_s, 0.0);
}

TEST(Modes, LockedNeverMovesAndModeSwitchDoesNotJump) {
  TrunkController c(Parameters{}, Mode::kLocked);
  c.update(0.0, 0.0);
  EXPECT_DOUBLE_EQ(c.update(30.0, 0.01).omega_deg_s, 0.0);
  c.set_mode(Mode::kCeac);
  EXPECT_DOUBLE_EQ(c.update(30.0, 0.01).omega_deg_s, 0.0);
  EXPECT_EQ(ceac::control::parse_mode("ccc"), Mode::kCcc);
  EXPECT_FALSE(ceac::control::parse_mode("CEAC "));
}

TEST(Guards, NonFiniteInputGivesNoMotionAndKeepsState) {
  TrunkController c;
  c.update(0.0, 0.0);
  for (int i = 0; i < 10; ++i) c.update(5.0, 0.01);
  const double ref = c.phi_ref_deg();
  EXPECT_DOUBLE_EQ(c.update(NAN, 0.01).omega_deg_s, 0.0);
  EXPECT_DOUBLE_EQ(c.update(5.0, NAN).omega_deg_s, 0.0);
  EXPECT_DOUBLE_EQ(c.update(5.0, -1.0).omega_deg_s, 0.0);
  EXPECT_DOUBLE_EQ(c.phi_ref_deg(), ref);
}

TEST(Reset, NextSampleRecalibrates) {
  TrunkController c;
  c.update(0.0, 0.0);
  c.reset();
  EXPECT_FALSE(c.calibrated());
  c.update(12.0, 0.01);
  EXPECT_DOUBLE_EQ(c.phi_ref0_deg(), 12.0);
}
