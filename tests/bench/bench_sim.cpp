// The offline simulated participant: a whole drawing block (24 trials) + three reaching rounds,
// and its real-time factor (simulated seconds per wall second). Baseline in the same run: one
// natural-arm MEDIUM drawing trial.
#include <benchmark/benchmark.h>

#include "sim/offline.hpp"

using namespace ceac::sim;

namespace {
double run_block(ArmCondition arm) {
  double simulated = 0;
  const SpeedTable speeds;
  int n = 0;
  for (double side : {0.40, 0.28})
    for (Speed s : {Speed::kSlow, Speed::kMedium, Speed::kFast})
      for (int rep = 0; rep < 4; ++rep) {
        ParticipantConfig c;
        c.arm = arm;
        c.seed = 1000 + n++;
        SimulatedParticipant p(c);
        TrialSpec spec;
        spec.path = square_path(side);
        spec.speed_m_s = speeds.of(s);
        simulated += run_trial(p, spec).duration_s;
      }
  for (int round = 0; round < 3; ++round) {
    ParticipantConfig c;
    c.arm = arm;
    c.seed = 2000 + round;
    SimulatedParticipant p(c);
    simulated += run_trial(p, reaching_trial()).duration_s;
  }
  return simulated;
}
}  // namespace

static void BM_DrawingTrialNaturalMedium(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) {
    SimulatedParticipant p(ParticipantConfig{});
    TrialSpec spec;
    spec.path = square_path(0.40);
    spec.speed_m_s = SpeedTable{}.medium_m_s;
    simulated += run_trial(p, spec).duration_s;
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DrawingTrialNaturalMedium)->Unit(benchmark::kMillisecond);

static void BM_BlockProsthesis(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) simulated += run_block(ArmCondition::kProsthesis);
  state.counters["simulated_s"] = simulated / state.iterations();
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BlockProsthesis)->Unit(benchmark::kMillisecond)->Iterations(3);

static void BM_BlockNatural(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) simulated += run_block(ArmCondition::kNatural);
  state.counters["simulated_s"] = simulated / state.iterations();
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BlockNatural)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
