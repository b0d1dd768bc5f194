#pragma once
// The screen record of a trial, written off the render thread: the render thread hands each shown
// frame (a copy into a recycled buffer, never a wait) with the time it was shown; a worker thread
// places it on a constant-rate time line and encodes it. A frame stays on screen until the next,
// so a slot with no new frame repeats the last one, and two frames in one slot keep the later:
// the video lasts as long as the trial and plays at real speed. <trial>.frames.csv beside the
// video has one row per shown frame: its time and the video frame it became.
//
// When the encoder cannot keep up, the newest frames' pixels are not copied (the queue is full):
// the time line is still kept (the slot repeats the previous picture) and the row says
// encoded=0. PNG snapshots go through the same worker.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fstream>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

namespace ceac::tasks {

struct RecorderConfig {
  double fps = 60.0;  ///< the video's constant rate (the display's refresh)
  /// Video size / screen size. Encoding MJPG at 1920x1080 takes ~28 ms a frame here (more than
  /// a 60 Hz frame); at 0.5 (960x540) ~8 ms, which one core keeps up with.
  double scale = 1.0;
  size_t queue_frames = 12;  ///< frames waiting for the encoder before pixels are skipped
  bool video = true;         ///< write <trial>.avi (false: snapshots only)
};

struct RecorderStats {
  uint64_t shown = 0;         ///< frames handed in (all trials)
  uint64_t video_frames = 0;  ///< frames written to videos (with repeats)
  uint64_t repeated = 0;      ///< slots filled with the previous picture
  uint64_t replaced = 0;      ///< shown frames superseded in their slot by a later one
  uint64_t not_encoded = 0;   ///< shown frames whose pixels were skipped (queue full)
  uint64_t snapshots = 0;     ///< PNGs written
  uint64_t errors = 0;        ///< files that could not be opened / written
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
  /// A frame shown at shown_ns (any monotonic clock, the same for the whole trial).
  void frame(const cv::Mat& image, int64_t shown_ns);
  /// Ends the trial's video at end_ns: the last picture fills the slots up to it (at most 10 s
  /// past the last frame: a later end is taken for a clock mix-up).
  void end_trial(int64_t end_ns);
  /// Writes <dir>/<name>.png on the worker.
  void snapshot(const std::string& name, const cv::Mat& image);
  /// Blocks until everything handed in so far is written.
  void flush();

  RecorderStats stats() const;
  const std::string& dir() const { return dir_; }
  bool recording() const { return open_; }

 private:
  enum class Kind { kBegin, kFrame, kEnd, kSnapshot };
  struct Job {
    Kind kind = Kind::kFrame;
    std::string name;
    cv::Size size;
    int64_t t_ns = 0;
    cv::Mat image;  // empty for a frame whose pixels were skipped
  };
  void run();
  void handle(Job& job);
  void write_slot(const cv::Mat& image);
  void close_trial(int64_t end_ns);
  cv::Mat take_buffer(const cv::Mat& like);
  /// Worker, at begin_trial: a few buffers of `size` in the pool, their pages touched.
  void prefill_pool(cv::Size size);

  std::string dir_;
  RecorderConfig config_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Job> jobs_;
  std::vector<cv::Mat> pool_;  // recycled frame buffers
  size_t queued_frames_ = 0;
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
  int64_t pending_slot_ = -1;  // slot of `pending_`
  cv::Mat pending_, last_written_;
  cv::Mat scaled_;

  std::thread worker_;
};

}  // namespace ceac::tasks
