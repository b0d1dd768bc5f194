// The simulated participant: the paper's demonstrations as assertions (issue 4).
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/metrics.hpp"
#include "analysis/trial.hpp"
#include "elbow/sim_elbow.hpp"
#include "kinematics/trunk_angle.hpp"
#include "sim/offline.hpp"
#include "support.hpp"
#include "tasks/geometry.hpp"
#include "util/clock.hpp"

using namespace ceac;
using namespace ceac::sim;

namespace {
ParticipantConfig prosthesis(control::Mode law) {
  ParticipantConfig c;
  c.arm = ArmCondition::kProsthesis;
  c.law = law;
  return c;
}

// The control loop alone (controller + simulated E-TWO on simulated time) for a trunk signal.
double elbow_change_deg(const std::function<double(double)>& phi_deg, double duration_s,
                        control::Parameters params) {
  int64_t now = 0;
  hw::EtwoModelParams m;
  m.position_noise_deg = 0.0;
  m.initial_flexion_deg = 100.0;
  hw::SimElbow elbow(m, [&now] { return now; });
  // The model cannot fail these; a failure would show as no extension below.
  (void)elbow.configure();
  (void)elbow.activate();
  control::TrunkController c(params);
  const double dt = 1.0 / 90.0;
  for (double t = 0; t <= duration_s; t += dt) {
    now = util::s_to_ns(t);
    (void)elbow.write(c.update(phi_deg(t), dt).omega_deg_s);
  }
  return 100.0 - elbow.true_flexion_deg();  // extension
}
}  // namespace

TEST(Anthropometry, ScalesWithStatureAndRefusesOutliers) {
  const Segments a = segments_for_stature(1.70), b = segments_for_stature(1.96);
  EXPECT_NEAR(a.upper_arm_m, 0.186 * 1.70, 1e-12);
  EXPECT_NEAR(b.forearm_m / a.forearm_m, 1.96 / 1.70, 1e-12);
  EXPECT_THROW(segments_for_stature(3.0), std::invalid_argument);
}

TEST(Body, StartPostureTouchesTheTableForBothArms) {
  for (ArmCondition arm : {ArmCondition::kNatural, ArmCondition::kProsthesis}) {
    ParticipantConfig c;
    c.arm = arm;
    SimulatedParticipant p(c);
    p.start_trial(line_trial(0.2, 0.05));
    const StepOutput o = p.step(0.005, {p.prosthesis_start_flexion_deg(), 0, true});
    EXPECT_LT(o.pen_true_m.norm(), 0.003) << to_string(arm);
  }
  ParticipantConfig c;
  EXPECT_DOUBLE_EQ(
      SimulatedParticipant(prosthesis(control::Mode::kCeac)).prosthesis_start_flexion_deg(),
      c.geometry.natural_elbow_block_deg - 35.0);
}

TEST(Participant, TrackerOrientationGivesTheTrunkFlexion) {
  SimulatedParticipant p(prosthesis(control::Mode::kCeac));
  p.start_trial(line_trial(0.2, 0.1));
  JointVector q = p.start_posture();
  kinematics::TrunkAngleEstimator est;
  est.calibrate(tracker_orientation(p.body(), q));
  const double start_deg = q[kTrunkFlexion] * 180.0 / M_PI;
  for (double flexion_deg : {-10.0, 0.0, 5.0, 15.0, 30.0, 45.0}) {
    for (double rotation_deg : {0.0, 5.0, -10.0}) {
      q[kTrunkFlexion] = rad(start_deg + flexion_deg);
      q[kTrunkRotation] = rad(rotation_deg);
      const double got = *est.flexion_deg(tracker_orientation(p.body(), q));
      // Exact without axial rotation; rotation of the flexed trunk (flexed from vertical, not from
      // the calibration) couples in at second order.
      const double tol =
          rotation_deg == 0.0 ? 1e-9 : 0.01 + 0.03 * std::fabs(start_deg + flexion_deg);
      EXPECT_NEAR(got, flexion_deg, tol) << flexion_deg << " " << rotation_deg;
    }
  }
}

