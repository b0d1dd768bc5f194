// One controller step (and the trunk-angle conversion that precedes it), for the loop budget.
#include <benchmark/benchmark.h>

#include <cmath>

#include "control/trunk_controller.hpp"
#include "kinematics/trunk_angle.hpp"

static void BM_CeacStep(benchmark::State& state) {
  ceac::control::TrunkController c;
  c.update(0.0, 0.0);
  double t = 0;
  for (auto _ : state) {
    t += 1.0 / 90.0;
    benchmark::DoNotOptimize(c.update(10.0 * std::sin(t), 1.0 / 90.0));
  }
}
BENCHMARK(BM_CeacStep);

static void BM_CccStep(benchmark::State& state) {
  ceac::control::TrunkController c({}, ceac::control::Mode::kCcc);
  c.update(0.0, 0.0);
  double t = 0;
  for (auto _ : state) {
    t += 1.0 / 90.0;
    benchmark::DoNotOptimize(c.update(10.0 * std::sin(t), 1.0 / 90.0));
  }
}
BENCHMARK(BM_CccStep);

static void BM_TrunkAngleFromQuaternion(benchmark::State& state) {
  ceac::kinematics::TrunkAngleEstimator est;
  est.calibrate(Eigen::Quaterniond::Identity());
  double a = 0;
  for (auto _ : state) {
    a += 1e-4;
    Eigen::Quaterniond q(std::cos(a), -std::sin(a), 0.0, 0.0);
    benchmark::DoNotOptimize(est.flexion_deg(q));
  }
}
BENCHMARK(BM_TrunkAngleFromQuaternion);

BENCHMARK_MAIN();
