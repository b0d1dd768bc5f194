#pragma once
// The screen record of a trial, written off the render thread: the render thread hands each shown
// frame with the time it was shown; a worker thread places it on a constant-rate time line and
// encodes it. A frame stays on screen until the next, so a slot with no new frame repeats the last
// one, and two frames in one slot keep the later: the video lasts as long as the trial and plays
// at real speed. <trial>.frames.csv beside the video has one row per shown frame: its time and the
// video frame it became.
//
// The render thread's share is small: given the renderer's ScreenDelta, it copies only the
// rectangles that changed (a few KB a frame; the shared layer a canvas was reset from is not
// copied at all) and the worker applies them to its own copy of each of the renderer's canvases,
// which it encodes. A plain image (frame(cv::Mat)) is copied whole, as before.
//
// When the worker cannot keep up (the patches or whole frames waiting exceed their bounds), a
// frame's pixels are not passed on: the time line is still kept (the slot repeats the previous
// picture), the row says encoded=0, and the canvases that frame changed are copied whole when next
// shown. PNG snapshots go through the same worker. The worker runs at the lowest priority (by
// default SCHED_IDLE): it yields the cores to the render thread.
#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fstream>
#include <functional>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tasks/screen_delta.hpp"

namespace ceac::tasks {

struct RecorderConfig {
  double fps = 60.0;  ///< the video's constant rate (the display's refresh)
  /// Video size / screen size. Encoding MJPG at 1920x1080 takes ~28 ms a frame here (more than
  /// a 60 Hz frame); at 0.5 (960x540) ~8 ms, which one core keeps up with.
  double scale = 1.0;
  /// Whole frames (a frame(cv::Mat), or a canvas whose copy had to be renewed) waiting for the
  /// worker before their pixels are skipped; each is a frame-sized buffer (6 MB at 1080p),
  /// recycled in a pool of at most queue_frames + 2.
  size_t queue_frames = 12;
  /// Bytes of changed rectangles waiting for the worker before a frame's are skipped (a drawing
  /// frame is ~5 KB at 1080p, a reaching frame up to ~0.3 MB; 32 MB is seconds of either).
  size_t queue_patch_bytes = size_t{32} << 20;
  bool video = true;  ///< write <trial>.avi (false: snapshots only)
  /// The worker thread's scheduling (no privilege needed for any): SCHED_IDLE runs it only when
  /// nothing else of this process wants the core; nice 19 nearly so; normal as the caller.
  enum class Priority { kIdle, kNice19, kNormal } worker_priority = Priority::kIdle;
  /// Tests: called on the worker with each video slot's picture, full size and at video size (as
  /// encoded), both empty for the black slot of a first frame whose pixels were skipped.
  std::function<void(const cv::Mat& full, const cv::Mat& video)> picture_tap;
};

struct RecorderStats {
  uint64_t shown = 0;                ///< frames handed in (all trials)
  uint64_t video_frames = 0;         ///< frames written to videos (with repeats)
  uint64_t repeated = 0;             ///< slots filled with the previous picture
  uint64_t replaced = 0;             ///< shown frames superseded in their slot by a later one
  uint64_t not_encoded = 0;          ///< shown frames whose pixels were skipped (queue full)
  uint64_t snapshots = 0;            ///< PNGs written
  uint64_t errors = 0;               ///< files that could not be opened / written
  uint64_t patches = 0;              ///< changed rectangles copied by the caller
  uint64_t patch_bytes = 0;          ///< their pixels
  uint64_t whole_copies = 0;         ///< whole frames copied by the caller
  bool worker_priority_set = false;  ///< the worker runs at the configured priority
};

class FrameRecorder {
 public:
  /// Creates `dir` if needed; throws std::runtime_error if it cannot.
  FrameRecorder(std::string dir, RecorderConfig config = {});
  ~FrameRecorder();
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  /// Starts <dir>/<trial_id>.avi and .frames.csv (ending the previous trial at its last frame).
  void begin_trial(const std::string& trial_id, cv::Size size);
  /// A frame shown at shown_ns (any monotonic clock, the same for the whole trial), copied whole.
  void frame(const cv::Mat& image, int64_t shown_ns);
  /// The renderer's frame: what changed since its last delta (Renderer::take_delta()), read
  /// before the renderer draws again. Pass every delta taken, recording or not (between trials
  /// too): one taken and dropped costs a whole copy of the canvases it changed when next shown.
  void frame(const ScreenDelta& delta, int64_t shown_ns);
  /// Ends the trial's video at end_ns: the last picture fills the slots up to it (at most 10 s
  /// past the last frame: a later end is taken for a clock mix-up).
  void end_trial(int64_t end_ns);
  /// Writes <dir>/<name>.png on the worker.
  void snapshot(const std::string& name, const cv::Mat& image);
  /// Writes the renderer's current frame (the delta of that render) as <dir>/<name>.png.
  void snapshot(const std::string& name, const ScreenDelta& delta);
  /// Blocks until everything handed in so far is written.
  void flush();

