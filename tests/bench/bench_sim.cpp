// The offline simulated participant: a whole drawing block (24 trials) + three reaching rounds,
// and its real-time factor (simulated seconds per CPU second). Baselines in the same run: one
// natural-arm MEDIUM drawing trial, and the prosthesis block on the code before issue 20's speed
// work (ParticipantConfig::reference_code: the same bits, tests/sim/test_sim_golden.cpp).
#include <benchmark/benchmark.h>

#include "sim/offline.hpp"

using namespace ceac::sim;

namespace {
double run_block(ArmCondition arm, bool reference_code = false) {
  double simulated = 0;
  const SpeedTable speeds;
  int n = 0;
  for (double side : {0.40, 0.28})
    for (Speed s : {Speed::kSlow, Speed::kMedium, Speed::kFast})
      for (int rep = 0; rep < 4; ++rep) {
        ParticipantConfig c;
        c.arm = arm;
        c.seed = 1000 + n++;
        c.reference_code = reference_code;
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
    c.reference_code = reference_code;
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

static void BM_BlockProsthesisReferenceCode(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) simulated += run_block(ArmCondition::kProsthesis, true);
  state.counters["simulated_s"] = simulated / state.iterations();
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BlockProsthesisReferenceCode)->Unit(benchmark::kMillisecond)->Iterations(3);

static void BM_BlockNatural(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) simulated += run_block(ArmCondition::kNatural);
  state.counters["simulated_s"] = simulated / state.iterations();
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BlockNatural)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
