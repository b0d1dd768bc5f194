// Task geometry and logic: distance to the path, zone, start line, trial start / end, dwell,
// calibration, the shipped path and layout files, the session state machine.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <Eigen/Geometry>
#include <cmath>

#include "support.hpp"
#include "tasks/calibration.hpp"
#include "tasks/drawing.hpp"
#include "tasks/reaching.hpp"
#include "tasks/session.hpp"

using namespace ceac::tasks;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {
Path square_path() {  // 0.2 m square, start mid bottom edge, counter-clockwise, closed
  return parse_path("x,y\n0,-0.1\n0.1,-0.1\n0.1,0.1\n-0.1,0.1\n-0.1,-0.1\n0,-0.1\n", "sq.csv");
}
constexpr int64_t kFrame = 16'666'667;
}  // namespace

TEST(Path, DistanceToPolylineSegmentsAndVertices) {
  const Path p = square_path();
  EXPECT_TRUE(p.closed);
  EXPECT_NEAR(p.length_m(), 0.8, 1e-12);
  EXPECT_NEAR(distance_to_path(p, {0.05, -0.1}), 0.0, 1e-12);
  EXPECT_NEAR(distance_to_path(p, {0.05, -0.13}), 0.03, 1e-12);  // below the bottom edge
  EXPECT_NEAR(distance_to_path(p, {0.0, 0.0}), 0.1, 1e-12);      // centre
  EXPECT_NEAR(distance_to_path(p, {0.13, -0.14}), 0.05, 1e-12);  // off the corner (3-4-5)
  const Projection proj = project(p, {0.1, 0.05});
  EXPECT_NEAR(proj.arc_m, 0.1 + 0.15, 1e-12);
}

TEST(Path, ZoneMembershipAtOneCentimetre) {
  const Path p = square_path();
  EXPECT_TRUE(in_zone(p, {0.0, -0.091}, 0.01));
  EXPECT_TRUE(in_zone(p, {0.0, -0.110}, 0.01));
  EXPECT_FALSE(in_zone(p, {0.0, -0.1101}, 0.01));
  EXPECT_FALSE(in_zone(p, {0.0, -0.08}, 0.01));
}

TEST(Path, StartLineIsPerpendicularToTheFirstSegmentAndCrossingsAreSigned) {
  const StartLine line = start_line(square_path());
  EXPECT_NEAR(line.direction.x(), 1.0, 1e-12);
  EXPECT_NEAR(line.signed_distance({0.02, 0.5}), 0.02, 1e-12);
  EXPECT_TRUE(line.crossed_forward({-0.001, -0.1}, {0.001, -0.1}));
  EXPECT_FALSE(line.crossed_forward({0.001, -0.1}, {0.002, -0.1}));
  EXPECT_TRUE(line.crossed_backward({0.001, -0.1}, {-0.001, -0.1}));
  const auto ends = line.ends(0.02);
  EXPECT_NEAR((ends.first - ends.second).dot(line.direction), 0.0, 1e-12);
}

TEST(Path, FileErrorsNameFileLineAndColumn) {
  try {
    parse_path("x,y\n0,0\n0.1,abc\n", "bad.csv");
    FAIL();
  } catch (const TaskFileError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3:2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_path("x,y\n0,0\n", "one.csv"), TaskFileError);
  EXPECT_THROW(parse_path("x,y\n0,0\n0,0\n", "dup.csv"), TaskFileError);
  EXPECT_THROW(load_path("/nonexistent/path.csv"), TaskFileError);
}