TEST(Loop, ElbowChangeIsLambdaTauTimesTrunkExcursion) {
  control::Parameters p;  // paper: zeta 2, f_c 0.1, lambda 3
  p.deadzone_deg = 0.0;
  const double dphi = 8.0;
  const double dtheta =
      elbow_change_deg([&](double t) { return std::min(t / 0.5, 1.0) * dphi; }, 20.0, p);
  EXPECT_NEAR(dtheta, p.gain_per_s * p.tau_s() * dphi, 0.03 * p.gain_per_s * p.tau_s() * dphi);
  // With the deadzone only the part outside it counts: for a fast step
  // dtheta = lambda tau (dphi - zeta - zeta ln(dphi / zeta)).
  control::Parameters q;
  const double expected = q.gain_per_s * q.tau_s() * (dphi - 2.0 - 2.0 * std::log(dphi / 2.0));
  const double got =
      elbow_change_deg([&](double t) { return std::min(t / 0.05, 1.0) * dphi; }, 20.0, q);
  EXPECT_NEAR(got, expected, 0.06 * expected);
}

TEST(Loop, NoElbowMotionBelowTheNoEffectTrunkSpeed) {
  control::Parameters p;
  const double no_effect = 2.0 * M_PI * p.cutoff_hz * p.deadzone_deg;  // ~1.26 deg/s
  const double slow = elbow_change_deg([&](double t) { return 0.8 * no_effect * t; }, 12.0, p);
  EXPECT_NEAR(slow, 0.0, 1e-9);  // 12 deg of trunk excursion, no elbow motion
  const double fast = elbow_change_deg([&](double t) { return 2.0 * no_effect * t; }, 6.0, p);
  EXPECT_GT(fast, 3.0);
}

TEST(LineDemo, CccNeedsBackwardBendingCeacStaysForwardAndReachesFurther) {
  ParticipantConfig c;
  const LineMetrics natural = line_demo(c, *parse_arm("natural"));
  const LineMetrics ccc = line_demo(c, *parse_arm("ccc"));
  const LineMetrics ceac = line_demo(c, *parse_arm("ceac"));
  const double zeta = c.law_params.deadzone_deg;
  ASSERT_TRUE(natural.line.completed && ccc.line.completed && ceac.line.completed);
  // CCC: the return needs the trunk bent backwards beyond the deadzone.
  EXPECT_LT(ccc.trunk_min_rel_start_deg, -zeta);
  // CEAC: never bent back beyond the deadzone; the trunk stays forward at B.
  EXPECT_GT(ceac.trunk_min_rel_start_deg, -zeta);
  EXPECT_GT(ceac.trunk_at_b_rel_start_deg, 2 * zeta);
  EXPECT_GT(ceac.trunk_at_b_rel_start_deg, ccc.trunk_at_b_rel_start_deg + 2 * zeta);
  EXPECT_LT(ceac.overshoot_at_b_m, 0.005);
  // The extended target B' is reached with CEAC and the natural arm, not with CCC.
  EXPECT_TRUE(ceac.reached_b_prime);
  EXPECT_TRUE(natural.reached_b_prime);
  EXPECT_FALSE(ccc.reached_b_prime);
  EXPECT_LT(ccc.reach_m, ceac.reach_m);
}

TEST(LineDemo, FiveSpeedsFixedGainsElbowInactiveOnlyAtTheSlowest) {
  const double speeds[] = {0.015, 0.03, 0.075, 0.15, 0.30};
  for (double v : speeds) {
    SimulatedParticipant p(prosthesis(control::Mode::kCeac));
    const TrialResult r = run_trial(p, line_trial(0.20, v));
    ASSERT_TRUE(r.completed) << v;
    if (v < 0.02)
      EXPECT_LT(r.elbow_active_fraction, 0.05) << v;
    else
      EXPECT_GT(r.elbow_active_fraction, 0.2) << v;
  }
}

