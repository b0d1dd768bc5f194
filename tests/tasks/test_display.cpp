// The participant's screen: contrast of the colours used, the incremental
// renderer against a full redraw, reaching labels, path marks, the time-true screen record, the
// calibration procedure, the SDL2 window (headless driver).
#include <gtest/gtest.h>

#include <cstdlib>
#include <deque>
#include <fstream>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <sstream>

#include "session_fixture.hpp"
#include "support.hpp"
#include "tasks/calibration.hpp"
#include "tasks/recorder.hpp"
#include "tasks/render.hpp"
#include "tasks/sdl_window.hpp"
#include "tasks/session.hpp"

using namespace ceac::tasks;
using ceac::test::kFrame;
using ceac::test::load;
using ceac::test::shipped;
using Eigen::Vector2d;
using Eigen::Vector3d;

TEST(Display, ContrastOfTheColoursUsed) {
  namespace pal = palette;
  EXPECT_NEAR(contrast_ratio(pal::kWhite, cv::Scalar(0, 0, 0)), 21.0, 1e-9);
  EXPECT_GE(contrast_ratio(pal::kBand, pal::kWhite), 3.0);
  EXPECT_GE(contrast_ratio(pal::kBand, pal::kGreen), 3.0);
  EXPECT_GE(contrast_ratio(pal::kTrace, pal::kBand), 3.0);
  EXPECT_GE(contrast_ratio(pal::kPathLine, pal::kBand), 3.0);
  EXPECT_GE(contrast_ratio(pal::kStartCore, pal::kBand), 3.0);
  // The old blended band (45 % grey 190 over the background) fails, as the issue measured.
  EXPECT_LT(contrast_ratio(cv::Scalar(140, 230, 140) * 0.55 + cv::Scalar(190, 190, 190) * 0.45,
                           cv::Scalar(140, 230, 140)),
            1.2);

  // The pixels drawn are these colours: half-way between the path and the zone edge.
  TaskSession s(shipped());
  load(s, "drawing", "experimental_large");
  DisplayConfig d;
  d.width_px = 1920;
  d.height_px = 1080;
  d.px_per_m = 2064;
  Renderer r(d);
  const cv::Mat& img = r.render(s);
  const Vector2d c = point_at(*s.path(), 0.3);
  const Vector2d next = point_at(*s.path(), 0.302);
  const Vector2d t = (next - c).normalized();
  const Vector2d in = c + Vector2d(-t.y(), t.x()) * 0.005;
  const Vector2d out = c + Vector2d(-t.y(), t.x()) * 0.02;
  const cv::Vec3b band = img.at<cv::Vec3b>(r.to_px(in));
  const cv::Vec3b bg = img.at<cv::Vec3b>(r.to_px(out));
  EXPECT_EQ(cv::Scalar(band[0], band[1], band[2]), pal::kBand);
  EXPECT_EQ(cv::Scalar(bg[0], bg[1], bg[2]), pal::kWhite);
}

TEST(Display, IncrementalFrameEqualsAFullRedraw) {
  TaskSession s(shipped());
  load(s, "drawing", "experimental_large");
  DisplayConfig d;  // 1280 x 720
  d.show_status = true;
  Renderer inc(d);
  const Path& p = *s.path();
  size_t max_segments_late = 0;
  int64_t t = 2'000'000'000;
  for (int k = 0; k < 900; ++k) {
    t += kFrame;
    const Vector2d xy = point_at(p, 0.0015 * k);
    const double z = (k / 150) % 3 == 2 ? 0.01 : 0.0;  // pen lifts: several strokes
    s.update({t, {xy.x(), xy.y(), z}, true});
    inc.render(s);
    if (k > 800) max_segments_late = std::max(max_segments_late, inc.segments_drawn());
  }
  EXPECT_GE(s.strokes().size(), 2u);
  EXPECT_LE(max_segments_late, 1u);  // only the new segment, not the whole trace
  Renderer full(d);
  const cv::Mat& a = inc.render(s);
  const cv::Mat& b = full.render(s);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  // Segment-by-segment anti-aliasing differs from the one-pass redraw only at joints.
  EXPECT_LT(cv::countNonZero(grey > 40), 50) << "pixels differing clearly";
  EXPECT_LT(cv::countNonZero(grey > 0), a.total() / 200);
  // Nothing but the pen and the trace changed in the last frame (no background change).
  s.update({t + kFrame, {point_at(p, 1.36).x(), point_at(p, 1.36).y(), 0.0}, true});
  inc.render(s);
  if (!inc.full_frame_changed()) {
    long area = 0;
    for (const auto& r : inc.changed()) area += r.area();
    EXPECT_LT(area, static_cast<long>(a.total() / 20));
  }
}