TEST(Path, ShippedPathsHaveThePaperSizes) {
  const Path large = load_path(ceac::test::source("experiment/paths/experimental_large.csv"));
  const Path small = load_path(ceac::test::source("experiment/paths/experimental_small.csv"));
  EXPECT_NEAR(large.extent_m().x(), 0.40, 0.002);
  EXPECT_NEAR(large.extent_m().y(), 0.40, 0.002);
  EXPECT_NEAR(small.extent_m().x(), 0.28, 0.002);
  EXPECT_NEAR(small.extent_m().y(), 0.28, 0.002);
  EXPECT_TRUE(large.closed);
  EXPECT_NEAR(small.points[0].norm() / large.points[0].norm(), 0.7, 0.01);
  for (const char* name : {"square", "circle", "ellipse", "racetrack_a", "racetrack_b"}) {
    const Path p = load_path(ceac::test::source(std::string("experiment/paths/") + name + ".csv"));
    EXPECT_TRUE(p.closed) << name;
    EXPECT_GT(p.length_m(), 0.5) << name;
  }
}

TEST(Layout, MainLayoutHasThePaperDepthsInSequence) {
  const Layout main = load_layout(ceac::test::source("experiment/layouts/reaching_main.csv"));
  ASSERT_EQ(main.targets.size(), 9u);
  const double depth_cm[9] = {5, 0, 0, 15, 10, 20, 15, 20, 0};  // targets 1..9
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(main.targets[i].id, i + 1);
    EXPECT_NEAR(main.targets[i].depth_m, depth_cm[i] / 100.0, 1e-12) << "target " << i + 1;
  }
  const Layout practice =
      load_layout(ceac::test::source("experiment/layouts/reaching_practice.csv"));
  ASSERT_EQ(practice.targets.size(), 9u);
  EXPECT_NE(practice.targets[0].id, 1);  // another order
  EXPECT_THROW(parse_layout("target,x,y,depth_m\n1,0,0,0\n1,0.1,0,0\n", "d.csv"), TaskFileError);
  EXPECT_THROW(parse_layout("target,x,y,depth_m\n1,0,0,-0.1\n", "n.csv"), TaskFileError);
}

namespace {
/// Drives the detector round the square at 10 cm/s, pen down; returns the event times.
struct DrawRun {
  int64_t started = -1, finished = -1;
  int64_t t = 0;
  void feed(DrawingTrialDetector& d, const Vector2d& p, bool down = true) {
    t += kFrame;
    const DrawingEvent e = d.update(t, p, down);
    if (e == DrawingEvent::kStarted) started = t;
    if (e == DrawingEvent::kFinished) finished = t;
  }
};
}  // namespace

TEST(DrawingDetector, StartsBeyondTheLineAndEndsOnImmobileReturn) {
  const Path p = square_path();
  DrawingTrialDetector d(p);
  DrawRun run;
  for (int i = 0; i < 30; ++i) run.feed(d, p.points[0]);  // resting on the start: no start
  EXPECT_EQ(d.phase(), DrawingPhase::kWaiting);
  for (int i = 0; i < 30; ++i) run.feed(d, p.points[0] - Vector2d(0.01, 0));  // behind the line
  EXPECT_EQ(d.phase(), DrawingPhase::kWaiting);
  run.feed(d, p.points[0] + Vector2d(0.004, 0), /*down=*/false);  // pen up: does not count
  EXPECT_EQ(d.phase(), DrawingPhase::kWaiting);
  const double v = 0.10 / 60.0;
  int64_t start_expected = 0;
  for (double s = 0; s <= p.length_m(); s += v) {
    run.feed(d, point_at(p, s));
    if (start_expected == 0 && d.phase() == DrawingPhase::kRunning) start_expected = run.t;
  }
  EXPECT_EQ(run.started, start_expected);
  EXPECT_EQ(d.phase(), DrawingPhase::kRunning);  // back at the line but still moving
  const int64_t arrival = run.t;
  for (int i = 0; i < 20; ++i) run.feed(d, p.points.back());  // 0.33 s still: not yet
  EXPECT_EQ(d.phase(), DrawingPhase::kRunning);
  for (int i = 0; i < 20; ++i) run.feed(d, p.points.back());
  ASSERT_EQ(d.phase(), DrawingPhase::kFinished);
  EXPECT_EQ(d.end_ns(), arrival + kFrame);
  EXPECT_NEAR(d.completion_s(), 0.8 / 0.10, 0.1);
}

