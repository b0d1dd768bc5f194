// The screen record from the renderer's changed rectangles (ScreenDelta): every video frame the
// recorder's worker encodes is, pixel for pixel, the frame the renderer showed — through a
// drawing trial whose background flips and whose pen lifts, a snapshot in the middle, frames
// between trials, and a reaching round whose cue moves on — while the render thread copies only a
// small part of each frame. A lost rectangle is caught.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "session_fixture.hpp"
#include "support.hpp"
#include "tasks/recorder.hpp"
#include "tasks/render.hpp"
#include "tasks/session.hpp"

using namespace ceac::tasks;
using ceac::test::kFrame;
using ceac::test::shipped;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {
/// The frames the renderer showed, in order, against the pictures the worker encodes.
class Expected {
 public:
  void shown(const cv::Mat& image) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(image.clone());
  }
  /// On the worker: one call per video slot. A slot past the frames handed in repeats the last.
  /// `video`, what is encoded, must be `picture` resized as a whole.
  void encoded(const cv::Mat& picture, const cv::Mat& video) {
    if (!picture.empty()) {
      cv::Mat resized;
      cv::resize(picture, resized, video.size(), 0, 0, cv::INTER_AREA);
      std::lock_guard<std::mutex> lock(mutex_);
      video_differing_ +=
          video.empty() || cv::countNonZero(cv::Mat(resized != video).reshape(1)) > 0;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!queue_.empty()) {
      last_ = std::move(queue_.front());
      queue_.pop_front();
    }
    ++slots_;
    if (last_.empty() || picture.size() != last_.size() || picture.type() != last_.type()) {
      ++differing_frames_;
      return;
    }
    cv::Mat diff;
    cv::absdiff(picture, last_, diff);
    const int n = cv::countNonZero(diff.reshape(1));
    if (n > 0) {
      ++differing_frames_;
      if (first_differing_ < 0) first_differing_ = slots_ - 1;
    }
  }
  size_t waiting() {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.size();
  }
  int slots() {
    std::lock_guard<std::mutex> lock(mutex_);
    return slots_;
  }
  int differing() {
    std::lock_guard<std::mutex> lock(mutex_);
    return differing_frames_;
  }
  int first_differing() {
    std::lock_guard<std::mutex> lock(mutex_);
    return first_differing_;
  }
  int video_differing() {
    std::lock_guard<std::mutex> lock(mutex_);
    return video_differing_;
  }

 private:
  std::mutex mutex_;
  std::deque<cv::Mat> queue_;
  cv::Mat last_;
  int slots_ = 0, differing_frames_ = 0, first_differing_ = -1, video_differing_ = 0;
};

struct Recorded {
  int frames = 0, slots = 0, differing = 0, first_differing = -1, video_differing = 0;
  RecorderStats stats;
  bool snapshot_equal = false;
  size_t frame_bytes = 0;
};