TEST(Display, OperatorLineIsOffByDefault) {
  EXPECT_FALSE(DisplayConfig{}.show_status);
  TaskSession s(shipped());
  load(s, "drawing", "experimental_large");
  DisplayConfig on;
  on.show_status = true;
  Renderer r_off{DisplayConfig{}}, r_on(on);
  cv::Mat a = r_off.render(s).clone(), b = r_on.render(s).clone();
  const cv::Rect bottom(0, a.rows - 40, a.cols / 2, 40);
  EXPECT_EQ(cv::countNonZero(cv::Mat(a(bottom) != cv::Scalar(255, 255, 255)).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(cv::Mat(b(bottom) != cv::Scalar(255, 255, 255)).reshape(1)), 0);
}

TEST(Display, ReachingLabelsNeverOverlapThePenRingsOrEachOther) {
  TaskSession s(shipped());
  load(s, "reaching", "reaching_main");
  DisplayConfig d;
  d.width_px = 1920;
  d.height_px = 1080;
  d.px_per_m = 2064;
  Renderer r(d);
  const auto targets = s.layout()->targets;
  int64_t t = 2'000'000'000;
  int frames = 0;
  std::vector<Vector3d> pens;
  for (const auto& tg : targets) {
    pens.push_back(tg.centre_m());                              // over the target
    pens.push_back(tg.centre_m() + Vector3d(0.03, 0.0, 0.05));  // near it
    pens.push_back(tg.centre_m() + Vector3d(-0.02, 0.03, 0.1));
  }
  for (const auto& pen : pens) {
    for (int k = 0; k < 3; ++k) {
      t += kFrame;
      s.update({t, pen, true});
      r.render(s);
      ++frames;
      const auto& labels = r.label_rects();
      const auto& obstacles = r.label_obstacles();
      ASSERT_EQ(labels.size(), r.label_texts().size());
      const cv::Rect bounds(0, 0, d.width_px, d.height_px);
      for (size_t i = 0; i < labels.size(); ++i) {
        EXPECT_EQ(labels[i] & bounds, labels[i]) << r.label_texts()[i];
        for (const auto& o : obstacles)
          EXPECT_EQ((labels[i] & o).area(), 0) << r.label_texts()[i] << " over an obstacle";
        for (size_t j = i + 1; j < labels.size(); ++j)
          EXPECT_EQ((labels[i] & labels[j]).area(), 0)
              << r.label_texts()[i] << " / " << r.label_texts()[j];
      }
    }
  }
  EXPECT_GT(frames, 50);
  // Each target's label gives its depth; the pen's its height; the countdown is a label too.
  bool depth = false, countdown = false;
  for (const auto& text : r.label_texts()) {
    depth = depth || text.find(" cm") != std::string::npos;
    countdown = countdown || text.find(" s") == text.size() - 2;
  }
  EXPECT_TRUE(depth);
  // Hold on the cued target: the countdown label appears and clears everything too.
  for (int k = 0; k < 30; ++k) {
    t += kFrame;
    s.update({t, s.layout()->targets[s.round()->active_index()].centre_m(), true});
  }
  r.render(s);
  for (const auto& text : r.label_texts())
    countdown = countdown || (text.size() > 2 && text.compare(text.size() - 2, 2, " s") == 0);
  EXPECT_TRUE(countdown);
}

namespace {
// A whole reaching round, one callback per pen sample: before the start, the approach to every
// target (the pen crossing other targets' labels, which move out of its way), untracked frames, a
// hold left half-way (the countdown resets), the four corners of the screen (labels against the
// bounds), every dwell to the end, the pen after the round.
void scripted_round(TaskSession& s, const std::function<void()>& frame) {
  int64_t t = 1'000'000'000;
  ASSERT_EQ(s.handle({1, "load", "r1", "reaching", "reaching_main", "", true}, t).event,
            ceac::contracts::TaskEvent::kLoaded);
  Vector3d pen(-0.3, -0.2, 0.12);
  auto sample = [&](const Vector3d& p, bool valid = true) {
    t += kFrame;
    s.update({t, p, valid});
    frame();
  };
  for (int k = 0; k < 6; ++k) sample(pen + Vector3d(0.01 * k, 0, 0));
  s.handle({2, "start", "", "", "", "", true}, t);
  frame();
  const auto targets = s.layout()->targets;
  for (size_t i = 0; i < targets.size(); ++i) {
    const Vector3d goal = targets[i].centre_m() + Vector3d(0.002, -0.001, 0.0);
    const Vector3d from = pen;
    for (int k = 1; k <= 24; ++k) {
      const double a = k / 24.0;
      sample(from + a * (goal - from) + Vector3d(0, 0, 0.04 * std::sin(a * M_PI)));
    }
    if (i == 1)
      for (int k = 0; k < 4; ++k) sample(goal, false);
    if (i == 2) {
      for (int k = 0; k < 60; ++k) sample(goal);
      for (int k = 0; k < 5; ++k) sample(goal + Vector3d(0.0, 0.0, 0.03));
    }
    if (i == 4)
      for (const Vector2d& c : {Vector2d(-0.46, 0.26), Vector2d(0.46, 0.26), Vector2d(0.46, -0.26),
                                Vector2d(-0.46, -0.26)})
        for (int k = 0; k < 3; ++k) sample({c.x(), c.y(), 0.05});
    for (int k = 0; k < 125 && !s.round()->finished() && s.round()->active_index() == i; ++k)
      sample(goal + Vector3d(0.0005 * std::sin(k), 0.0, 0.0));
    pen = goal;
  }
  for (int k = 0; k < 20; ++k) sample(pen + Vector3d(0.005 * k, 0.004 * k, 0.01));
}

int pixels_differing(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::countNonZero(diff.reshape(1));
}
}  // namespace

TEST(Display, IncrementalReachingFrameEqualsAFullRedrawPixelForPixel) {
  for (const bool big : {true, false}) {
    DisplayConfig d;  // 1280 x 720 with the operator line, and the lab's 1920 x 1080
    if (big) {
      d.width_px = 1920;
      d.height_px = 1080;
      d.px_per_m = 2064;
    } else {
      d.show_status = true;
    }
    SCOPED_TRACE(d.width_px);
    TaskSession s(shipped());
    Renderer inc(d), full(d);
    full.set_full_redraw(true);
    int frames = 0, differing = 0, countdowns = 0, labels_moved = 0, quiet = 0, overlaps = 0;
    size_t max_sprites = 0, max_drawn_quiet = 0;
    long max_area_quiet = 0;
    std::vector<cv::Rect> last_labels;
    cv::Mat previous;
    long missed = 0;
    scripted_round(s, [&] {
      const cv::Mat& a = inc.render(s);
      const cv::Mat& b = full.render(s);
      ++frames;
      if (pixels_differing(a, b) != 0) {
        if (++differing <= 3) ADD_FAILURE() << "frame " << frames << " differs";
      }
      EXPECT_EQ(inc.label_rects(), full.label_rects());
      // The window uploads only changed(): every pixel that differs from the last frame is in it.
      if (!big) {
        if (!previous.empty() && !inc.full_frame_changed()) {
          cv::Mat diff;
          cv::absdiff(a, previous, diff);
          for (const auto& r : inc.changed()) diff(r).setTo(cv::Scalar::all(0));
          missed += cv::countNonZero(diff.reshape(1));
        }
        a.copyTo(previous);
      }
      // Labels clear of the pen, the rings, the header and each other, on every frame.
      const auto& rects = inc.label_rects();
      for (size_t i = 0; i < rects.size(); ++i) {
        overlaps += (rects[i] & cv::Rect(0, 0, d.width_px, d.height_px)) != rects[i];
        for (const auto& o : inc.label_obstacles()) overlaps += (rects[i] & o).area() > 0;
        for (size_t j = i + 1; j < rects.size(); ++j) overlaps += (rects[i] & rects[j]).area() > 0;
      }
      max_sprites = std::max(max_sprites, full.sprites_drawn());
      for (const auto& text : inc.label_texts())
        countdowns += text.size() > 2 && text.compare(text.size() - 2, 2, " s") == 0;
      // Target labels (the pen's is the first) that moved out of the pen's way.
      const auto& labels = inc.label_rects();
      const bool same_labels =
          labels.size() == last_labels.size() &&
          std::equal(labels.begin() + 1, labels.end(), last_labels.begin() + 1);
      if (s.pen() && labels.size() == last_labels.size() && !same_labels) ++labels_moved;
      last_labels = labels;
      // Frames where only the pen (and its label) moved: a few sprites, a small area.
      if (!inc.full_frame_changed() && same_labels && !s.round()->in_sphere() && !d.show_status) {
        ++quiet;
        max_drawn_quiet = std::max(max_drawn_quiet, inc.sprites_drawn());
        long area = 0;
        for (const auto& r : inc.changed()) area += r.area();
        max_area_quiet = std::max(max_area_quiet, area);
      }
    });
    EXPECT_EQ(differing, 0) << "of " << frames << " frames";
    EXPECT_EQ(overlaps, 0);
    EXPECT_EQ(missed, 0) << "pixels changed outside changed()";
    ASSERT_TRUE(s.round()->finished());
    EXPECT_GT(frames, 1300);
    EXPECT_GT(countdowns, 900);
    EXPECT_GT(labels_moved, 5);
    EXPECT_GE(max_sprites, 12u);  // 10 labels, the pen, the cued target...
    if (!d.show_status) {
      EXPECT_GT(quiet, 100);
      // The pen, its label and what they touch, not all 15; a small part of the frame.
      EXPECT_LE(max_drawn_quiet, 5u);
      EXPECT_LT(max_area_quiet, static_cast<long>(d.width_px) * d.height_px / 20);
    }
  }
}

TEST(Display, IncrementalCalibrationFrameEqualsAFullRedrawPixelForPixel) {
  DisplayConfig d;
  d.width_px = 1920;
  d.height_px = 1080;
  d.px_per_m = 2064;
  Renderer inc(d), full(d);
  full.set_full_redraw(true);
  CalibrationView v;
  v.targets_m = default_calibration_targets();
  int frames = 0;
  size_t max_drawn = 0;
  for (size_t a = 0; a <= v.targets_m.size(); ++a) {
    v.active = a;
    v.instruction = a < v.targets_m.size() ? "Touch P" + std::to_string(a + 1) : "Fitting";
    for (int k = 0; k < 30; ++k) {
      v.hold_progress = k < 10 ? 0.0 : (k - 10) / 20.0;
      if (a >= 4)
        v.pen_m = v.targets_m[std::min(a, v.targets_m.size() - 1)] +
                  Vector2d(0.002 * (30 - k), -0.001 * (30 - k));
      const cv::Mat& x = inc.render_calibration(v);
      EXPECT_EQ(pixels_differing(x, full.render_calibration(v)), 0) << a << " / " << k;
      if (k > 0) max_drawn = std::max(max_drawn, inc.sprites_drawn());
      ++frames;
    }
  }
  EXPECT_EQ(frames, 210);
  EXPECT_LE(max_drawn, 4u);  // the hold ring, the circle under it, the pen, ...: not all
}

TEST(Display, PlaceLabelsAvoidsObstaclesAndEachOther) {
  std::vector<LabelRequest> q(3);
  for (auto& r : q) {
    r.anchor = {100, 100};
    r.clearance_px = 20;
    r.size = {60, 20};
  }
  const std::vector<cv::Rect> obstacles{{80, 80, 41, 41}, {124, 60, 80, 80}};  // right side busy
  const auto placed = place_labels(q, obstacles, {0, 0, 400, 400});
  for (size_t i = 0; i < placed.size(); ++i) {
    EXPECT_GE(placed[i].candidate, 0);
    for (const auto& o : obstacles) EXPECT_EQ((placed[i].rect & o).area(), 0);
    for (size_t j = i + 1; j < placed.size(); ++j)
      EXPECT_EQ((placed[i].rect & placed[j].rect).area(), 0);
  }
}

TEST(Display, LinePathHasMarksAndOpenPathsAnEndMarker) {
  const Path line = load_path(ceac::test::source("experiment/paths/line_20cm.csv"));
  EXPECT_NEAR(line.length_m(), 0.40, 1e-9);  // 20 cm out and back
  ASSERT_EQ(line.marks.size(), 3u);
  EXPECT_EQ(line.marks[0].label, "A");
  EXPECT_EQ(line.marks[1].label, "B");
  EXPECT_EQ(line.marks[2].label, "B'");
  EXPECT_NEAR((line.marks[1].point_m - line.marks[0].point_m).norm(), 0.20, 1e-9);
  EXPECT_GT(line.marks[2].point_m.y(), line.marks[1].point_m.y());  // B' beyond B
  for (const auto& p : line.points) EXPECT_LE(p.y(), 0.1 + 1e-9);   // B' is not on the path
  EXPECT_THROW(parse_path("x,y,role\n0,0,\n0,1,bogus\n", "r.csv"), TaskFileError);

  ceac::test::TempDir dir;
  ceac::test::write_file(dir.file("open.csv"), "x,y\n-0.1,0\n0.1,0\n");
  SessionConfig cfg = shipped();
  TaskSession s(cfg);
  load(s, "drawing", dir.file("open.csv"));
  Renderer r;
  const cv::Mat& img = r.render(s);
  const cv::Vec3b end = img.at<cv::Vec3b>(r.to_px({0.1, 0.0}));
  EXPECT_EQ(end, cv::Vec3b(255, 255, 255));  // the white centre of the end disc
  const cv::Point ring = r.to_px({0.1, 0.0}) + cv::Point(0, r.mm_to_px(8) - 1);
  EXPECT_EQ(img.at<cv::Vec3b>(ring), cv::Vec3b(0, 0, 0));  // its black ring, across the band
}

namespace {
struct IndexRow {
  int64_t frame, shown_ns, video_frame;
  int encoded;
};
std::vector<IndexRow> read_index(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,shown_ns,t_s,video_frame,encoded");
  std::vector<IndexRow> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    IndexRow r{};
    double t_s = 0;
    std::getline(ss, cell, ',');
    r.frame = std::stoll(cell);
    std::getline(ss, cell, ',');
    r.shown_ns = std::stoll(cell);
    std::getline(ss, cell, ',');
    t_s = std::stod(cell);
    (void)t_s;
    std::getline(ss, cell, ',');
    r.video_frame = std::stoll(cell);
    std::getline(ss, cell, ',');
    r.encoded = std::stoi(cell);
    rows.push_back(r);
  }
  return rows;
}

int count_video_frames(const std::string& file) {
  cv::VideoCapture cap(file);
  EXPECT_TRUE(cap.isOpened()) << file;
  int n = 0;
  cv::Mat m;
  while (cap.read(m)) ++n;
  return n;
}
}  // namespace