  RecorderStats stats() const;
  const std::string& dir() const { return dir_; }
  bool recording() const { return open_; }

 private:
  enum class Kind { kBegin, kFrame, kEnd, kSnapshot, kApply };
  // The worker's copies of the renderer's canvases, then two of its own: whole images handed in
  // (frame(cv::Mat)), and the picture waiting for its slot kept aside while a snapshot's changes
  // are applied.
  static constexpr int kWhole = ScreenDelta::kCanvases, kHeld = kWhole + 1, kSlots = kHeld + 1;
  struct Patch {
    int canvas;
    cv::Rect rect;
    size_t offset;  // into Job::pixels, rows of rect.width * 3 bytes
  };
  struct Job {
    Kind kind = Kind::kFrame;
    std::string name;
    cv::Size size;
    int64_t t_ns = 0;
    cv::Mat image;  // a snapshot's image; a whole copy of canvas `whole` (kFrame / kSnapshot)
    int whole = -1;
    std::array<cv::Mat, ScreenDelta::kCanvases> resets;  // shared sources, not copies
    std::vector<Patch> patches;
    std::vector<uint8_t> pixels;
    int shown = -1;  // canvas the frame shows; -1: its pixels were skipped
  };
  /// The caller's side of frame(delta) / snapshot(delta): fills `job` (pixels copied, or
  /// skipped when the queue is over its bounds); `need_shown`: the shown canvas must be exact
  /// (copied whole if its copy is not). Returns false if its pixels were skipped.
  bool take_delta(const ScreenDelta& delta, Job& job, bool need_shown);
  void apply(Job& job);
  const cv::Mat* picture() const;
  void run();
  void handle(Job& job);
  void write_slot(const cv::Mat* image);
  void close_trial(int64_t end_ns);
  cv::Mat take_buffer(const cv::Mat& like);
  /// Worker, at begin_trial: a few buffers of `size` in the pool, their pages touched.
  void prefill_pool(cv::Size size);

  std::string dir_;
  RecorderConfig config_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Job> jobs_;
  std::vector<cv::Mat> pool_;                     // recycled frame buffers
  std::vector<std::vector<uint8_t>> pixel_pool_;  // recycled Job::pixels
  size_t queued_frames_ = 0, queued_patch_bytes_ = 0;
  // Caller's side: the worker's copy of each canvas is exact (every change was passed on).
  std::array<bool, ScreenDelta::kCanvases> valid_{};
  bool busy_ = false, stop_ = false;
  bool open_ = false;  // render-thread view: a trial is being recorded
  RecorderStats stats_;

  // Worker state.
  cv::VideoWriter video_;
  std::ofstream index_;
  cv::Size video_size_;
  bool trial_ = false;
  int64_t t0_ns_ = 0;
  uint64_t shown_in_trial_ = 0;
  int64_t next_slot_ = 0;      // first slot not yet written
  int64_t pending_slot_ = -1;  // slot of the picture waiting (the last frame's)
  int pending_canvas_ = -1;    // where that picture is: canvases_[pending_canvas_]
  std::array<cv::Mat, kSlots> canvases_;
  // At video size, when it is the screen divided by an integer factor_: each canvas's copy,
  // updated rectangle by rectangle (valid if small_ok_); else scaled_, resized per picture.
  int factor_ = 0;
  std::array<cv::Mat, kSlots> small_;
  std::array<bool, kSlots> small_ok_{};
  cv::Mat scaled_;
  bool scaled_current_ = false;  // scaled_ holds the picture waiting

  std::thread worker_;
};

}  // namespace ceac::tasks
