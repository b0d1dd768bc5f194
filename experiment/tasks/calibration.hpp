#pragma once
// Screen calibration: the operator touches known screen points with the pen; a rigid transform
// motion-capture frame -> screen frame is fitted (Eigen::umeyama, no scaling: both frames are in
// metres, a scale other than 1 would hide a wrong point). A bad fit is refused.
#include <Eigen/Geometry>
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

}  // namespace ceac::tasks
