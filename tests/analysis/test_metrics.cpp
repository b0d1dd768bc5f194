// Trial metrics on shapes with known answers (raw, unfiltered trials, so the answers are exact).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/metrics.hpp"

using namespace ceac::analysis;

namespace {
/// Appends one sample.
void add(Trial& t, double time, double x, double y, double z, int target = 0, double sh = 0,
         double el = 0) {
  t.t_s.push_back(time);
  t.x_m.push_back(x);
  t.y_m.push_back(y);
  t.z_m.push_back(z);
  t.trunk_deg.push_back(0);
  t.shoulder_deg.push_back(sh);
  t.elbow_deg.push_back(el);
  t.target.push_back(target);
  t.extra_cells.emplace_back();
}

Path line_path(double x0, double y0, double x1, double y1) { return {"line", {x0, x1}, {y0, y1}}; }
}  // namespace

TEST(Precision, ParallelLineIsItsOffset) {
  Trial t;
  for (int i = 0; i <= 100; ++i) add(t, i * 0.01, 0.002 * i, 0.003, 0.0);
  size_t points = 0;
  EXPECT_NEAR(precision_m(t, line_path(0, 0, 0.2, 0), {}, &points), 0.003, 1e-12);
  EXPECT_EQ(points, 401u);  // 0.2 m every 0.5 mm, both ends included
}

TEST(Precision, PenUpSamplesAreIgnored) {
  Trial t;
  for (int i = 0; i <= 50; ++i) add(t, i * 0.01, 0.002 * i, 0.003, 0.0);
  for (int i = 51; i <= 60; ++i) add(t, i * 0.01, 0.002 * i, 0.05, 0.0025);   // lifted: 2.5 mm
  for (int i = 61; i <= 100; ++i) add(t, i * 0.01, 0.002 * i, 0.003, 0.002);  // 2 mm: down
  EXPECT_NEAR(precision_m(t, line_path(0, 0, 0.2, 0)), 0.003, 1e-12);
}

TEST(Precision, WeightsByArcLengthNotBySamples) {
  // 1 mm off over 0.1 m drawn with 1001 samples, 3 mm off over 0.1 m drawn with 11 samples:
  // per 0.5 mm of curve the two halves weigh the same -> 2 mm (a per-sample mean would be ~1.02).
  Trial t;
  for (int i = 0; i <= 1000; ++i) add(t, i * 0.01, 0.0001 * i, 0.001, 0.0);
  add(t, 10.005, 0.1, 0.02, 0.01);  // pen up between the stretches
  for (int i = 0; i <= 10; ++i) add(t, 10.01 + i * 0.01, 0.1 + 0.01 * i, 0.003, 0.0);
  size_t points = 0;
  EXPECT_NEAR(precision_m(t, line_path(0, 0, 0.2, 0), {}, &points), 0.002, 1e-9);
  EXPECT_EQ(points, 402u);
}

TEST(Precision, CircleOfLargerRadius) {
  Path circle{"circle", {}, {}};
  for (int k = 0; k <= 3600; ++k) {
    circle.x_m.push_back(0.1 * std::cos(2 * M_PI * k / 3600));
    circle.y_m.push_back(0.1 * std::sin(2 * M_PI * k / 3600));
  }
  Trial t;
  for (int k = 0; k <= 500; ++k)
    add(t, k * 0.02, 0.102 * std::cos(2 * M_PI * k / 500), 0.102 * std::sin(2 * M_PI * k / 500), 0);
  EXPECT_NEAR(precision_m(t, circle) * 1000, 2.0, 0.01);
}