TEST(DrawingDetector, APauseNearTheStartDoesNotEndTheTrial) {
  const Path p = square_path();
  DrawingTrialDetector d(p);
  DrawRun run;
  for (double s = 0; s < 0.02; s += 0.001) run.feed(d, point_at(p, s));
  ASSERT_EQ(d.phase(), DrawingPhase::kRunning);
  for (int i = 0; i < 120; ++i) run.feed(d, point_at(p, 0.01));  // 2 s still, 1 cm from start
  EXPECT_EQ(d.phase(), DrawingPhase::kRunning);
  EXPECT_LT(d.coverage(), 0.1);
}

TEST(DrawingDetector, AnOutAndBackLineIsCoveredInOrderAndEnds) {
  // The paper's line demonstration: 20 cm out and back over the same track. Nearest-point
  // coverage alone would credit the outbound stroke to the first half only and never end.
  Path p;
  p.points = {{0.0, 0.0}, {0.0, 0.20}, {0.0, 0.0}};
  p.closed = true;
  DrawingTrialDetector d(p);
  DrawRun run;
  const double v = 0.10 / 60.0;
  for (double s = 0; s <= 0.20; s += v) run.feed(d, point_at(p, s));
  EXPECT_NEAR(d.coverage(), 0.5, 0.05);                         // out: the first half only
  for (int i = 0; i < 60; ++i) run.feed(d, point_at(p, 0.20));  // a hold at B: not the end
  EXPECT_EQ(d.phase(), DrawingPhase::kRunning);
  for (double s = 0.20; s <= p.length_m(); s += v) run.feed(d, point_at(p, s));
  EXPECT_GT(d.coverage(), 0.95);
  for (int i = 0; i < 40; ++i) run.feed(d, p.points.back());
  ASSERT_EQ(d.phase(), DrawingPhase::kFinished);
  EXPECT_NEAR(d.completion_s(), 0.40 / 0.10 + 1.0, 0.1);
}

TEST(DrawingDetector, TheReturnCountsOnlyInsideTheOneCentimetreZone) {
  // The analysis times the return within 1 cm (AnalysisConfig::return_radius_m): a trial the task
  // server ends must be one the analysis can time.
  const Path p = square_path();
  for (double off : {0.012, 0.008}) {
    DrawingTrialDetector d(p);
    DrawRun run;
    for (double s = 0; s <= p.length_m(); s += 0.10 / 60.0) run.feed(d, point_at(p, s));
    for (int i = 0; i < 60; ++i) run.feed(d, p.points.back() + Vector2d(0, -off));  // 1 s still
    EXPECT_EQ(d.phase(), off > 0.01 ? DrawingPhase::kRunning : DrawingPhase::kFinished) << off;
  }
}

TEST(DrawingDetector, APenHeldAboveTheEndDoesNotEndTheTrial) {
  // Seen in a simulated CEAC trial: the pen back over the start but lifted, the E-TWO still
  // flexing. Still in the screen's plane is not still on the screen.
  const Path p = square_path();
  DrawingTrialDetector d(p);
  DrawRun run;
  for (double s = 0; s <= p.length_m(); s += 0.10 / 60.0) run.feed(d, point_at(p, s));
  for (int i = 0; i < 120; ++i) run.feed(d, p.points.back(), /*down=*/false);  // 2 s in the air
  EXPECT_EQ(d.phase(), DrawingPhase::kRunning);
  const int64_t down = run.t + kFrame;
  for (int i = 0; i < 40; ++i) run.feed(d, p.points.back());  // put down: 0.67 s still
  ASSERT_EQ(d.phase(), DrawingPhase::kFinished);
  EXPECT_EQ(d.end_ns(), down);
  // A lift during the still period starts it again.
  DrawingTrialDetector e(p);
  DrawRun again;
  for (double s = 0; s <= p.length_m(); s += 0.10 / 60.0) again.feed(e, point_at(p, s));
  for (int i = 0; i < 20; ++i) again.feed(e, p.points.back());
  again.feed(e, p.points.back(), /*down=*/false);
  for (int i = 0; i < 25; ++i) again.feed(e, p.points.back());  // 0.42 s since the lift
  EXPECT_EQ(e.phase(), DrawingPhase::kRunning);
  for (int i = 0; i < 10; ++i) again.feed(e, p.points.back());
  EXPECT_EQ(e.phase(), DrawingPhase::kFinished);
}

