#include "task_config.hpp"

#include <filesystem>
#include <utility>

#include "util/config.hpp"

namespace ceac::task {

TaskServiceConfig default_config() {
  TaskServiceConfig c;
  c.session.paths_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/paths";
  c.session.layouts_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/layouts";
  return c;
}

TaskServiceConfig load_config(const std::string& file) {
  TaskServiceConfig c = default_config();
  const auto r = util::ConfigReader::from_file(file);
  const std::filesystem::path base = std::filesystem::path(file).parent_path();
  auto path_key = [&](const std::string& key, const std::string& fallback) {
    std::string v = r.get<std::string>(key, fallback);
    if (v.empty() || v == fallback || std::filesystem::path(v).is_absolute()) return v;
    return (base / v).lexically_normal().string();
  };
  r.reject_unknown("", {"paths_dir", "layouts_dir", "drawing", "reaching", "display", "output",
                        "mocap", "calibration", "heartbeat_period_s", "log_level"});
  r.reject_unknown("drawing",
                   {"zone_half_width_m", "pen_down_m", "feedback_requires_pen_down",
                    "start_threshold_m", "start_radius_m", "end_radius_m", "immobile_radius_m",
                    "immobile_s", "min_coverage", "edge_hysteresis_m", "min_switch_interval_s"});
  r.reject_unknown("reaching", {"sphere_radius_m", "dwell_s"});
  r.reject_unknown("display", {"width_px", "height_px", "px_per_m", "show_status", "fullscreen",
                               "vsync", "monitor", "text_mm", "title_mm"});
  r.reject_unknown("output", {"dir", "video", "snapshots", "video_fps", "video_scale"});
  r.reject_unknown("mocap", {"source_id", "stale_s"});
  r.reject_unknown("calibration", {"points_file", "max_rms_m", "min_points", "min_spread_m"});
  auto& s = c.session;
  s.paths_dir = path_key("paths_dir", s.paths_dir);
  s.layouts_dir = path_key("layouts_dir", s.layouts_dir);
  // Ranges, not only signs: 10 (m, for 10 mm) or a sphere of 5 m started without a word and made
  // every trial a success (the paper: a 1 cm tolerance zone, a 1 cm sphere, a 2 s dwell).
  s.zone_half_width_m =
      r.get("drawing.zone_half_width_m", s.zone_half_width_m, util::in_range(0.0001, 0.1));
  s.pen_down_m = r.get("drawing.pen_down_m", s.pen_down_m, util::positive());
  s.feedback_requires_pen_down =
      r.get("drawing.feedback_requires_pen_down", s.feedback_requires_pen_down);
  s.feedback.edge_hysteresis_m =
      r.get("drawing.edge_hysteresis_m", s.feedback.edge_hysteresis_m, util::non_negative());
  s.feedback.min_switch_interval_s = r.get("drawing.min_switch_interval_s",
                                           s.feedback.min_switch_interval_s, util::non_negative());
  auto& d = s.drawing;
  d.start_threshold_m =
      r.get("drawing.start_threshold_m", d.start_threshold_m, util::non_negative());
  d.start_radius_m = r.get("drawing.start_radius_m", d.start_radius_m, util::positive());
  d.end_radius_m = r.get("drawing.end_radius_m", d.end_radius_m, util::positive());
  d.immobile_radius_m = r.get("drawing.immobile_radius_m", d.immobile_radius_m, util::positive());
  d.immobile_s = r.get("drawing.immobile_s", d.immobile_s, util::non_negative());
  d.min_coverage = r.get("drawing.min_coverage", d.min_coverage, util::in_range(0, 1));
  s.reaching.sphere_radius_m =
      r.get("reaching.sphere_radius_m", s.reaching.sphere_radius_m, util::in_range(0.001, 0.2));
  s.reaching.dwell_s = r.get("reaching.dwell_s", s.reaching.dwell_s, util::in_range(0, 60));
  c.display.width_px = r.get("display.width_px", c.display.width_px);
  c.display.height_px = r.get("display.height_px", c.display.height_px);
  // Above 16384 px (twice an 8K screen) it is a typo: 100000 px wide allocated 0.4 GB per frame.
  if (c.display.width_px < 64 || c.display.height_px < 64 || c.display.width_px > 16384 ||
      c.display.height_px > 16384)
    throw util::ConfigError(file + ": display.width_px / height_px must be in 64..16384");
  c.display.px_per_m = r.get("display.px_per_m", c.display.px_per_m, util::positive());
  c.display.show_status = r.get("display.show_status", c.display.show_status);
  c.fullscreen = r.get("display.fullscreen", c.fullscreen);
  c.vsync = r.get("display.vsync", c.vsync);
  c.display_index = r.get("display.monitor", c.display_index);
  c.display.text_mm = r.get("display.text_mm", c.display.text_mm, util::positive());
  c.display.title_mm = r.get("display.title_mm", c.display.title_mm, util::positive());
  c.output_dir = path_key("output.dir", c.output_dir);
  c.video = r.get("output.video", c.video);
  c.snapshots = r.get("output.snapshots", c.snapshots);
  c.video_fps = r.get("output.video_fps", c.video_fps, util::positive());
  c.video_scale = r.get("output.video_scale", c.video_scale, util::in_range(0.05, 1.0));
  c.mocap_source_id = r.get("mocap.source_id", c.mocap_source_id);
  c.mocap_stale_s = r.get("mocap.stale_s", c.mocap_stale_s, util::positive());
  c.calibration_points = path_key("calibration.points_file", c.calibration_points);
  c.calibration.max_rms_m =
      r.get("calibration.max_rms_m", c.calibration.max_rms_m, util::positive());
  c.calibration.min_points = static_cast<size_t>(
      r.get<int>("calibration.min_points", static_cast<int>(c.calibration.min_points)));
  c.calibration.min_spread_m =
      r.get("calibration.min_spread_m", c.calibration.min_spread_m, util::positive());
  c.heartbeat_period_s = r.get("heartbeat_period_s", c.heartbeat_period_s, util::positive());
  c.log_level = r.get("log_level", c.log_level);
  // At start-up, not at the first trial of a session (after the other keys: their errors say
  // more about a file copied away from its relative paths).
  for (const auto& [key, dir] : {std::pair<const char*, std::string>{"paths_dir", s.paths_dir},
                                 {"layouts_dir", s.layouts_dir}})
    if (!std::filesystem::is_directory(dir))
      throw util::ConfigError(file + ": key '" + key + "': '" + dir + "' is not a directory");
  return c;
}

}  // namespace ceac::task