TEST(Tasks, DrawingBothSizesThreeSpeedsBothArms) {
  SpeedTable speeds;
  for (double side : {0.30, 0.21}) {
    double natural_s[3], prosthesis_s[3];
    for (int k = 0; k < 3; ++k) {
      for (bool pros : {false, true}) {
        ParticipantConfig c = pros ? prosthesis(control::Mode::kCeac) : ParticipantConfig{};
        SimulatedParticipant p(c);
        TrialSpec spec;
        spec.path = square_path(side);
        spec.speed_m_s = speeds.of(static_cast<Speed>(k));
        const TrialResult r = run_trial(p, spec);
        ASSERT_TRUE(r.completed) << side << " " << k << " " << pros;
        EXPECT_LT(r.precision_mm, 5.0);
        EXPECT_GT(r.pen_down_fraction, 0.75) << side << " " << k << " " << pros;
        (pros ? prosthesis_s : natural_s)[k] = r.completion_time_s;
      }
    }
    EXPECT_GT(natural_s[0], natural_s[1]);
    EXPECT_GT(natural_s[1], natural_s[2]);
    EXPECT_GT(prosthesis_s[2], natural_s[2]) << side;  // FAST
    EXPECT_GE(prosthesis_s[1], natural_s[1]) << side;  // MEDIUM
  }
}

TEST(Tasks, NineTargetReachingCompletesWithBothArms) {
  SimulatedParticipant natural(ParticipantConfig{});
  SimulatedParticipant pros(prosthesis(control::Mode::kCeac));
  const TrialResult a = run_trial(natural, reaching_trial());
  const TrialResult b = run_trial(pros, reaching_trial());
  ASSERT_TRUE(a.completed);
  ASSERT_TRUE(b.completed);
  EXPECT_EQ(a.targets_acquired, 9);
  EXPECT_GT(a.completion_time_s, 9 * 2.0);  // nine 2 s holds
  EXPECT_LT(a.completion_time_s, 60.0);
  EXPECT_GT(b.completion_time_s, a.completion_time_s);
}

TEST(Offline, SameSeedSameResultOtherSeedOtherResult) {
  auto run = [](uint64_t seed) {
    ParticipantConfig c = prosthesis(control::Mode::kCeac);
    c.seed = seed;
    SimulatedParticipant p(c);
    return run_trial(p, line_trial(0.2, 0.08));
  };
  const TrialResult a = run(7), b = run(7), c = run(8);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    ASSERT_EQ(a.rows[i].pen_m, b.rows[i].pen_m);
    ASSERT_EQ(a.rows[i].elbow_deg, b.rows[i].elbow_deg);
  }
  EXPECT_NE(a.rows[100].pen_m, c.rows[100].pen_m);
}

// The paper's drawing result on the experimental paths: the CEAC prosthesis completes every
// trial, slower than the natural arm at MEDIUM and FAST, on the large path at MEDIUM within the
// paper's spread (26.6 +- 4.7 s), with a precision of a few mm.
TEST(Tasks, ExperimentalPathsPaperOrdering) {
  auto load = [](const std::string& name) {
    return tasks::load_path(test::source("experiment/paths/" + name + ".csv")).points;
  };
  const SpeedTable speeds;
  for (const std::string name : {"experimental_large", "experimental_small"}) {
    for (Speed speed : {Speed::kMedium, Speed::kFast}) {
      SCOPED_TRACE(name + " " + to_string(speed));
      TrialSpec spec;
      spec.path = load(name);
      spec.speed_m_s = speeds.of(speed);
      SimulatedParticipant natural(ParticipantConfig{});
      SimulatedParticipant pros(prosthesis(control::Mode::kCeac));
      const TrialResult a = run_trial(natural, spec), b = run_trial(pros, spec);
      ASSERT_TRUE(a.completed);
      ASSERT_TRUE(b.completed);
      EXPECT_GT(b.completion_time_s, a.completion_time_s);
      EXPECT_LT(b.completion_time_s, 2.5 * a.completion_time_s);
      EXPECT_LT(b.precision_mm, 6.0);
      if (name == "experimental_large" && speed == Speed::kMedium) {
        EXPECT_GT(b.completion_time_s, 26.6 - 2 * 4.7);
        EXPECT_LT(b.completion_time_s, 26.6 + 2 * 4.7);
      }
    }
  }
}

