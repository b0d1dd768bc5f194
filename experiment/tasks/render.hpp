#pragma once
// The participant's screen, drawn with OpenCV from a TaskSession: the drawing frame (path, its
// tolerance zone, green / white background, the pen-down trace, the speed instruction above the
// path) and the reaching frame (targets, the cued one, the countdown). Outputs: a full-screen
// window on the lab display, or headless PNG snapshots and an MJPG video per trial.
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "tasks/session.hpp"

namespace ceac::tasks {

/// Where the screen frame (m, origin at the screen centre, y up) lands in the image.
struct DisplayConfig {
  int width_px = 1280;  ///< image width (px)
  int height_px = 720;  ///< image height (px)
  /// Scale (px per m). The paper's 42-inch 16:9 screen is 0.930 m wide: 1920 px -> 2064 px/m;
  /// at 1280 px wide the same physical layout is 1376 px/m.
  double px_per_m = 1376.0;
  bool show_status = true;  ///< small operator line (trial, phase, time) at the bottom
};

class Renderer {
 public:
  explicit Renderer(DisplayConfig config = {}) : config_(config) {}

  /// Draws the current frame of `session` into `image` (reallocated to the display size).
  void render(const TaskSession& session, cv::Mat& image) const;

  cv::Point to_px(const Eigen::Vector2d& screen_m) const;
  Eigen::Vector2d to_screen_m(const cv::Point2d& px) const;
  const DisplayConfig& config() const { return config_; }

 private:
  void render_drawing(const TaskSession& session, cv::Mat& image) const;
  void render_reaching(const TaskSession& session, cv::Mat& image) const;
  void render_status(const TaskSession& session, cv::Mat& image) const;

  /// The static layer of a drawing frame (background, zone band, path, start line, speed), drawn
  /// once per loaded path and background colour: the band blend is the costly part of a frame.
  const cv::Mat& drawing_layer(const TaskSession& session, bool green) const;

  DisplayConfig config_;
  struct LayerKey {
    const Path* path = nullptr;
    size_t points = 0;
    std::string name, speed;
    double zone_m = 0;
    bool operator==(const LayerKey& o) const {
      return path == o.path && points == o.points && name == o.name && speed == o.speed &&
             zone_m == o.zone_m;
    }
  };
  mutable LayerKey layer_key_[2];
  mutable cv::Mat layer_[2];  ///< [0] white, [1] green
};

/// Headless output: PNG snapshots and one MJPG .avi per trial, in one folder.
class HeadlessOutput {
 public:
  /// Creates `dir` if needed; throws std::runtime_error if it cannot.
  HeadlessOutput(std::string dir, double video_fps = 60.0);
  ~HeadlessOutput();

  /// Opens <dir>/<trial_id>.avi; returns false (and keeps going without video) if it cannot.
  bool begin_trial(const std::string& trial_id, cv::Size size);
  void frame(const cv::Mat& image);  ///< appended to the trial's video, if one is open
  void end_trial();
  /// Writes <dir>/<name>.png; returns the file written, empty on failure.
  std::string snapshot(const std::string& name, const cv::Mat& image) const;
  const std::string& dir() const { return dir_; }
  uint64_t frames_written() const { return frames_; }

 private:
  std::string dir_;
  double fps_;
  cv::VideoWriter video_;
  uint64_t frames_ = 0;
};

/// The lab display: a full-screen (or normal) OpenCV window.
class WindowOutput {
 public:
  WindowOutput(std::string name, bool fullscreen);
  ~WindowOutput();
  /// Shows the frame; returns the key pressed (-1 if none).
  int show(const cv::Mat& image);

 private:
  std::string name_;
};

}  // namespace ceac::tasks