TEST(Geometry, ProjectWithinKeepsToThePartOfAPathThatRunsOverItself) {
  Path p;
  p.points = {{0.0, 0.0}, {0.0, 0.20}, {0.0, 0.0}};
  const Vector2d pen(0.001, 0.05);
  EXPECT_NEAR(project(p, pen).arc_m, 0.05, 1e-9);  // the whole path: the outbound stroke wins
  const Projection back = project_within(p, pen, 0.30, 0.40);
  EXPECT_NEAR(back.arc_m, 0.35, 1e-9);
  EXPECT_NEAR(back.distance_m, 0.001, 1e-9);
  // The indexed form visits only the window's segments and agrees.
  const std::vector<double> arcs = segment_start_arcs(p);
  EXPECT_EQ(arcs, (std::vector<double>{0.0, 0.20, 0.40}));
  EXPECT_NEAR(project_within(p, arcs, pen, 0.30, 0.40).arc_m, 0.35, 1e-9);
  EXPECT_NEAR(project_within(p, arcs, pen, 0.0, 0.40, 0.001).arc_m, 0.05, 1e-9);  // tie: first
  const Projection clipped = project_within(p, pen, 0.0, 0.02);  // the window's end
  EXPECT_NEAR(clipped.arc_m, 0.02, 1e-9);
  EXPECT_NEAR(clipped.distance_m, std::hypot(0.001, 0.03), 1e-9);
}

TEST(Reaching, DwellCountdownResetsOnLeavingAndAdvancesAfterTwoSeconds) {
  const Layout layout =
      parse_layout("target,x,y,depth_m\n1,0,0,0.05\n2,0.1,0,0\n3,-0.1,0.1,0.2\n", "three.csv");
  ReachingRound round(layout);
  int64_t t = 0;
  round.start(t);
  EXPECT_EQ(round.active_target(), 1);
  const Vector3d top1 = layout.targets[0].centre_m();
  EXPECT_EQ(round.update(t += kFrame, top1 + Vector3d(0, 0, 0.011)), ReachingEvent::kNone);
  EXPECT_EQ(round.update(t += kFrame, top1 + Vector3d(0, 0, 0.009)), ReachingEvent::kEntered);
  for (int i = 0; i < 60; ++i) EXPECT_EQ(round.update(t += kFrame, top1), ReachingEvent::kNone);
  EXPECT_NEAR(round.dwell_remaining_s(), 1.0, 0.001);
  EXPECT_EQ(round.update(t += kFrame, top1 + Vector3d(0.02, 0, 0)), ReachingEvent::kLeft);
  EXPECT_DOUBLE_EQ(round.dwell_remaining_s(), 2.0);  // reset
  EXPECT_EQ(round.update(t += kFrame, top1), ReachingEvent::kEntered);
  ReachingEvent e = ReachingEvent::kNone;
  int frames = 0;
  while (e == ReachingEvent::kNone) e = round.update(t += kFrame, top1), ++frames;
  EXPECT_EQ(e, ReachingEvent::kAcquired);
  EXPECT_EQ(frames, 120);  // 2 s at 60 Hz
  EXPECT_EQ(round.active_target(), 2);
  for (size_t k = 1; k < 3; ++k) {
    e = ReachingEvent::kNone;
    while (e == ReachingEvent::kNone || e == ReachingEvent::kEntered)
      e = round.update(t += kFrame, layout.targets[k].centre_m());
  }
  EXPECT_EQ(e, ReachingEvent::kFinished);
  EXPECT_TRUE(round.finished());
  EXPECT_EQ(round.active_target(), 0);
}