TEST(Recorder, A45SecondTrialsVideoLasts45SecondsWithOneFramePerShownFrame) {
  ceac::test::TempDir dir;
  RecorderConfig rc;
  rc.queue_frames = 100000;  // the test checks the time line, not the encoder's speed
  FrameRecorder rec(dir.path().string(), rc);
  const cv::Size size(96, 54);
  rec.begin_trial("t45", size);
  cv::Mat img(size, CV_8UC3);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> jitter(-4'000'000, 4'000'000);  // +- 4 ms: vsync jitter
  const int64_t t0 = 5'000'000'000;
  const int n = 45 * 60;
  for (int k = 0; k < n; ++k) {
    img.setTo(cv::Scalar(k % 256, (k / 256) % 256, 0));
    rec.frame(img, t0 + k * kFrame + (k == 0 ? 0 : jitter(rng)));  // fake clock: no waiting
  }
  rec.end_trial(t0 + 45'000'000'000);
  rec.flush();
  const int frames = count_video_frames(dir.file("t45.avi"));
  EXPECT_NEAR(frames, n, 1) << "the video lasts " << frames / 60.0 << " s at 60 fps";
  cv::VideoCapture cap(dir.file("t45.avi"));
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 60.0, 1e-6);
  const auto rows = read_index(dir.file("t45.frames.csv"));
  ASSERT_EQ(rows.size(), static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(rows[k].video_frame, k) << "shown frame " << k;  // one slot per shown frame
    EXPECT_EQ(rows[k].encoded, 1);
  }
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.shown, static_cast<uint64_t>(n));
  EXPECT_EQ(st.repeated + st.replaced, 0u);
}

