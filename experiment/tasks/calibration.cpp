#include "tasks/calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "tasks/geometry.hpp"
#include "util/csv.hpp"

namespace ceac::tasks {

namespace {
std::string mm(double m) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f mm", m * 1000.0);
  return buffer;
}
}  // namespace

Calibration fit_calibration(const std::vector<CalibrationPoint>& points,
                            const CalibrationOptions& options) {
  const size_t n = points.size();
  if (n < std::max<size_t>(3, options.min_points))
    throw CalibrationError("calibration refused: " + std::to_string(n) +
                           " points touched, at least " +
                           std::to_string(std::max<size_t>(3, options.min_points)) + " needed");
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (size_t i = 0; i < n; ++i) {
    src.col(i) = points[i].mocap_m;
    dst.col(i) << points[i].screen_m, 0.0;
  }
  // Collinear (or coincident) screen points leave the rotation about their line undetermined.
  const Eigen::Matrix2Xd centred = dst.topRows<2>().colwise() - dst.topRows<2>().rowwise().mean();
  const Eigen::Vector2d singular = Eigen::JacobiSVD<Eigen::Matrix2Xd>(centred).singularValues();
  const double minor_spread_m = singular(1) / std::sqrt(static_cast<double>(n));
  if (minor_spread_m < options.min_spread_m)
    throw CalibrationError(
        "calibration refused: the touched screen points are (nearly) collinear "
        "(spread across their line " +
        mm(minor_spread_m) + ", need " + mm(options.min_spread_m) +
        "); touch points spread over the screen");

  Calibration cal;
  cal.points = n;
  cal.mocap_to_screen.matrix() = Eigen::umeyama(src, dst, false);
  double sum2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double r = (cal.apply(src.col(i)) - dst.col(i)).norm();
    sum2 += r * r;
    cal.max_residual_m = std::max(cal.max_residual_m, r);
  }
  cal.rms_residual_m = std::sqrt(sum2 / static_cast<double>(n));
  if (cal.rms_residual_m > options.max_rms_m)
    throw CalibrationError("calibration refused: RMS residual " + mm(cal.rms_residual_m) +
                           " (worst point " + mm(cal.max_residual_m) + ") exceeds " +
                           mm(options.max_rms_m) + "; re-touch the points");
  return cal;
}

std::vector<CalibrationPoint> load_calibration_points(const std::string& file) {
  std::vector<CalibrationPoint> points;
  try {
    const util::CsvTable t = util::read_csv(file);
    const size_t sx = t.require("screen_x"), sy = t.require("screen_y"), mx = t.require("mocap_x"),
                 my = t.require("mocap_y"), mz = t.require("mocap_z");
    for (size_t r = 0; r < t.rows.size(); ++r) {
      CalibrationPoint p;
      p.screen_m = {t.number(r, sx), t.number(r, sy)};
      p.mocap_m = {t.number(r, mx), t.number(r, my), t.number(r, mz)};
      points.push_back(p);
    }
  } catch (const util::CsvError& e) {
    throw TaskFileError(e.what());
  }
  return points;
}

}  // namespace ceac::tasks
