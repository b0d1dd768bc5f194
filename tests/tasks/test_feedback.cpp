// Zone-edge hysteresis of the drawing screen's feedback: a pen riding the edge changes the
// background at most 3 times a second, alone and through the session.
#include <gtest/gtest.h>

#include <random>

#include "session_fixture.hpp"
#include "support.hpp"
#include "tasks/feedback.hpp"
#include "tasks/session.hpp"

using namespace ceac::tasks;
using ceac::test::kFrame;
using ceac::test::load;
using ceac::test::shipped;
using Eigen::Vector2d;

namespace {
/// Most changes of the shown colour in any 1 s window.
int max_switches_per_second(const std::vector<int64_t>& switch_ns) {
  int best = 0;
  for (size_t i = 0; i < switch_ns.size(); ++i) {
    int n = 0;
    for (size_t j = i; j < switch_ns.size() && switch_ns[j] - switch_ns[i] <= 1'000'000'000; ++j)
      ++n;
    best = std::max(best, n);
  }
  return best;
}

/// The pen riding the zone edge for 10 s: distance = zone +- 3 mm noise.
std::vector<int64_t> ride_the_edge(ZoneFeedbackConfig config) {
  ZoneFeedback f(config);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.003, 0.003);
  std::vector<int64_t> switches;
  bool last = false;
  for (int k = 0; k < 600; ++k) {
    const int64_t t = 1'000'000'000 + k * kFrame;
    const bool g = f.update(t, true, 0.01 + noise(rng), 0.01);
    if (g != last) switches.push_back(t);
    last = g;
  }
  return switches;
}
}  // namespace

TEST(Feedback, RidingTheZoneEdgeChangesTheScreenAtMostThreeTimesASecond) {
  const auto with = ride_the_edge({});
  EXPECT_LE(max_switches_per_second(with), 3);
  EXPECT_GE(with.size(), 10u);  // it still follows the pen
  // Without the interval (edge band only) the same pen flashes the screen: the test can fail.
  ZoneFeedbackConfig none;
  none.min_switch_interval_s = 0.0;
  EXPECT_GT(max_switches_per_second(ride_the_edge(none)), 3);
}

TEST(Feedback, EdgeBandAndImmediateFirstChange) {
  ZoneFeedback f;  // 1 mm band: green from 9.5 mm, white beyond 10.5 mm
  EXPECT_FALSE(f.update(0, true, 0.0098, 0.01));
  EXPECT_TRUE(f.update(kFrame, true, 0.0094, 0.01));  // first change: at once
  EXPECT_TRUE(f.update(30 * kFrame, true, 0.0104, 0.01));
  EXPECT_FALSE(f.update(31 * kFrame, true, 0.0106, 0.01));
  EXPECT_FALSE(f.update(60 * kFrame, false, 0.0, 0.01));  // not eligible (pen up): white
}

TEST(Feedback, SessionBackgroundFollowsTheHysteresis) {
  TaskSession s(shipped());
  load(s, "drawing", "experimental_large");
  const Path& p = *s.path();
  int changes = 0;
  bool last = false;
  std::vector<int64_t> at;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> noise(-0.003, 0.003);
  for (int k = 0; k < 300; ++k) {
    const Vector2d c = point_at(p, 0.001 * k);
    const Vector2d n(0, 1);  // near the start the path runs along x
    const Vector2d xy = c + n * (0.01 + noise(rng));
    const int64_t t = 2'000'000'000 + k * kFrame;
    s.update({t, {xy.x(), xy.y(), 0.0}, true});
    if (s.background_green() != last) {
      ++changes;
      at.push_back(t);
    }
    last = s.background_green();
  }
  EXPECT_GT(changes, 2);
  EXPECT_LE(max_switches_per_second(at), 3);
}