/// A scripted session through one renderer and one recorder; `tamper` may change a frame's delta
/// before the recorder gets it (frame number in the drawing trial).
Recorded record_scripted(const std::function<void(int, ScreenDelta&)>& tamper = {}) {
  ceac::test::TempDir dir;
  DisplayConfig d;  // 960 x 540 at the lab's physical scale: the same layout, a quarter the bytes
  d.width_px = 960;
  d.height_px = 540;
  d.px_per_m = 1032;
  d.show_status = true;  // the operator line: an overlay put back every frame
  Renderer r(d);
  Expected expected;
  RecorderConfig rc;
  rc.video = false;  // the pictures are compared before encoding (MJPG is lossy)
  rc.scale = 0.5;    // as in the lab: the video-size copies follow the patches too
  rc.picture_tap = [&](const cv::Mat& m, const cv::Mat& v) { expected.encoded(m, v); };
  FrameRecorder rec(dir.path().string(), rc);
  Recorded out;
  int64_t t = 1'000'000'000;
  bool recording = false;
  auto frame = [&](const TaskSession& s, int k = -1) {
    const cv::Mat& image = r.render(s);
    ScreenDelta delta = r.take_delta();
    if (tamper && k >= 0) tamper(k, delta);
    rec.frame(delta, t);
    if (recording) {
      expected.shown(image);
      ++out.frames;
    }
    // Bounded memory in the test: let the worker catch up now and then.
    if (expected.waiting() > 64) rec.flush();
  };

  // Before any trial: the blank screen and a loaded drawing trial, not recorded.
  TaskSession draw(shipped());
  for (int k = 0; k < 5; ++k, t += kFrame) frame(draw);
  draw.handle({1, "load", "d1", "drawing", "experimental_large", "SLOW", true}, t);
  for (int k = 0; k < 5; ++k, t += kFrame) frame(draw);
  rec.begin_trial("d1", {d.width_px, d.height_px});
  recording = true;
  draw.handle({2, "start", "", "", "", "", true}, t);
  const Path& p = *draw.path();
  cv::Mat at_snapshot;
  for (int k = 0; k < 720; ++k, t += kFrame) {
    const double along = 0.0025 * k;
    const Vector2d c = point_at(p, along);
    const Vector2d dir_m = (point_at(p, along + 0.002) - c).normalized();
    // Across the zone edge every ~0.7 s (the background flips), the pen lifted now and then.
    const Vector2d xy = c + 0.012 * std::sin(k * 0.09) * Vector2d(-dir_m.y(), dir_m.x());
    const double z = (k / 90) % 4 == 3 && k % 90 < 12 ? 0.01 : 0.0;
    draw.update({t, {xy.x(), xy.y(), z}, true});
    if (k == 300) {
      // As the service does at an event: a render for the PNG, then the frame.
      rec.snapshot("d1_snap", (r.render(draw), r.take_delta()));
      at_snapshot = r.render(draw).clone();
      rec.frame(r.take_delta(), t);
      expected.shown(at_snapshot);
      ++out.frames;
      continue;
    }
    frame(draw, k);
  }
  rec.end_trial(t);
  recording = false;

  // Between trials, then a reaching round.
  TaskSession reach(shipped());
  reach.handle({1, "load", "r1", "reaching", "reaching_main", "", true}, t);
  Vector3d pen(-0.3, -0.2, 0.12);
  for (int k = 0; k < 5; ++k, t += kFrame) {
    reach.update({t, pen, true});
    frame(reach);
  }
  rec.begin_trial("r1", {d.width_px, d.height_px});
  recording = true;
  reach.handle({2, "start", "", "", "", "", true}, t);
  const auto targets = reach.layout()->targets;
  for (size_t i = 0; i < targets.size(); ++i) {
    const Vector3d goal = targets[i].centre_m() + Vector3d(0.002, -0.001, 0.0);
    for (int k = 1; k <= 20; ++k, t += kFrame) {
      const double a = k / 20.0;
      reach.update({t, pen + a * (goal - pen) + Vector3d(0, 0, 0.04 * std::sin(a * M_PI)), true});
      frame(reach);
    }
    for (int k = 0; k < 160 && !reach.round()->finished() && reach.round()->active_index() == i;
         ++k, t += kFrame) {
      reach.update({t, goal + Vector3d(0.0005 * std::sin(k), 0.0, 0.0), true});
      frame(reach);
    }
    pen = goal;
  }
  EXPECT_TRUE(reach.round()->finished());
  rec.end_trial(t);
  rec.flush();

  out.slots = expected.slots();
  out.differing = expected.differing();
  out.first_differing = expected.first_differing();
  out.video_differing = expected.video_differing();
  out.stats = rec.stats();
  out.frame_bytes = static_cast<size_t>(d.width_px) * d.height_px * 3;
  const cv::Mat png = cv::imread(dir.file("d1_snap.png"));
  out.snapshot_equal = !png.empty() && png.size() == at_snapshot.size() &&
                       cv::countNonZero(cv::Mat(png != at_snapshot).reshape(1)) == 0;
  return out;
}
}  // namespace