// The prosthesis arm's motor plan (UserParams::prosthesis_plan_weights): unset, the user plans
// with its natural weights (bit for bit the same trial as setting them to the natural values);
// a costlier plan elbow asks less of the prosthesis (its range shrinks), a cheaper one more; the
// natural arm ignores the parameter. (The range, not the total movement: on one trial the total
// is dominated by the release-catch corrections and not monotonic in the weight.)
TEST(Participant, ProsthesisPlanWeightsSetHowMuchTheProstheticElbowIsAskedToMove) {
  TrialSpec spec;
  spec.path = tasks::load_path(test::source("experiment/paths/experimental_large.csv")).points;
  spec.speed_m_s = SpeedTable{}.fast_m_s;
  auto run = [&](ArmCondition arm, double plan_elbow_weight) {
    ParticipantConfig c = prosthesis(control::Mode::kCeac);
    c.arm = arm;
    c.user.prosthesis_plan_weights[kElbow] = plan_elbow_weight;
    SimulatedParticipant p(c);
    return run_trial(p, spec);
  };
  auto rom_deg = [](const TrialResult& r) {
    double lo = 1e9, hi = -1e9;
    for (const TrialRow& row : r.rows)
      lo = std::min(lo, row.elbow_deg), hi = std::max(hi, row.elbow_deg);
    return hi - lo;
  };
  const double natural_weight = UserParams{}.weights[kElbow];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TrialResult unset = run(ArmCondition::kProsthesis, nan);
  const TrialResult same = run(ArmCondition::kProsthesis, natural_weight);
  ASSERT_EQ(unset.rows.size(), same.rows.size());
  for (size_t i = 0; i < unset.rows.size(); ++i)
    ASSERT_EQ(unset.rows[i].elbow_deg, same.rows[i].elbow_deg);
  const TrialResult costly = run(ArmCondition::kProsthesis, 10 * natural_weight);
  const TrialResult cheap = run(ArmCondition::kProsthesis, natural_weight / 3);
  ASSERT_TRUE(unset.completed && costly.completed && cheap.completed);
  EXPECT_LT(rom_deg(costly), 0.7 * rom_deg(unset)) << rom_deg(costly) << " vs " << rom_deg(unset);
  EXPECT_GT(rom_deg(cheap), rom_deg(unset)) << rom_deg(cheap) << " vs " << rom_deg(unset);
  // The natural arm plans nothing for a prosthesis: the same trial bit for bit.
  const TrialResult natural = run(ArmCondition::kNatural, nan);
  const TrialResult natural_set = run(ArmCondition::kNatural, 10 * natural_weight);
  ASSERT_EQ(natural.rows.size(), natural_set.rows.size());
  for (size_t i = 0; i < natural.rows.size(); ++i)
    ASSERT_EQ(natural.rows[i].elbow_deg, natural_set.rows[i].elbow_deg);
}

// A simulated trial is analysed like a recorded one: written in the trial format, read back by the
// analysis, it gives the completion time the simulation reported (the task server's detector;
// the paper's definition, on the zero-lag filtered trajectory in the analysis).
TEST(Offline, TheAnalysisTimesASimulatedTrialAsTheTaskServerDid) {
  test::TempDir dir;
  std::vector<double> differences_s;
  for (const std::string name : {"experimental_small", "experimental_large"}) {
    const analysis::Path path =
        analysis::load_path(test::source("experiment/paths/" + name + ".csv"));
    TrialSpec spec;
    for (size_t i = 0; i < path.size(); ++i) spec.path.emplace_back(path.x_m[i], path.y_m[i]);
    for (Speed speed : {Speed::kMedium, Speed::kFast}) {
      for (bool pros : {false, true}) {
        SCOPED_TRACE(name + " " + to_string(speed) + (pros ? " prosthesis" : " natural"));
        spec.speed_m_s = SpeedTable{}.of(speed);
        SimulatedParticipant p(pros ? prosthesis(control::Mode::kCeac) : ParticipantConfig{});
        const TrialResult r = run_trial(p, spec);
        ASSERT_TRUE(r.completed);
        write_trial_csv(dir.file("trial.csv"), r);
        const analysis::Metrics m =
            analysis::analyze_drawing(analysis::load_trial(dir.file("trial.csv"), 10), path);
        ASSERT_FALSE(std::isnan(m.completion_time_s));
        differences_s.push_back(std::fabs(m.completion_time_s - r.completion_time_s));
        // The precision is the analysis' own, on the same rows (only the file's rounding differs).
        EXPECT_NEAR(m.precision_mm, r.precision_mm, 0.01);
      }
    }
  }
  // The server reads raw motion-capture frames, the analysis the filtered trajectory: a pen that
  // creeps at the edge of the 3 mm stillness window restarts one detector's 0.5 s window and not
  // the other's. Seeds 1-6 of these 8 trials (60 Hz rows): median |difference| 0.07-0.15 s, the
  // worst 0.57 / 0.73 / 1.37 / 0.35 / 0.40 / 0.45 s. A systematic offset (an end read at the other
  // side of the window) would move the median to ~0.5 s; a detector that misses the return, the
  // worst one by seconds.
  ASSERT_EQ(differences_s.size(), 8u);
  std::sort(differences_s.begin(), differences_s.end());
  const double median_s = 0.5 * (differences_s[3] + differences_s[4]);
  EXPECT_LT(median_s, 0.25);
  EXPECT_LT(differences_s.back(), 1.5);
}