TEST(Calibration, RecoversARigidTransformAndReportsTheResidual) {
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()));
  truth.pretranslate(Eigen::Vector3d(0.5, -1.2, 0.8));
  std::vector<CalibrationPoint> pts;
  const double xs[] = {-0.3, 0.3, 0.3, -0.3, 0.0};
  const double ys[] = {-0.2, -0.2, 0.2, 0.2, 0.0};
  for (int i = 0; i < 5; ++i) {
    CalibrationPoint p;
    p.screen_m = {xs[i], ys[i]};
    const double noise = (i % 2 ? 1 : -1) * 0.0005;
    p.mocap_m = truth.inverse() * Vector3d(xs[i] + noise, ys[i], 0.0);
    pts.push_back(p);
  }
  const Calibration cal = fit_calibration(pts);
  EXPECT_EQ(cal.points, 5u);
  EXPECT_GT(cal.rms_residual_m, 0.0);
  EXPECT_LT(cal.rms_residual_m, 0.001);
  const Vector3d probe = truth.inverse() * Vector3d(0.1, 0.05, 0.02);
  EXPECT_NEAR((cal.apply(probe) - Vector3d(0.1, 0.05, 0.02)).norm(), 0.0, 0.001);
}

TEST(Calibration, RefusesTooFewCollinearOrInconsistentPoints) {
  auto point = [](double x, double y, double dz = 0) {
    CalibrationPoint p;
    p.screen_m = {x, y};
    p.mocap_m = {x, y, dz};
    return p;
  };
  EXPECT_THROW(fit_calibration({point(0, 0), point(0.3, 0), point(0, 0.3)}), CalibrationError);
  try {
    fit_calibration({point(0, 0), point(0.1, 0.001), point(0.2, 0), point(0.3, 0.001)});
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
  try {  // one point touched 2 cm off: the fit cannot explain it
    fit_calibration({point(-0.3, -0.2), point(0.3, -0.2), point(0.3, 0.2), point(-0.3, 0.2, 0.02)});
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("RMS residual"), std::string::npos) << e.what();
  }
}

namespace {
using ceac::contracts::TaskEvent;
// Commands carry the action as received on the wire.
const std::string kLoad = ceac::contracts::to_string(ceac::contracts::TaskAction::kLoad);
const std::string kStart = ceac::contracts::to_string(ceac::contracts::TaskAction::kStart);
const std::string kAbort = ceac::contracts::to_string(ceac::contracts::TaskAction::kAbort);
}  // namespace

TEST(Session, DrawingTrialLifecycleAndRejectedCommands) {
  SessionConfig cfg;
  cfg.paths_dir = ceac::test::source("experiment/paths");
  TaskSession s(cfg);
  EXPECT_EQ(s.handle({1, kStart, "t1", "", "", "", true}, 0).event, TaskEvent::kRejected);
  EXPECT_EQ(s.handle({1, "launch", "t1", "drawing", "square", "SLOW", true}, 0).event,
            TaskEvent::kRejected);  // not a word of the contract
  EXPECT_EQ(s.handle({2, kLoad, "t1", "drawing", "nope", "SLOW", true}, 0).event,
            TaskEvent::kRejected);
  EXPECT_EQ(s.handle({3, kLoad, "t1", "juggling", "square", "SLOW", true}, 0).event,
            TaskEvent::kRejected);
  const Status loaded = s.handle({4, kLoad, "t1", "drawing", "square", "SLOW", true}, 0);
  EXPECT_EQ(loaded.event, TaskEvent::kLoaded);
  EXPECT_EQ(loaded.phase, Phase::kLoaded);
  EXPECT_EQ(s.handle({5, kStart, "t1", "", "", "", true}, 0).phase, Phase::kWaiting);
  const Path& p = *s.path();
  int64_t t = 0;
  std::vector<TaskEvent> events;
  auto feed = [&](const Vector3d& pen) {
    for (const auto& st : s.update({t += kFrame, pen, true}))
      if (st.event != TaskEvent::kNone) events.push_back(st.event);
  };
  for (double a = 0; a <= p.length_m(); a += 0.002) {
    const Vector2d xy = point_at(p, a);
    feed({xy.x(), xy.y(), a > 0.3 && a < 0.4 ? 0.01 : 0.0});  // a pen lift on the way
  }
  EXPECT_TRUE(s.background_green());
  EXPECT_EQ(s.strokes().size(), 2u);
  feed({0.0, 0.0, 0.0});  // centre of the square: 15 cm off the path
  EXPECT_FALSE(s.background_green());
  for (int i = 0; i < 60; ++i) feed({p.points.back().x(), p.points.back().y(), 0.0});
  EXPECT_EQ(events, (std::vector<TaskEvent>{TaskEvent::kStarted, TaskEvent::kFinished}));
  EXPECT_EQ(s.phase(), Phase::kFinished);
  EXPECT_GT(s.status().elapsed_s, 1.0);
  EXPECT_EQ(s.handle({6, kAbort, "t1", "", "", "", true}, t).event, TaskEvent::kRejected);
}