TEST(Recorder, AStallIsRepeatedAndABurstReplacedSoTheTimeStaysTrue) {
  ceac::test::TempDir dir;
  RecorderConfig rc;
  rc.queue_frames = 100000;
  FrameRecorder rec(dir.path().string(), rc);
  const cv::Size size(64, 36);
  rec.begin_trial("stall", size);
  cv::Mat img(size, CV_8UC3, cv::Scalar(0, 0, 0));
  const int64_t t0 = 1'000'000'000;
  std::vector<int64_t> times;
  times.reserve(600);
  for (int k = 0; k < 60; ++k) times.push_back(t0 + k * kFrame);  // 1 s normal
  for (int k = 0; k < 6; ++k)
    times.push_back(t0 + 66 * kFrame + int64_t{k} * 1000);  // 100 ms stall, burst
  for (int k = 67; k < 600; ++k) times.push_back(t0 + k * kFrame);
  for (int64_t t : times) rec.frame(img, t);
  rec.end_trial(t0 + 600 * kFrame);
  rec.flush();
  EXPECT_NEAR(count_video_frames(dir.file("stall.avi")), 600, 1);
  EXPECT_EQ(read_index(dir.file("stall.frames.csv")).size(), times.size());
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.repeated, 6u);  // slots 60..65 showed frame 59
  EXPECT_EQ(st.replaced, 5u);  // the burst: 6 frames in slot 66
}