// The natural arm's correction weights (UserParams::correction_weights): unset, the command is
// the single solution of before (bit for bit the same trial as setting them to the natural
// weights, which splits the solve in two); a cheaper elbow for the corrections than for the
// transport makes the elbow do the small back-and-forth corrections: its total movement rises
// while its range stays about the transport's. The prosthesis arm ignores the parameter.
TEST(Participant, CorrectionWeightsMoveTheCorrectionsToTheElbowWithinItsRange) {
  TrialSpec spec;
  spec.path = tasks::load_path(test::source("experiment/paths/experimental_large.csv")).points;
  spec.speed_m_s = SpeedTable{}.fast_m_s;
  const double transport_elbow_weight = 3.0;  // the fitted population's order (3.45)
  auto run = [&](ArmCondition arm, double correction_elbow_weight) {
    ParticipantConfig c = prosthesis(control::Mode::kCeac);
    c.arm = arm;
    c.user.weights[kElbow] = transport_elbow_weight;
    c.user.correction_weights[kElbow] = correction_elbow_weight;
    SimulatedParticipant p(c);
    return run_trial(p, spec);
  };
  // The elbow's range and total movement as the study computes them (the analysis, filtered).
  test::TempDir dir;
  const analysis::Path path =
      analysis::load_path(test::source("experiment/paths/experimental_large.csv"));
  auto elbow = [&](const TrialResult& r) {
    write_trial_csv(dir.file("trial.csv"), r);
    const analysis::Metrics m =
        analysis::analyze_drawing(analysis::load_trial(dir.file("trial.csv"), 10), path);
    return std::pair{m.rom_deg.elbow, m.total_movement_deg.elbow};
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TrialResult unset = run(ArmCondition::kNatural, nan);
  const TrialResult same = run(ArmCondition::kNatural, transport_elbow_weight);
  const TrialResult cheap = run(ArmCondition::kNatural, transport_elbow_weight / 100);
  ASSERT_TRUE(unset.completed && same.completed && cheap.completed);
  ASSERT_EQ(unset.rows.size(), same.rows.size());
  for (size_t i = 0; i < unset.rows.size(); ++i)
    ASSERT_NEAR(unset.rows[i].elbow_deg, same.rows[i].elbow_deg, 1e-6) << i;
  const auto [rom_unset, total_unset] = elbow(unset);
  const auto [rom_cheap, total_cheap] = elbow(cheap);
  // Measured: ROM 49.7 -> 50.6 deg, total 78.8 -> 86.4 deg (the corrections are a few mm/s
  // against the transport's 17 cm/s, so the effect is modest; x1/10: total 82.3 deg).
  EXPECT_GT(total_cheap, 1.06 * total_unset) << total_cheap << " vs " << total_unset;
  EXPECT_GT(total_cheap - total_unset, 3 * std::fabs(rom_cheap - rom_unset))
      << "ROM " << rom_unset << " -> " << rom_cheap;
  // The prosthetic elbow takes no corrections: the prosthesis trial bit for bit.
  const TrialResult pros = run(ArmCondition::kProsthesis, nan);
  const TrialResult pros_set = run(ArmCondition::kProsthesis, transport_elbow_weight / 100);
  ASSERT_EQ(pros.rows.size(), pros_set.rows.size());
  for (size_t i = 0; i < pros.rows.size(); ++i)
    ASSERT_EQ(pros.rows[i].elbow_deg, pros_set.rows[i].elbow_deg);
}

// The natural elbow's self-motion (UserParams::elbow_self_motion_deg): 0 draws nothing (the
// trial bit for bit as before); set, the elbow moves back and forth in the arm's null space: its
// total movement rises much more than its range, and the pen (precision) barely changes.
TEST(Participant, ElbowSelfMotionAddsTravelInTheNullSpace) {
  TrialSpec spec;
  spec.path = tasks::load_path(test::source("experiment/paths/experimental_large.csv")).points;
  spec.speed_m_s = SpeedTable{}.fast_m_s;
  auto run = [&](ArmCondition arm, double sd_deg) {
    ParticipantConfig c = prosthesis(control::Mode::kCeac);
    c.arm = arm;
    c.user.weights[kElbow] = 3.0;
    c.user.elbow_self_motion_deg = sd_deg;
    SimulatedParticipant p(c);
    return run_trial(p, spec);
  };
  test::TempDir dir;
  const analysis::Path path =
      analysis::load_path(test::source("experiment/paths/experimental_large.csv"));
  auto metrics = [&](const TrialResult& r) {
    write_trial_csv(dir.file("trial.csv"), r);
    return analysis::analyze_drawing(analysis::load_trial(dir.file("trial.csv"), 10), path);
  };
  // Measured (corr 0.15 s, seed 1): sd 0 / 1 / 2 / 4 deg: ROM 49.5 / 51.4 / 52.9 / 56.3 deg,
  // total 77.2 / 88.4 / 109.3 / 167.6 deg. Precision moves with the trial's other draws, not with
  // the self-motion: seeds 1-4 at sd 0 / 2 deg give 1.06 / 1.23, 1.40 / 1.14, 1.32 / 1.35,
  // 1.61 / 1.10 mm (means 1.35 / 1.21), so it is compared as a mean over the four seeds.
  const TrialResult none = run(ArmCondition::kNatural, 0.0);
  const TrialResult some = run(ArmCondition::kNatural, 2.0);
  ASSERT_TRUE(none.completed && some.completed);
  const analysis::Metrics m0 = metrics(none), m2 = metrics(some);
  EXPECT_GT(m2.total_movement_deg.elbow, 1.2 * m0.total_movement_deg.elbow);
  EXPECT_LT(std::fabs(m2.rom_deg.elbow - m0.rom_deg.elbow),
            0.25 * (m2.total_movement_deg.elbow - m0.total_movement_deg.elbow));
  double precision_sum_mm[2] = {0.0, 0.0};
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    for (int k = 0; k < 2; ++k) {
      ParticipantConfig c = prosthesis(control::Mode::kCeac);
      c.arm = ArmCondition::kNatural;
      c.seed = seed;
      c.user.weights[kElbow] = 3.0;
      c.user.elbow_self_motion_deg = k == 0 ? 0.0 : 2.0;
      SimulatedParticipant p(c);
      const TrialResult r = run_trial(p, spec);
      ASSERT_TRUE(r.completed) << seed;
      precision_sum_mm[k] += metrics(r).precision_mm;
    }
  }
  EXPECT_NEAR(precision_sum_mm[1] / 4, precision_sum_mm[0] / 4, 0.3);
  // 0 is the model before: no draws, the default trial bit for bit.
  ParticipantConfig c;
  c.user.weights[kElbow] = 3.0;
  SimulatedParticipant p(c);
  const TrialResult before = run_trial(p, spec);
  ASSERT_EQ(before.rows.size(), none.rows.size());
  for (size_t k = 0; k < none.rows.size(); ++k)
    ASSERT_EQ(before.rows[k].pen_m, none.rows[k].pen_m) << k;
  // The prosthesis arm ignores it (its elbow is the E-TWO's).
  const TrialResult pros = run(ArmCondition::kProsthesis, 0.0);
  const TrialResult pros_set = run(ArmCondition::kProsthesis, 2.0);
  ASSERT_EQ(pros.rows.size(), pros_set.rows.size());
  for (size_t k = 0; k < pros.rows.size(); ++k)
    ASSERT_EQ(pros.rows[k].elbow_deg, pros_set.rows[k].elbow_deg);
}

