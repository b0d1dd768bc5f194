#include "kinematics/trunk_angle.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ceac::kinematics {

namespace {
constexpr double kRadToDeg = 57.295779513082320876798154814105;

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }
}  // namespace

std::optional<AxesProblem> check_axes(const WorldAxes& axes) {
  if (!finite(axes.up) || axes.up.norm() < 1e-9)
    return AxesProblem{"up", "up axis must be a finite non-zero vector"};
  if (axes.forward_from_tracker) {
    if (!finite(axes.tracker_forward) || axes.tracker_forward.norm() < 1e-9)
      return AxesProblem{"tracker_forward",
                         "tracker forward axis must be a finite non-zero vector"};
    return std::nullopt;  // the world forward axis is not used
  }
  if (!finite(axes.forward) || axes.forward.norm() < 1e-9)
    return AxesProblem{"forward", "forward axis must be a finite non-zero vector"};
  const double c = std::fabs(axes.up.normalized().dot(axes.forward.normalized()));
  if (c > 0.99) return AxesProblem{"forward", "up and forward axes must not be parallel"};
  return std::nullopt;
}

std::optional<std::string> validate(const WorldAxes& axes) {
  if (auto problem = check_axes(axes)) return problem->message;
  return std::nullopt;
}

std::optional<Eigen::Vector3d> parse_vector3(const std::string& text) {
  std::istringstream in(text);
  Eigen::Vector3d v;
  char comma = 0;
  if (!(in >> v.x()) || !(in >> comma) || comma != ',' || !(in >> v.y()) || !(in >> comma) ||
      comma != ',' || !(in >> v.z()))
    return std::nullopt;
  in >> std::ws;
  if (!in.eof()) return std::nullopt;
  return v;
}

std::optional<Eigen::Quaterniond> normalised_quaternion(double w, double x, double y, double z,
                                                        double norm_tolerance) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
    return std::nullopt;
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (!(std::fabs(n - 1.0) <= norm_tolerance)) return std::nullopt;
  q.coeffs() /= n;
  return q;
}

TrunkAngleEstimator::TrunkAngleEstimator(const WorldAxes& axes) {
  if (auto error = validate(axes)) throw std::invalid_argument(*error);
  up_ = axes.up.normalized();
  forward_from_tracker_ = axes.forward_from_tracker;
  if (forward_from_tracker_) {
    tracker_forward_ = axes.tracker_forward.normalized();
    // Any horizontal axis until the first calibration sets the real one.
    const Eigen::Vector3d any = up_.unitOrthogonal();
    lateral_w_ = up_.cross(any);
  } else {
    // Forward made orthogonal to up, so a slightly tilted configuration still works.
    const Eigen::Vector3d forward = (axes.forward - axes.forward.dot(up_) * up_).normalized();
    lateral_w_ = up_.cross(forward);
  }
  spine_b_ = up_;
  lateral_b_ = lateral_w_;
}

void TrunkAngleEstimator::calibrate(const Eigen::Quaterniond& tracker_to_world) {
  // The body axes, fixed in the tracker frame: upright spine = world up, lateral = up x forward.
  const Eigen::Matrix3d world_to_tracker =
      tracker_to_world.normalized().toRotationMatrix().transpose();
  if (forward_from_tracker_) {
    // The participant's heading: where the tracker's forward axis points, made horizontal.
    const Eigen::Vector3d f = world_to_tracker.transpose() * tracker_forward_;
    const Eigen::Vector3d f_h = f - f.dot(up_) * up_;
    if (!(f_h.norm() >= kMinForwardProjection)) return;
    lateral_w_ = up_.cross(f_h.normalized());
  }
  spine_b_ = world_to_tracker * up_;
  lateral_b_ = world_to_tracker * lateral_w_;
  calibrated_ = true;
}

std::optional<double> TrunkAngleEstimator::flexion_deg(
    const Eigen::Quaterniond& tracker_to_world) const {
  if (!calibrated_) return std::nullopt;
  const Eigen::Matrix3d r = tracker_to_world.normalized().toRotationMatrix();
  const Eigen::Vector3d spine = r * spine_b_;
  const Eigen::Vector3d lateral = r * lateral_b_;
  const Eigen::Vector3d lateral_h = lateral - lateral.dot(up_) * up_;
  const double n = lateral_h.norm();
  if (n < 1e-3) return std::nullopt;  // body lying on its side: flexion undefined
  const Eigen::Vector3d forward = (lateral_h / n).cross(up_);
  return std::atan2(spine.dot(forward), spine.dot(up_)) * kRadToDeg;
}

}  // namespace ceac::kinematics