namespace {
SessionConfig shipped_config() {
  SessionConfig cfg;
  cfg.paths_dir = ceac::test::source("experiment/paths");
  cfg.layouts_dir = ceac::test::source("experiment/layouts");
  return cfg;
}
}  // namespace

// Found in review: untracked frames returned before the timers were updated, so 1.9 s without
// a pen counted as dwell (a target acquired after 0.2 s seen inside); one frame stamped 2.5 s
// ahead acquired a target 0.12 s after entry.
TEST(Session, TimeWithoutThePenSeenIsNeverDwellTime) {
  TaskSession s(shipped_config());
  ASSERT_EQ(s.handle({1, kLoad, "r1", "reaching", "reaching_main", "", true}, 0).event,
            TaskEvent::kLoaded);
  ASSERT_EQ(s.handle({2, kStart, "r1", "", "", "", true}, 0).event, TaskEvent::kStarted);
  const Vector3d target = s.layout()->targets[0].centre_m();
  int64_t t = 1'000'000'000;
  std::vector<TaskEvent> events;
  auto feed = [&](const Vector3d& pen, bool valid) {
    for (const auto& st : s.update({t += kFrame, pen, valid}))
      if (st.event != TaskEvent::kNone) events.push_back(st.event);
  };
  for (int i = 0; i < 12; ++i) feed(target, true);    // 0.2 s inside
  for (int i = 0; i < 114; ++i) feed(target, false);  // 1.9 s untracked
  feed(target, true);
  EXPECT_TRUE(std::find(events.begin(), events.end(), TaskEvent::kTargetAcquired) == events.end());
  t += 2'500'000'000;  // one frame from a clock 2.5 s ahead
  feed(target, true);
  t -= 2'500'000'000;
  for (int i = 0; i < 10; ++i) feed(target, true);
  EXPECT_TRUE(std::find(events.begin(), events.end(), TaskEvent::kTargetAcquired) == events.end());
  for (int i = 0; i < 130; ++i) feed(target, true);  // now 2 s seen inside
  EXPECT_FALSE(std::find(events.begin(), events.end(), TaskEvent::kTargetAcquired) == events.end());
}

TEST(Session, ATrialIdOrPathThatIsNotAFileIsRefused) {
  TaskSession s(shipped_config());
  for (const char* id : {"../../escape", "a/b", ".hidden", ""}) {
    const Status st = s.handle({1, kLoad, id, "drawing", "square", "SLOW", true}, 0);
    EXPECT_EQ(st.event, TaskEvent::kRejected) << id;
  }
  ceac::test::TempDir dir;
  const std::string fifo = dir.file("path.csv");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  const Status st = s.handle({2, kLoad, "d1", "drawing", fifo, "SLOW", true}, 0);  // no hang
  EXPECT_EQ(st.event, TaskEvent::kRejected);
  EXPECT_NE(st.error.find("not a regular"), std::string::npos) << st.error;
}