TEST(Recorder, SnapshotsAndAFullQueueNeverBlockTheCaller) {
  ceac::test::TempDir dir;
  RecorderConfig rc;
  rc.queue_frames = 2;
  FrameRecorder rec(dir.path().string(), rc);
  const cv::Size size(640, 360);
  rec.begin_trial("q", size);
  cv::Mat img(size, CV_8UC3, cv::Scalar(10, 20, 30));
  for (int k = 0; k < 200; ++k) rec.frame(img, 1'000'000'000 + k * kFrame);
  rec.snapshot("q_started", img);
  rec.end_trial(1'000'000'000 + 200 * kFrame);
  rec.flush();
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.shown, 200u);
  EXPECT_EQ(st.snapshots, 1u);
  EXPECT_TRUE(std::filesystem::exists(dir.file("q_started.png")));
  // Pixels skipped or not, the time line is whole.
  EXPECT_NEAR(count_video_frames(dir.file("q.avi")), 200, 1);
  int skipped = 0;
  for (const auto& r : read_index(dir.file("q.frames.csv"))) skipped += r.encoded == 0;
  EXPECT_EQ(static_cast<uint64_t>(skipped), st.not_encoded);
}

TEST(Calibration, GuidedProcedureTakesHeldPointsAndRecordsTheResidual) {
  CalibrationProcedure proc;
  Eigen::Isometry3d screen_to_mocap = Eigen::Isometry3d::Identity();
  screen_to_mocap.rotate(Eigen::AngleAxisd(0.3, Vector3d(0.1, 0.2, 1).normalized()));
  screen_to_mocap.translation() = Vector3d(1.2, -0.4, 0.8);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.0003);
  int64_t t = 1'000'000'000;
  auto hold = [&](const Vector2d& screen, double seconds) {
    bool took = false;
    for (int k = 0; k < static_cast<int>(seconds * 120); ++k) {
      t += 8'333'333;
      const Vector3d m = screen_to_mocap * Vector3d(screen.x(), screen.y(), 0) +
                         Vector3d(noise(rng), noise(rng), noise(rng));
      took = proc.update(t, m, true) || took;
    }
    return took;
  };
  const auto targets = proc.config().targets_m;
  EXPECT_FALSE(hold(targets[0], 0.5));  // too short
  EXPECT_TRUE(hold(targets[0], 0.7));   // 1.2 s in all
  EXPECT_EQ(proc.active(), 1u);
  EXPECT_FALSE(hold(targets[0], 2.0));  // still there: not the next point
  for (size_t i = 1; i < targets.size(); ++i) EXPECT_TRUE(hold(targets[i], 1.2)) << i;
  ASSERT_TRUE(proc.complete());
  const Calibration fit = fit_calibration(proc.points());
  EXPECT_LT(fit.rms_residual_m, 0.0005);
  ceac::test::TempDir dir;
  const std::string file = write_calibration_record(dir.path().string(), proc.points(), {});
  const std::string json = ceac::test::read_file(file);
  EXPECT_NE(json.find("\"accepted\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rms_residual_m\": 0.000"), std::string::npos) << json;
  EXPECT_EQ(load_calibration_points(dir.file(kCalibrationPointsFile)).size(), targets.size());
  // A refused fit (one point 2 cm off) is recorded too, with its residual and the reason.
  auto bad = proc.points();
  bad[2].mocap_m += Vector3d(0.02, 0, 0);
  const std::string refused =
      ceac::test::read_file(write_calibration_record(dir.path().string(), bad, {}));
  EXPECT_NE(refused.find("\"accepted\": false"), std::string::npos) << refused;
  EXPECT_EQ(refused.find("null"), std::string::npos) << refused;
}