// The release's amplitude rule (UserParams::release_min_excursion_deg): a movement whose motor
// plan moves the elbow less than the threshold is drawn without a release (compensation), however
// fast; a longer one is released as before. The look-ahead leaves no trace: a threshold below
// every movement's excursion gives the trial of no rule bit for bit; the natural arm ignores it.
TEST(Participant, ReleaseMinExcursionLeavesShortElbowMovementsToCompensation) {
  auto run = [](ArmCondition arm, double length_m, double min_excursion_deg) {
    ParticipantConfig c = prosthesis(control::Mode::kCeac);
    c.arm = arm;
    c.user.release_min_excursion_deg = min_excursion_deg;
    SimulatedParticipant p(c);
    return run_trial(p, line_trial(length_m, 0.075, 0.5));
  };
  auto released_rows = [](const TrialResult& r) {
    return std::count_if(r.rows.begin(), r.rows.end(),
                         [](const TrialRow& row) { return row.request_deg_s != 0.0; });
  };
  auto rom_deg = [](const TrialResult& r) {
    double lo = 1e9, hi = -1e9;
    for (const TrialRow& row : r.rows)
      lo = std::min(lo, row.elbow_deg), hi = std::max(hi, row.elbow_deg);
    return hi - lo;
  };
  // Measured (default user, CEAC, 7.5 cm/s): the plan's elbow extends 7.9 deg on the 5 cm line,
  // 25.3 deg on the 20 cm line. No rule: the short line is released (ROM 17.2 deg, 180 rows).
  const TrialResult short_free = run(ArmCondition::kProsthesis, 0.05, 0.0);
  const TrialResult short_gated = run(ArmCondition::kProsthesis, 0.05, 10.0);
  const TrialResult long_free = run(ArmCondition::kProsthesis, 0.20, 0.0);
  const TrialResult long_gated = run(ArmCondition::kProsthesis, 0.20, 10.0);
  ASSERT_TRUE(short_free.completed && short_gated.completed && long_free.completed &&
              long_gated.completed);
  EXPECT_GT(released_rows(short_free), 50);
  EXPECT_GT(rom_deg(short_free), 8.0);
  // Threshold 10 deg: the 5 cm line is compensated (the elbow barely moves: the mocap noise and
  // the E-TWO's own noise), the 20 cm line still released.
  EXPECT_EQ(released_rows(short_gated), 0);
  EXPECT_LT(rom_deg(short_gated), 4.0);
  EXPECT_GT(released_rows(long_gated), 100);
  EXPECT_GT(rom_deg(long_gated), 25.0);
  // Below every excursion: the same decisions, the same trial (the look-ahead changes no state).
  for (const double length_m : {0.05, 0.20}) {
    const TrialResult none = length_m < 0.1 ? short_free : long_free;
    const TrialResult tiny = run(ArmCondition::kProsthesis, length_m, 1e-3);
    ASSERT_EQ(none.rows.size(), tiny.rows.size());
    for (size_t i = 0; i < none.rows.size(); ++i)
      ASSERT_EQ(none.rows[i].elbow_deg, tiny.rows[i].elbow_deg) << i;
  }
  const TrialResult natural = run(ArmCondition::kNatural, 0.20, 0.0);
  const TrialResult natural_set = run(ArmCondition::kNatural, 0.20, 10.0);
  ASSERT_EQ(natural.rows.size(), natural_set.rows.size());
  for (size_t i = 0; i < natural.rows.size(); ++i)
    ASSERT_EQ(natural.rows[i].pen_m, natural_set.rows[i].pen_m) << i;
}
