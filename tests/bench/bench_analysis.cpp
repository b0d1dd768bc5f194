// Analysing a whole session: 24 drawing trials of 20 s and 3 reaching rounds, 60 Hz.
// Baseline in the same run: only the zero-lag filtering of the same session.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "analysis/metrics.hpp"

using namespace ceac::analysis;

namespace {
constexpr double kFs = 60.0;

/// Racetrack-like closed path ~0.4 m x 0.4 m, 1000 points.
Path racetrack() {
  Path p{"racetrack", {}, {}};
  for (int k = 0; k <= 1000; ++k) {
    const double a = 2 * M_PI * k / 1000.0;
    p.x_m.push_back(0.2 * std::sin(a) + 0.03 * std::sin(3 * a));
    p.y_m.push_back(0.2 * (1 - std::cos(a)));
  }
  return p;
}

Trial drawing_trial(const Path& path, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0005);
  Trial t;
  t.source = "bench";
  const int n = static_cast<int>(20 * kFs);
  for (int i = 0; i < n; ++i) {
    const double time = i / kFs;
    const double s = std::clamp((time - 1.0) / 17.0, 0.0, 1.0);  // 1 s still, 17 s drawing
    const double u = (1 - std::cos(M_PI * s)) / 2 * 1000.0;
    const size_t k = std::min<size_t>(999, static_cast<size_t>(u));
    const double f = u - k;
    t.t_s.push_back(time);
    t.x_m.push_back(path.x_m[k] + f * (path.x_m[k + 1] - path.x_m[k]) + noise(rng));
    t.y_m.push_back(path.y_m[k] + f * (path.y_m[k + 1] - path.y_m[k]) + noise(rng));
    t.z_m.push_back(0.0005 + std::fabs(noise(rng)));
    t.trunk_deg.push_back(5 * std::sin(0.5 * time) + noise(rng) * 100);
    t.shoulder_deg.push_back(20 + 10 * std::sin(0.7 * time));
    t.elbow_deg.push_back(90 + 20 * std::sin(0.9 * time));
    t.target.push_back(0);
    t.extra_cells.emplace_back();
  }
  return t;
}

Trial reaching_round(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0005);
  Trial t;
  t.source = "bench";
  const int n = static_cast<int>(38 * kFs);
  for (int i = 0; i < n; ++i) {
    const double time = i / kFs;
    const int target = time < 1 ? 0 : std::min(9, 1 + static_cast<int>((time - 1) / 4));
    const double ph = std::fmod(std::max(0.0, time - 1), 4.0);
    t.t_s.push_back(time);
    t.x_m.push_back(0.1 * target + 0.1 * std::min(ph, 2.0) / 2 + noise(rng));
    t.y_m.push_back(0.05 * std::sin(target + ph) + noise(rng));
    t.z_m.push_back(0.2 + 0.05 * std::cos(target) + noise(rng));
    t.trunk_deg.push_back(10 * std::sin(0.3 * time));
    t.shoulder_deg.push_back(30 + 15 * std::sin(0.8 * time));
    t.elbow_deg.push_back(80 + 25 * std::sin(1.1 * time));
    t.target.push_back(target);
    t.extra_cells.emplace_back();
  }
  return t;
}

struct Session {
  Path path = racetrack();
  std::vector<Trial> drawing, reaching;
  Session() {
    for (unsigned i = 0; i < 24; ++i) drawing.push_back(drawing_trial(path, i));
    for (unsigned i = 0; i < 3; ++i) reaching.push_back(reaching_round(100 + i));
  }
};

const Session& session() {
  static const Session s;
  return s;
}
}  // namespace

static void BM_FilterSession(benchmark::State& state) {
  const auto& s = session();
  for (auto _ : state) {
    for (const auto& t : s.drawing) benchmark::DoNotOptimize(filter_trial(t));
    for (const auto& t : s.reaching) benchmark::DoNotOptimize(filter_trial(t));
  }
}
BENCHMARK(BM_FilterSession)->Unit(benchmark::kMillisecond);

static void BM_AnalyzeSession(benchmark::State& state) {
  const auto& s = session();
  for (auto _ : state) {
    double sum = 0;
    for (const auto& t : s.drawing) sum += analyze_drawing(t, s.path).precision_mm;
    for (const auto& t : s.reaching) sum += analyze_reaching(t).sjvi;
    benchmark::DoNotOptimize(sum);
  }
}
BENCHMARK(BM_AnalyzeSession)->Unit(benchmark::kMillisecond);

static void BM_AnalyzeSessionFromCsv(benchmark::State& state) {
  const auto& s = session();
  const auto dir = std::filesystem::temp_directory_path() / "ceac-bench-analysis";
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  for (size_t i = 0; i < s.drawing.size() + s.reaching.size(); ++i) {
    files.push_back((dir / ("trial" + std::to_string(i) + ".csv")).string());
    write_trial(files.back(),
                i < s.drawing.size() ? s.drawing[i] : s.reaching[i - s.drawing.size()]);
  }
  for (auto _ : state) {
    double sum = 0;
    for (size_t i = 0; i < files.size(); ++i) {
      const auto t = load_trial(files[i], min_samples());
      sum +=
          i < s.drawing.size() ? analyze_drawing(t, s.path).precision_mm : analyze_reaching(t).sjvi;
    }
    benchmark::DoNotOptimize(sum);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_AnalyzeSessionFromCsv)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
