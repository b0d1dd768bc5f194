#include "sim/body.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ceac::sim {

const char* to_string(ArmCondition arm) {
  return arm == ArmCondition::kNatural ? "natural" : "prosthesis";
}

Segments segments_for_stature(double stature_m, const AnthropometricRatios& r) {
  if (!std::isfinite(stature_m) || stature_m < 1.40 || stature_m > 2.20) {
    std::ostringstream out;
    out << "stature_m = " << stature_m << " is outside the anthropometric tables (1.40-2.20 m)";
    throw std::invalid_argument(out.str());
  }
  Segments s;
  s.stature_m = stature_m;
  s.hip_height_m = r.hip_height * stature_m;
  s.trunk_m = (r.shoulder_height - r.hip_height) * stature_m;
  s.shoulder_offset_m = 0.5 * r.shoulder_width * stature_m;
  s.upper_arm_m = r.upper_arm * stature_m;
  s.forearm_m = r.forearm * stature_m;
  s.hand_m = r.hand * stature_m;
  s.elbow_height_m = r.elbow_height * stature_m;
  return s;
}

namespace {
Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }
}  // namespace

Body::Body(Segments segments, ArmCondition arm, ArmGeometry geometry)
    : segments_(segments), arm_(arm), geometry_(geometry) {}

Eigen::Matrix3d Body::trunk_rotation(const JointVector& q) const {
  // Flexion tilts the long axis (+Z) towards +Y: a rotation of -phi about X.
  return rot_x(-q[kTrunkFlexion]) * rot_z(q[kTrunkRotation]);
}

Eigen::Vector3d Body::shoulder(const JointVector& q) const {
  const Eigen::Vector3d hip(0.0, 0.0, segments_.hip_height_m);
  return hip +
         trunk_rotation(q) * Eigen::Vector3d(segments_.shoulder_offset_m, 0.0, segments_.trunk_m);
}

namespace {
// Upper-arm frame: hanging along -Z of the trunk; the plane of elevation turns outwards (+X) with
// beta, flexion raises the arm forward within that plane.
Eigen::Matrix3d upper_arm_rotation(const Eigen::Matrix3d& trunk, const JointVector& q) {
  return trunk * rot_z(-q[kShoulderAbduction]) * rot_x(q[kShoulderFlexion]);
}
}  // namespace

Eigen::Vector3d Body::elbow(const JointVector& q) const {
  const Eigen::Matrix3d ua = upper_arm_rotation(trunk_rotation(q), q);
  return shoulder(q) + ua * Eigen::Vector3d(0.0, 0.0, -segments_.upper_arm_m);
}

Eigen::Vector3d Body::pen(const JointVector& q) const {
  const Eigen::Matrix3d ua = upper_arm_rotation(trunk_rotation(q), q);
  const Eigen::Vector3d e = shoulder(q) + ua * Eigen::Vector3d(0.0, 0.0, -segments_.upper_arm_m);
  // Flexion turns the forearm (-Z of its frame) towards the front; -Y of the forearm frame is its
  // ventral side, where the pen points (down when the forearm is horizontal).
  const Eigen::Matrix3d fa = ua * rot_x(q[kElbow]);
  if (arm_ == ArmCondition::kNatural) {
    const double along = segments_.forearm_m + geometry_.pen_along_hand_fraction * segments_.hand_m;
    return e + fa * Eigen::Vector3d(0.0, -geometry_.pen_length_m, -along);
  }
  // Prosthesis: the E-TWO hinge shares the natural elbow's axis; theta is its flexion.
  return e + fa * Eigen::Vector3d(0.0, -geometry_.prosthetic_pen_length_m,
                                  -geometry_.prosthetic_forearm_m);
}

Eigen::Matrix<double, 3, kJointCount> Body::jacobian(const JointVector& q) const {
  Eigen::Matrix<double, 3, kJointCount> j;
  constexpr double h = 1e-6;
  for (int i = 0; i < kJointCount; ++i) {
    JointVector a = q, b = q;
    a[i] += h;
    b[i] -= h;
    j.col(i) = (pen(a) - pen(b)) / (2.0 * h);
  }
  return j;
}

std::optional<JointVector> solve_start_posture(const Body& body, JointVector q) {
  const double target_z = body.table_height_m();
  // Newton on shoulder flexion alone: the other joints are the chosen comfortable posture.
  for (int it = 0; it < 50; ++it) {
    const double z = body.pen(q).z() - target_z;
    if (std::fabs(z) < 1e-7) return q;
    const double dz = body.jacobian(q)(2, kShoulderFlexion);
    if (std::fabs(dz) < 1e-6) return std::nullopt;
    q[kShoulderFlexion] -= std::clamp(z / dz, -0.2, 0.2);
    if (q[kShoulderFlexion] < rad(-40) || q[kShoulderFlexion] > rad(150)) return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace ceac::sim