TEST(Precision, GridSearchEqualsBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.35);
  Path path{"zigzag", {}, {}};
  for (int k = 0; k < 300; ++k) {
    path.x_m.push_back(0.3 * k / 299.0);
    path.y_m.push_back(0.1 * std::sin(k * 0.3) + (k % 7 == 0 ? 0.02 : 0.0));
  }
  Trial t;
  for (int i = 0; i < 400; ++i) add(t, i, u(rng), u(rng), 0.0);  // one sample per stretch below
  double brute = 0;
  for (int i = 0; i < 400; ++i) {
    Trial one;
    add(one, 0, t.x_m[i], t.y_m[i], 0.0);
    const double d = precision_m(one, path);
    EXPECT_NEAR(d, distance_to_polyline(path, t.x_m[i], t.y_m[i]), 1e-15) << i;
    brute += d;
  }
  EXPECT_GT(brute, 0);
}

TEST(DrawingCompletion, FromCrossingTheStartLineToStillAtTheStart) {
  // Rectangle out and back, 0.5 m at 0.05 m/s from t = 1 to t = 11, still afterwards.
  Path path{"rect", {0, 0.2, 0.2, 0, 0}, {0, 0, 0.05, 0.05, 0}};
  Trial t;
  auto at = [](double s, double& x, double& y) {
    if (s < 0.2)
      x = s, y = 0;
    else if (s < 0.25)
      x = 0.2, y = s - 0.2;
    else if (s < 0.45)
      x = 0.2 - (s - 0.25), y = 0.05;
    else
      x = 0, y = 0.05 - (s - 0.45);
  };
  for (int i = 0; i <= 1300; ++i) {
    const double time = i * 0.01;
    double x = -0.002, y = 0;
    if (time >= 1.0 && time <= 11.0) at(0.05 * (time - 1.0), x, y);
    if (time > 11.0) x = 0, y = 0;
    add(t, time, x, y, 0.0);
  }
  // Start: x > 1 mm at t = 1 + 0.001/0.05 = 1.02 (+ one sample); end: still at t = 11.01.
  EXPECT_NEAR(drawing_completion_time_s(t, path), 10.0, 0.03);
  Trial never;
  for (int i = 0; i < 50; ++i) add(never, i * 0.01, -0.01, 0, 0);
  EXPECT_TRUE(std::isnan(drawing_completion_time_s(never, path)));
  // Held still 1 cm above the start for a second, then put down at t = 12: the end is the
  // put-down, not the moment the pen stopped in the air.
  Trial hover = t;
  for (size_t i = 0; i < hover.size(); ++i)
    if (hover.t_s[i] > 11.0 && hover.t_s[i] < 12.0) hover.z_m[i] = 0.01;
  EXPECT_NEAR(drawing_completion_time_s(hover, path), 11.0 - 0.02, 0.03);
  // A 0.3 s stop at the start followed by a 1 s wobble on the surface is not yet the end.
  Trial wobble = t;
  for (size_t i = 0; i < wobble.size(); ++i)
    if (wobble.t_s[i] > 11.3 && wobble.t_s[i] < 12.3)
      wobble.x_m[i] = 0.004 * std::sin(2 * M_PI * 2 * (wobble.t_s[i] - 11.3));
  EXPECT_NEAR(drawing_completion_time_s(wobble, path), 12.3 - 1.02, 0.05);
  // A recording that stops 0.2 s into the immobility is timed from its start.
  Trial cut;
  for (size_t i = 0; i < 1121; ++i) add(cut, t.t_s[i], t.x_m[i], t.y_m[i], t.z_m[i]);
  EXPECT_NEAR(drawing_completion_time_s(cut, path), 10.0, 0.03);
}

