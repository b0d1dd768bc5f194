// The speed work on the simulation (issue 20) must not change a single result: seeded trials of
// every kind (natural / CEAC / CCC drawing, CEAC reaching) are fingerprinted bit for bit (every
// field of every row, hashed) and their summary metrics compared exactly against the values the
// code produced before the optimisation (main 1c7612e).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>

#include "sim/offline.hpp"

using namespace ceac::sim;

namespace {
struct Fingerprint {
  uint64_t hash = 1469598103934665603ull;  // FNV-1a over the bytes of every double
  void add(double v) {
    unsigned char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    for (unsigned char c : b) hash = (hash ^ c) * 1099511628211ull;
  }
};

uint64_t fingerprint(const TrialResult& r) {
  Fingerprint f;
  for (const TrialRow& row : r.rows) {
    f.add(row.t_s);
    for (int i = 0; i < 3; ++i) f.add(row.pen_m[i]);
    f.add(row.trunk_deg);
    f.add(row.shoulder_deg);
    f.add(row.elbow_deg);
    f.add(row.target);
    f.add(row.phi_deg);
    f.add(row.phi_ref_deg);
    f.add(row.omega_deg_s);
    f.add(row.elbow_active);
    for (int i = 0; i < 3; ++i) f.add(row.reference_m[i]);
    f.add(row.request_deg_s);
  }
  f.add(r.completion_time_s);
  f.add(r.precision_mm);
  f.add(r.max_error_mm);
  f.add(r.pen_down_fraction);
  f.add(r.elbow_excursion_deg);
  f.add(r.elbow_active_fraction);
  f.add(r.targets_acquired);
  return f.hash;
}

TrialResult run(const std::string& arm, bool reaching, Speed speed, uint64_t seed) {
  const ArmSetup setup = *parse_arm(arm);
  ParticipantConfig c;
  c.arm = setup.arm;
  c.law = setup.law;
  c.seed = seed;
  SimulatedParticipant p(c);
  if (reaching) return run_trial(p, reaching_trial());
  TrialSpec spec;
  spec.path = square_path(0.28);
  spec.speed_m_s = SpeedTable{}.of(speed);
  return run_trial(p, spec);
}

struct Golden {
  const char* arm;
  bool reaching;
  Speed speed;
  uint64_t seed;
  uint64_t hash;
  double completion_s, precision_mm, max_error_mm;
};

// Produced by this test's CEAC_PRINT_GOLDEN output on the code before the optimisation.
const Golden kGolden[] = {
#include "sim_golden.inc"
};
}  // namespace

TEST(SimGolden, SeededTrialsAreBitIdenticalToTheReference) {
  const bool print = std::getenv("CEAC_PRINT_GOLDEN") != nullptr;
  for (const Golden& g : kGolden) {
    const TrialResult r = run(g.arm, g.reaching, g.speed, g.seed);
    if (print) {
      std::printf("{\"%s\", %s, Speed::k%s, %llu, 0x%016llxull, %a, %a, %a},\n", g.arm,
                  g.reaching ? "true" : "false",
                  g.speed == Speed::kSlow     ? "Slow"
                  : g.speed == Speed::kMedium ? "Medium"
                                              : "Fast",
                  static_cast<unsigned long long>(g.seed),
                  static_cast<unsigned long long>(fingerprint(r)), r.completion_time_s,
                  r.precision_mm, r.max_error_mm);
      continue;
    }
    SCOPED_TRACE(std::string(g.arm) + (g.reaching ? " reaching" : " drawing") + " seed " +
                 std::to_string(g.seed));
    EXPECT_EQ(r.completion_time_s, g.completion_s);
    EXPECT_EQ(r.precision_mm, g.precision_mm);
    EXPECT_EQ(r.max_error_mm, g.max_error_mm);
    EXPECT_EQ(fingerprint(r), g.hash) << "some row differs in some bit";
  }
}

TEST(SimGolden, StagedJacobianIsBitIdenticalToTheFullChainDifferences) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2);
  for (ArmCondition arm : {ArmCondition::kNatural, ArmCondition::kProsthesis}) {
    const Body body(segments_for_stature(1.75), arm);
    for (int k = 0; k < 200; ++k) {
      JointVector q;
      for (int i = 0; i < kJointCount; ++i) q[i] = angle(rng);
      const auto fast = body.jacobian(q), reference = body.jacobian_reference(q);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < kJointCount; ++c) ASSERT_EQ(fast(r, c), reference(r, c)) << k;
    }
  }
}

TEST(SimGolden, ReferenceCodePathGivesTheSameTrial) {
  // The slow path bench_sim measures as its baseline is the same simulation.
  for (const char* arm : {"natural", "ceac"}) {
    const ArmSetup setup = *parse_arm(arm);
    ParticipantConfig c;
    c.arm = setup.arm;
    c.seed = 21;
    TrialSpec spec;
    spec.path = square_path(0.28);
    spec.speed_m_s = SpeedTable{}.fast_m_s;
    SimulatedParticipant fast(c);
    c.reference_code = true;
    SimulatedParticipant reference(c);
    EXPECT_EQ(fingerprint(run_trial(fast, spec)), fingerprint(run_trial(reference, spec))) << arm;
  }
}

TEST(SimGolden, BodyRotationsAreEigensAngleAxisBitForBit) {
  // tracker_orientation() goes through Body::trunk_rotation (rot_x * rot_z written out).
  const Body body(segments_for_stature(1.80), ArmCondition::kNatural);
  for (double a : {0.0, -0.0, 1e-300, 0.3, -0.7, 3.14159, -2.5}) {
    for (double b : {0.0, -0.0, 0.2, -1.1}) {
      JointVector q = JointVector::Zero();
      q[kTrunkFlexion] = a;
      q[kTrunkRotation] = b;
      const Eigen::Matrix3d want =
          Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()).toRotationMatrix() *
          Eigen::AngleAxisd(b, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Matrix3d got = body.trunk_rotation(q);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(got(r, c), want(r, c)) << a << " " << b;
          EXPECT_EQ(std::signbit(got(r, c)), std::signbit(want(r, c))) << a << " " << b;
        }
    }
  }
}
