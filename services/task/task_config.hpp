#pragma once
// Configuration of ceac-task (deploy/task.yaml). Relative paths in the file are resolved against
// the folder of the file.
#include <string>

#include "tasks/calibration.hpp"
#include "tasks/render.hpp"
#include "tasks/session.hpp"

namespace ceac::task {

struct TaskServiceConfig {
  tasks::SessionConfig session;  ///< folders, zone, pen-down height, detectors
  tasks::DisplayConfig display;  ///< image size and scale
  std::string output_dir;        ///< record folder (.avi + .frames.csv + PNG per trial); "" = none
  bool headless = true;          ///< false = SDL window on the lab display
  bool fullscreen = true;        ///< window mode: full screen
  bool vsync = true;             ///< window mode: present at the display's refresh
  int display_index = 0;         ///< window mode: the participant's monitor
  double video_fps = 60.0;       ///< constant rate of the video (the display's refresh)
  double video_scale = 0.5;      ///< video size / screen size (encoding cost: see RecorderConfig)
  bool video = true;             ///< write an MJPG .avi per trial (with output_dir)
  bool snapshots = true;         ///< PNG at each event of a trial (with output_dir)
  std::string mocap_source_id;   ///< only frames with this source_id; empty = any
  double mocap_stale_s = 0.5;    ///< no frame for this long during a trial -> DEGRADED (s)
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
