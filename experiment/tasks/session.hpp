#pragma once
// One trial at a time, as the protocol runner asks (load, start, abort), fed with pen samples.
// Pure logic (no DDS, no OpenCV): the ceac-task service maps commands / states to DDS and hands
// the session to the renderer.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "contracts/contracts.hpp"
#include "tasks/drawing.hpp"
#include "tasks/feedback.hpp"
#include "tasks/phase.hpp"
#include "tasks/reaching.hpp"

namespace ceac::tasks {

struct Command {
  uint64_t request_id = 0;
  /// As received: a TaskAction's wire name (contracts::to_string); any other word is rejected,
  /// quoted in the error.
  std::string action;
  std::string trial_id;
  std::string task;   ///< "drawing" or "reaching"
  std::string path;   ///< path / layout name (file stem in the configured folder) or file
  std::string speed;  ///< "SLOW", "MEDIUM", "FAST" (drawing)
  bool zone_feedback = true;
};

struct PenSample {
  int64_t t_ns = 0;                ///< sample time (ns; wall clock of the source)
  Eigen::Vector3d pen_m{0, 0, 0};  ///< screen frame: x, y on the surface, z off it (m)
  bool valid = true;               ///< pen tracked
};

/// What TaskState carries (see idl/Task.idl).
struct Status {
  uint64_t request_id = 0;
  std::string trial_id, task;
  Phase phase = Phase::kIdle;
  double elapsed_s = 0.0;
  bool in_zone = false;
  double distance_to_path_m = 0.0;
  bool pen_down = false;
  int active_target = 0;
  double dwell_remaining_s = 0.0;
  contracts::TaskEvent event = contracts::TaskEvent::kNone;  ///< kRejected: see error
  std::string error;                                         ///< why a command was rejected
};

struct SessionConfig {
  std::string paths_dir;            ///< folder of path files (name -> <dir>/<name>.csv)
  std::string layouts_dir;          ///< folder of reaching layouts
  double zone_half_width_m = 0.01;  ///< tolerance zone each side of the path (m)
  double pen_down_m = 0.002;        ///< pen down within this height above the surface (m)
  /// Green background only while the pen is also down (a hovering pen is not drawing).
  bool feedback_requires_pen_down = true;
  /// Edge band and minimum interval of the shown colour (Status::in_zone stays the raw test).
  ZoneFeedbackConfig feedback;
  DrawingDetectorConfig drawing;
  ReachingConfig reaching;
  /// Frames further apart than this (or going back in time) are a gap: the dwell and the
  /// stillness timers start again, as after untracked frames (s).
  double max_frame_gap_s = 0.25;
};

class TaskSession {
 public:
  explicit TaskSession(SessionConfig config) : config_(std::move(config)) {}

  /// Applies a command at wall time t_ns. Never throws: a bad command gives TaskEvent::kRejected.
  Status handle(const Command& command, int64_t t_ns);
  /// Processes one pen sample: the status after it (front), carrying at most one event; the
  /// last reaching target gives two (kTargetAcquired then kFinished).
  std::vector<Status> update(const PenSample& sample);
  /// The current status with no event.
  Status status() const;

  // For the renderer.
  Phase phase() const { return phase_; }
  const std::string& task() const { return task_; }
  const std::string& speed() const { return speed_; }
  bool zone_feedback() const { return zone_feedback_; }
  /// Green background (in zone, feedback on, pen down if so configured), through the edge
  /// hysteresis of ZoneFeedback.
  bool background_green() const;
  const ZoneFeedback& feedback() const { return feedback_; }
  const Path* path() const { return path_ ? path_.get() : nullptr; }
  const Layout* layout() const { return layout_ ? layout_.get() : nullptr; }
  const ReachingRound* round() const { return round_ ? round_.get() : nullptr; }
  /// Pen-down strokes since the trial was started (a pen lift starts a new stroke).
  const std::vector<std::vector<Eigen::Vector2d>>& strokes() const { return strokes_; }
  /// Changes whenever strokes() is cleared (load, start): the renderer draws the trace
  /// incrementally and must start again then.
  uint64_t trace_generation() const { return trace_generation_; }
  const std::optional<Eigen::Vector3d>& pen() const { return pen_; }
  const SessionConfig& config() const { return config_; }

  /// Resolves a path / layout argument: a name -> <dir>/<name>.csv, anything with '/' or '.csv'
  /// as a file.
  static std::string resolve(const std::string& dir, const std::string& name_or_file);

 private:
  Status reject(const Command& command, const std::string& why);
  double elapsed_at(int64_t t_ns) const;

  SessionConfig config_;
  Phase phase_ = Phase::kIdle;
  uint64_t request_id_ = 0;
  std::string trial_id_, task_, speed_;
  bool zone_feedback_ = true;
  std::unique_ptr<Path> path_;
  std::unique_ptr<Layout> layout_;
  std::unique_ptr<DrawingTrialDetector> detector_;
  std::unique_ptr<ReachingRound> round_;
  std::vector<std::vector<Eigen::Vector2d>> strokes_;
  uint64_t trace_generation_ = 0;
  ZoneFeedback feedback_{config_.feedback};
  bool was_down_ = false;
  std::optional<Eigen::Vector3d> pen_;
  bool in_zone_ = false, pen_down_ = false;
  double distance_m_ = 0.0;
  int64_t trial_start_ns_ = 0, last_ns_ = 0;
  int64_t last_valid_ns_ = 0;       // time of the last tracked frame (0: none yet)
  bool clock_from_frames_ = false;  // reaching: start the round on the next frame's clock
  double final_elapsed_s_ = 0.0;
};

}  // namespace ceac::tasks