TEST(Display, CalibrationScreenHasRulerTicksAtKnownMillimetres) {
  DisplayConfig d;
  d.width_px = 1920;
  d.height_px = 1080;
  d.px_per_m = 2064;
  Renderer r(d);
  CalibrationView v;
  v.targets_m = default_calibration_targets();
  const cv::Mat& img = r.render_calibration(v);
  // The 10 mm ticks of the horizontal ruler are 20.64 px apart: dark pixels at those columns.
  const double y_m = -d.height_px / 2.0 / d.px_per_m + 0.06;
  for (int mm = -150; mm <= 150; mm += 10) {
    const cv::Point p = r.to_px({mm * 1e-3, y_m}) - cv::Point(0, r.mm_to_px(6));
    EXPECT_LT(img.at<cv::Vec3b>(p)[0], 100) << mm << " mm";
  }
  // Text is sized in millimetres: 7 mm capitals are 14.4 px at 2064 px/m.
  EXPECT_NEAR(r.font_scale(7.0) * 22.0, 14.4, 1.5);
}

TEST(SdlWindow, PresentsHeadlessWithTheDummyDriver) {
  // ctest runs each case in a process of its own, and this one starts no thread before SDL does.
  setenv("SDL_VIDEODRIVER", "dummy", 1);  // NOLINT(concurrency-mt-unsafe)
  SdlWindowConfig wc;
  wc.fullscreen = false;
  SdlWindow w({320, 180}, wc);
  EXPECT_EQ(w.driver(), "dummy");
  cv::Mat img(180, 320, CV_8UC3, cv::Scalar(0, 255, 0));
  EXPECT_TRUE(w.present(img, {})) << w.error();
  EXPECT_TRUE(w.present(img, {{10, 10, 20, 20}})) << w.error();
  EXPECT_FALSE(w.present(cv::Mat(10, 10, CV_8UC3), {}));  // wrong size: refused, not a crash
  EXPECT_FALSE(w.poll_quit());
}

TEST(Recorder, AnEndOnAnotherClockDoesNotWriteHoursOfVideo) {
  ceac::test::TempDir dir;
  FrameRecorder rec(dir.path().string(), {});
  const cv::Size size(32, 18);
  rec.begin_trial("clock", size);
  cv::Mat img(size, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int k = 0; k < 60; ++k) rec.frame(img, 1'000'000'000 + k * kFrame);
  rec.end_trial(4'000'000'000'000'000);  // a different clock's "now"
  rec.flush();
  EXPECT_LE(rec.stats().video_frames, 60u + 600u);
}
