#pragma once
// Configuration of ceac-task (deploy/task.yaml). Relative paths in the file are resolved against
// the folder of the file.
#include <string>

#include "tasks/calibration.hpp"
#include "tasks/render.hpp"
#include "tasks/session.hpp"

namespace ceac::task {

struct TaskServiceConfig {
  tasks::SessionConfig session;           ///< folders, zone, pen-down height, detectors
  tasks::DisplayConfig display;           ///< image size and scale
  std::string output_dir;                 ///< headless output folder (PNG + .avi per trial)
  bool headless = true;                   ///< false = window on the lab display
  bool fullscreen = true;                 ///< window mode: full screen
  double video_fps = 60.0;                ///< headless video frame rate (the mocap rate)
  bool video = true;                      ///< headless: write an MJPG .avi per trial
  bool snapshots = true;                  ///< headless: PNG at each event of a trial
  std::string mocap_source_id;            ///< only frames with this source_id; empty = any
  double mocap_stale_s = 0.5;             ///< no frame for this long during a trial -> DEGRADED (s)
  std::string calibration_points;         ///< CSV of touched points; empty = frames already in the
                                          ///< screen frame
  tasks::CalibrationOptions calibration;  ///< limits for refusing a bad fit
  double heartbeat_period_s = 0.5;        ///< health heartbeat period (s)
  std::string log_level = "info";         ///< spdlog level
};

/// Defaults: the repository's experiment/paths and experiment/layouts.
TaskServiceConfig default_config();
/// Loads a YAML file over the defaults; throws util::ConfigError naming file / key / value.
TaskServiceConfig load_config(const std::string& file);

}  // namespace ceac::task
