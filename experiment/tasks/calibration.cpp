#include "tasks/calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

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

std::vector<Eigen::Vector2d> default_calibration_targets() {
  return {{-0.30, 0.15}, {0.0, 0.15}, {0.30, 0.15}, {0.30, -0.15}, {0.0, -0.15}, {-0.30, -0.15}};
}

CalibrationProcedure::CalibrationProcedure(CalibrationProcedureConfig config)
    : config_(std::move(config)) {}

bool CalibrationProcedure::update(int64_t t_ns, const Eigen::Vector3d& p, bool valid) {
  if (complete()) return false;
  if (!valid || !p.allFinite()) {
    have_anchor_ = false;
    progress_ = 0.0;
    return false;
  }
  // After a point, the pen must leave it first: one long hold is not two points.
  if (!armed_) {
    if ((p - points_.back().mocap_m).norm() < config_.min_move_m) return false;
    armed_ = true;
  }
  if (!have_anchor_ || (p - anchor_).norm() > config_.still_radius_m) {
    have_anchor_ = true;
    anchor_ = p;
    anchor_ns_ = t_ns;
    sum_.setZero();
    n_ = 0;
  }
  sum_ += p;
  ++n_;
  const double held_s = (t_ns - anchor_ns_) * 1e-9;
  progress_ = config_.hold_s > 0 ? std::clamp(held_s / config_.hold_s, 0.0, 1.0) : 1.0;
  if (held_s < config_.hold_s) return false;
  points_.push_back({config_.targets_m[points_.size()], sum_ / static_cast<double>(n_)});
  have_anchor_ = false;
  armed_ = false;
  progress_ = 0.0;
  return true;
}

std::string CalibrationProcedure::instruction() const {
  if (complete()) return "All points taken: fitting";
  char text[96];
  std::snprintf(text, sizeof text, "Touch P%zu with the pen tip and hold still for %.0f s",
                points_.size() + 1, config_.hold_s);
  return text;
}

std::string write_calibration_record(const std::string& dir,
                                     const std::vector<CalibrationPoint>& points,
                                     const CalibrationOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string csv = dir + "/" + kCalibrationPointsFile;
  {
    std::ofstream out(csv);
    out << "screen_x,screen_y,mocap_x,mocap_y,mocap_z\n";
    char row[160];
    for (const auto& p : points) {
      std::snprintf(row, sizeof row, "%.6f,%.6f,%.6f,%.6f,%.6f\n", p.screen_m.x(), p.screen_m.y(),
                    p.mocap_m.x(), p.mocap_m.y(), p.mocap_m.z());
      out << row;
    }
    if (!out) throw std::runtime_error("cannot write " + csv);
  }
  bool accepted = false;
  std::string reason;
  std::optional<Calibration> fit;
  try {
    fit = fit_calibration(points, options);
    accepted = true;
  } catch (const CalibrationError& e) {
    reason = e.what();
    // The residual of a refused fit is still worth keeping: fit again without the limit.
    CalibrationOptions loose = options;
    loose.max_rms_m = 1e9;
    try {
      fit = fit_calibration(points, loose);
    } catch (const CalibrationError&) {
    }
  }
  std::string escaped;
  for (char c : reason) {
    if (c == '"' || c == '\\') escaped += '\\';
    escaped += c;
  }
  char body[512];
  if (fit)
    std::snprintf(body, sizeof body,
                  "{\"accepted\": %s, \"points\": %zu, \"rms_residual_m\": %.6f, "
                  "\"max_residual_m\": %.6f, \"points_file\": \"%s\", \"reason\": \"",
                  accepted ? "true" : "false", points.size(), fit->rms_residual_m,
                  fit->max_residual_m, kCalibrationPointsFile);
  else
    std::snprintf(body, sizeof body,
                  "{\"accepted\": false, \"points\": %zu, \"rms_residual_m\": null, "
                  "\"max_residual_m\": null, \"points_file\": \"%s\", \"reason\": \"",
                  points.size(), kCalibrationPointsFile);
  std::string json = dir + "/" + kCalibrationRecordFile;
  std::ofstream out(json);
  out << body << escaped << "\"}\n";
  if (!out) throw std::runtime_error("cannot write " + json);
  return json;
}

}  // namespace ceac::tasks
