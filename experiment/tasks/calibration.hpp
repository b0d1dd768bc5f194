#pragma once
// Screen calibration: the operator touches known screen points with the pen; a rigid transform
// motion-capture frame -> screen frame is fitted (Eigen::umeyama, no scaling: both frames are in
// metres, a scale other than 1 would hide a wrong point). A bad fit is refused.
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ceac::tasks {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalibrationPoint {
  Eigen::Vector2d screen_m{0, 0};    ///< known point on the screen (m, screen frame, z = 0)
  Eigen::Vector3d mocap_m{0, 0, 0};  ///< pen tip measured there (m, motion-capture frame)
};

struct CalibrationOptions {
  size_t min_points = 4;       ///< fewer touched points are refused (3 fix a rigid transform)
  double max_rms_m = 0.003;    ///< refuse a fit whose RMS residual exceeds this (m)
  double min_spread_m = 0.05;  ///< RMS spread of the points along their minor axis (m);
                               ///< below it they are (nearly) collinear and the fit is refused
};

struct Calibration {
  Eigen::Isometry3d mocap_to_screen = Eigen::Isometry3d::Identity();
  double rms_residual_m = 0.0;  ///< RMS distance fitted -> known point (m)
  double max_residual_m = 0.0;  ///< worst point (m)
  size_t points = 0;

  /// A motion-capture position in the screen frame (x, y on the screen, z off it).
  Eigen::Vector3d apply(const Eigen::Vector3d& mocap_m) const { return mocap_to_screen * mocap_m; }
};

/// Fits and checks; throws CalibrationError with the reason (too few points, collinear points,
/// RMS residual above the limit; the message gives the figures).
Calibration fit_calibration(const std::vector<CalibrationPoint>& points,
                            const CalibrationOptions& options = {});

/// CSV columns screen_x,screen_y,mocap_x,mocap_y,mocap_z (m); errors with file:line:col.
std::vector<CalibrationPoint> load_calibration_points(const std::string& file);

/// The calibration screen's known points (m, screen frame): a 3 x 2 grid 60 x 30 cm, which fits
/// the lab's 0.93 x 0.52 m screen with the rulers.
std::vector<Eigen::Vector2d> default_calibration_targets();

struct CalibrationProcedureConfig {
  std::vector<Eigen::Vector2d> targets_m = default_calibration_targets();
  double hold_s = 1.0;            ///< the pen held still this long on a target takes the point (s)
  double still_radius_m = 0.002;  ///< "still": within this of where the hold began (m)
  double min_move_m = 0.03;       ///< the pen must move this far from the last point first (m)
};

/// The guided screen-mocap calibration: the screen shows one target at a time; the operator
/// holds the pen tip on it; a hold of hold_s takes the mean mocap position as the point and the
/// next target is shown. Raw (uncalibrated) pen samples in. Pure logic.
class CalibrationProcedure {
 public:
  explicit CalibrationProcedure(CalibrationProcedureConfig config = {});
  /// One raw pen sample; true when it completed a point.
  bool update(int64_t t_ns, const Eigen::Vector3d& mocap_m, bool valid);
  size_t active() const { return points_.size(); }  ///< index of the target to touch
  bool complete() const { return points_.size() >= config_.targets_m.size(); }
  double hold_progress() const { return progress_; }  ///< 0..1 of the current hold
  const std::vector<CalibrationPoint>& points() const { return points_; }
  const CalibrationProcedureConfig& config() const { return config_; }
  /// What the operator should do now, one line.
  std::string instruction() const;

 private:
  CalibrationProcedureConfig config_;
  std::vector<CalibrationPoint> points_;
  bool have_anchor_ = false, armed_ = true;
  Eigen::Vector3d anchor_{0, 0, 0}, sum_{0, 0, 0};
  int64_t anchor_ns_ = 0;
  size_t n_ = 0;
  double progress_ = 0.0;
};

/// Name of the calibration record in a session folder (the residual, for the session's data).
inline constexpr const char* kCalibrationRecordFile = "screen_calibration.json";
/// Name of the touched points in a session folder (loadable as calibration.points_file).
inline constexpr const char* kCalibrationPointsFile = "screen_calibration_points.csv";

/// Writes <dir>/screen_calibration_points.csv and <dir>/screen_calibration.json: accepted,
/// points, rms_residual_m, max_residual_m (of the fit, also when refused: null if it could not be
/// fitted), reason. Returns the JSON file's path; throws std::runtime_error if it cannot write.
std::string write_calibration_record(const std::string& dir,
                                     const std::vector<CalibrationPoint>& points,
                                     const CalibrationOptions& options);

}  // namespace ceac::tasks