namespace {
/// Nine reaching phases of 4 s each (2 s transport + 2 s hold) after 1 s with no cue; the pen goes
/// along an L (0.1 m in x, then 0.1 m in y) during each transport; the shoulder moves all the
/// transport long at 10 deg/s, the elbow only during its first half.
Trial reaching_trial() {
  Trial t;
  const double fs = 60.0;
  for (int i = 0; i < static_cast<int>(37 * fs); ++i) {
    const double time = i / fs;
    int target = time < 1.0 ? 0 : std::min(9, 1 + static_cast<int>((time - 1.0) / 4.0));
    const double in_phase = time < 1.0 ? 0 : std::fmod(time - 1.0, 4.0);
    double x = 0, y = 0, sh = 0, el = 0;
    const int k = std::max(0, target - 1);
    const double base = 0.1 * k;  // each phase starts where the previous one ended
    if (in_phase < 2.0) {
      const double s = in_phase / 2.0 * 0.2;
      x = base + std::min(s, 0.1);
      y = (k % 2 ? -1 : 1) * std::max(0.0, s - 0.1) + (k % 2 ? 0.1 : 0.0);
      sh = 10.0 * in_phase;
      el = 10.0 * std::min(in_phase, 1.0);
    } else {
      x = base + 0.1;
      y = (k % 2 ? 0.0 : 0.1);
      sh = 20.0;
      el = 10.0;
    }
    add(t, time, x, y, 0.0, target, sh + 20.0 * k, el + 10.0 * k);
  }
  return t;
}
}  // namespace

TEST(Reaching, PhasesAreTargets2To9WithoutTheHold) {
  const auto t = reaching_trial();
  const auto phases = reaching_phases(t);
  ASSERT_EQ(phases.size(), 8u);
  EXPECT_EQ(phases.front().target, 2);
  EXPECT_EQ(phases.back().target, 9);
  for (const auto& p : phases) {
    // Transport = 2 s at 60 Hz -> 120 samples; the recording's last phase ends with the file.
    EXPECT_NEAR(static_cast<double>(p.end - p.begin), 120.0, 1.0) << p.target;
    EXPECT_LT(t.t_s[p.end - 1] - t.t_s[p.begin], 2.0);
  }
}

TEST(Reaching, PathLengthRatioOfAnLIsSqrt2) {
  const auto t = reaching_trial();
  for (const auto& p : reaching_phases(t))
    EXPECT_NEAR(path_length_ratio(t, p), std::sqrt(2.0), 0.01);
  Trial straight;
  for (int i = 0; i < 20; ++i) add(straight, i, 0.01 * i, 0.02 * i, 0.005 * i);
  EXPECT_NEAR(path_length_ratio(straight, {2, 0, 20}), 1.0, 1e-12);
}

TEST(Reaching, CompletionTimeFromFirstCueToStableContactWithTheNinth) {
  // First cue at t = 1; ninth target cued at 33, its 2 s hold ends with the file (~37 s).
  const auto t = reaching_trial();
  EXPECT_NEAR(reaching_completion_time_s(t), t.t_s.back() - 2.0 - 1.0, 1e-9);
}

TEST(Reaching, SjviIsTheCoActiveFraction) {
  const auto m = analyze_reaching(reaching_trial());
  EXPECT_EQ(m.phases, 8u);
  // Elbow active for the first half of each transport only (the filter blurs the edges a bit).
  EXPECT_NEAR(m.sjvi, 0.5, 0.05);
  EXPECT_NEAR(m.path_length_ratio, std::sqrt(2.0), 0.05);
}

TEST(JointMetrics, RangeAndTotalMovementOfASine) {
  std::vector<double> theta;
  for (int i = 0; i <= 4000; ++i) theta.push_back(30.0 * std::sin(2 * M_PI * i / 1000.0));
  EXPECT_NEAR(range_of_motion(theta), 60.0, 1e-9);
  EXPECT_NEAR(total_movement(theta), 4 * 4 * 30.0, 1e-6);  // 4 periods x 4 quarter-swings
}

TEST(Derivative, CentralInsideOneSidedAtTheEnds) {
  const std::vector<double> t{0, 1, 3, 4}, x{0, 1, 9, 16};
  const auto d = derivative(t, x);
  EXPECT_DOUBLE_EQ(d[0], 1.0);
  EXPECT_DOUBLE_EQ(d[1], 9.0 / 3.0);
  EXPECT_DOUBLE_EQ(d[2], 15.0 / 3.0);
  EXPECT_DOUBLE_EQ(d[3], 7.0);
}