TEST(RecorderDelta, EveryEncodedPictureIsTheShownFramePixelForPixel) {
  const Recorded run = record_scripted();
  EXPECT_GT(run.frames, 1500);
  // One slot per shown frame (the frames are one per slot), each the frame shown.
  EXPECT_NEAR(run.slots, run.frames, 2);
  EXPECT_EQ(run.differing, 0) << "first at slot " << run.first_differing;
  EXPECT_EQ(run.video_differing, 0) << "video-size pictures not the shown frame resized";
  EXPECT_EQ(run.stats.not_encoded, 0u);
  EXPECT_TRUE(run.snapshot_equal);
  // The render thread's share: no whole frame (every canvas was reset from a shared layer or
  // followed rectangle by rectangle, between trials too), a small part of a frame on average.
  EXPECT_EQ(run.stats.whole_copies, 0u);
  EXPECT_LT(run.stats.patch_bytes / std::max<uint64_t>(1, run.stats.shown), run.frame_bytes / 20);
  EXPECT_GT(run.stats.patches, static_cast<uint64_t>(run.frames));
}

TEST(RecorderDelta, ALostRectangleShowsInTheRecord) {
  // The test above can fail: one frame's rectangles of the shown canvas dropped (the pen moved,
  // the recorder is not told) makes the record differ from that frame on, until the area is
  // drawn again.
  const Recorded run = record_scripted([](int k, ScreenDelta& delta) {
    if (k == 200 && delta.shown >= 0) delta.canvases[delta.shown].rects.clear();
  });
  EXPECT_GT(run.differing, 0);
  EXPECT_GE(run.first_differing, 200);
}

TEST(RecorderDelta, APatchQueueOverItsBoundSkipsPixelsThenCopiesWhole) {
  // A worker far behind: the frames whose changes do not fit are counted (encoded=0, the slot
  // repeats the previous picture), and the next frame that fits brings the canvas back whole.
  ceac::test::TempDir dir;
  RecorderConfig rc;
  rc.video = false;
  rc.queue_patch_bytes = 12000;  // a few frames' pen overlays and trace
  std::mutex m;
  std::vector<cv::Mat> pictures;
  rc.picture_tap = [&](const cv::Mat& p, const cv::Mat&) {
    // A slow encoder: the caller, not paced, gets ahead.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::lock_guard<std::mutex> lock(m);
    pictures.push_back(p.clone());
  };
  DisplayConfig d;
  d.width_px = 320;
  d.height_px = 180;
  d.px_per_m = 344;
  Renderer r(d);
  TaskSession s(shipped());
  int64_t t = 1'000'000'000;
  s.handle({1, "load", "d1", "drawing", "experimental_large", "SLOW", true}, t);
  r.render(s);
  FrameRecorder rec(dir.path().string(), rc);
  rec.begin_trial("q", {d.width_px, d.height_px});
  s.handle({2, "start", "", "", "", "", true}, t);
  const Path& p = *s.path();
  cv::Mat last;
  for (int k = 0; k < 200; ++k, t += kFrame) {
    const Vector2d xy = point_at(p, 0.004 * k);
    s.update({t, {xy.x(), xy.y(), 0.0}, true});
    last = r.render(s).clone();
    rec.frame(r.take_delta(), t);
    if (k == 198) rec.flush();  // the last frame fits
  }
  rec.end_trial(t);
  rec.flush();
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.shown, 200u);
  EXPECT_GT(st.not_encoded, 0u) << "the bound was never reached: the test tests nothing";
  EXPECT_GT(st.whole_copies, 0u);
  int skipped = 0;
  std::ifstream in(dir.file("q.frames.csv"));
  std::string row;
  std::getline(in, row);
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    skipped += row.back() == '0';
  }
  EXPECT_EQ(rows, 200);
  EXPECT_EQ(static_cast<uint64_t>(skipped), st.not_encoded);
  std::lock_guard<std::mutex> lock(m);
  ASSERT_GE(pictures.size(), 199u);
  // Whatever was skipped, the record ends on the frame shown last.
  EXPECT_EQ(cv::countNonZero(cv::Mat(pictures.back() != last).reshape(1)), 0);
}