TEST(Json, AllContractKeysAndNullForUndefined) {
  Metrics m;
  m.task = "drawing";
  const auto j = to_json(m);
  for (const char* key : {"\"completion_time_s\": null", "\"sparc\"", "\"sparc_paper\"",
                          "\"precision_mm\"", "\"rom_deg\": {\"trunk\"", "\"total_movement_deg\""})
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
}

// Found in review: the ring search of the segment grid walked ever larger squares for a pen far
// off a small or degenerate path (two identical points, a 1 mm path, a trial in mm against a
// path in m): minutes per trial. Such queries now try every segment.
TEST(Precision, APenFarOffASmallOrDegeneratePathIsStillMeasured) {
  const Path point{"point", {0.1, 0.1}, {0.2, 0.2}};
  const Path tiny{"tiny", {0.0, 0.001}, {0.0, 0.0}};
  for (const Path* path : {&point, &tiny}) {
    Trial t;
    for (int i = 0; i < 2000; ++i) add(t, i * 0.01, 0.3 + 1e-4 * i, 0.5, 0.0);  // 0.2 m long line
    const double p = precision_m(t, *path);
    double brute = 0;  // per arc length: the mean over the resampled line, brute force
    const int n = 400;
    for (int k = 0; k <= n; ++k)
      brute += distance_to_polyline(*path, 0.3 + 0.1999 * k / n, 0.5) / (n + 1);
    EXPECT_NEAR(p, brute, 1e-3 * brute) << path->source;
  }
}

TEST(Reaching, ARecordingCutBeforeTheFinalHoldHasNoCompletionTime) {
  const auto full = reaching_trial();
  Trial cut;
  for (size_t i = 0; i < full.size() && full.t_s[i] < 33.5; ++i)  // 0.5 s into target 9
    add(cut, full.t_s[i], full.x_m[i], full.y_m[i], full.z_m[i], full.target[i],
        full.shoulder_deg[i], full.elbow_deg[i]);
  EXPECT_TRUE(std::isnan(reaching_completion_time_s(cut)));
  const auto m = analyze_reaching(cut);
  EXPECT_TRUE(std::isnan(m.completion_time_s));
  EXPECT_EQ(m.phases, 7u);  // target 9's phase has no transport left once the hold is removed
  // The complete round keeps its time and its eight phases.
  EXPECT_FALSE(std::isnan(analyze_reaching(full).completion_time_s));
  EXPECT_EQ(analyze_reaching(full).phases, 8u);
}

TEST(Sparc, APenThatNeverMovesHasNoSmoothness) {
  for (double y : {0.0, -0.15}) {  // at the origin, and anywhere else
    Trial t;
    for (int i = 0; i < 200; ++i) add(t, i * 0.01, 0.0, y, 0.0);
    const auto m = analyze_reaching(t);
    EXPECT_TRUE(std::isnan(m.sparc)) << y << ": " << m.sparc;
    EXPECT_TRUE(std::isnan(m.sparc_paper)) << y << ": " << m.sparc_paper;
    EXPECT_NE(to_json(m).find("\"sparc\": null"), std::string::npos) << to_json(m);
  }
}

TEST(Sampling, GapsInTheTimeStampsAreReported) {
  Trial t;
  double time = 0;
  for (int i = 0; i < 300; ++i) {
    time += (i == 150) ? 5.0 : 0.01;
    add(t, time, 0.001 * i, 0.0, 0.0);
  }
  const auto m = analyze_reaching(t);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("gap of 5"), std::string::npos) << m.warnings[0];
  EXPECT_NE(to_json(m).find("\"warnings\": [\"gap of 5"), std::string::npos) << to_json(m);
  Trial even;
  for (int i = 0; i < 300; ++i) add(even, i * 0.01, 0.001 * i, 0.0, 0.0);
  EXPECT_TRUE(analyze_reaching(even).warnings.empty());
  EXPECT_EQ(to_json(analyze_reaching(even)).find("warnings"), std::string::npos);
}
