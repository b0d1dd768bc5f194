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
// Eigen::AngleAxisd(a, UnitX / UnitZ).toRotationMatrix() written out for the unit axis: the same
// operations on the same values (so the same bits, signed zeros included: tested), without the
// products by the axis' zeros (the simulation evaluates about fifty of these per step).
Eigen::Matrix3d rot_x(double a) {
  const double s = std::sin(a), c = std::cos(a);
  Eigen::Matrix3d r;
  r << (1.0 - c) + c, 0.0, 0.0, 0.0, 0.0 + c, 0.0 - s, 0.0, 0.0 + s, 0.0 + c;
  return r;
}
Eigen::Matrix3d rot_z(double a) {
  const double s = std::sin(a), c = std::cos(a);
  Eigen::Matrix3d r;
  r << 0.0 + c, 0.0 - s, 0.0, 0.0 + s, 0.0 + c, 0.0, 0.0, 0.0, (1.0 - c) + c;
  return r;
}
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
  const Eigen::Matrix3d trunk = trunk_rotation(q);
  const Eigen::Matrix3d ua = upper_arm_rotation(trunk, q);
  // shoulder(q), on the trunk rotation computed once.
  const Eigen::Vector3d shoulder =
      Eigen::Vector3d(0.0, 0.0, segments_.hip_height_m) +
      trunk * Eigen::Vector3d(segments_.shoulder_offset_m, 0.0, segments_.trunk_m);
  const Eigen::Vector3d e = shoulder + ua * Eigen::Vector3d(0.0, 0.0, -segments_.upper_arm_m);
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

Eigen::Matrix<double, 3, kJointCount> Body::jacobian_reference(const JointVector& q) const {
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

namespace {
// The chain of pen() split into its stages, so that a perturbed joint re-evaluates only the
// stages after it. Every stage is the same Eigen expression, on the same values, as in pen(),
// so the result is bit-identical to jacobian_reference() (tested), at 15 instead of 70
// elementary rotations and about a third of the 3x3 products.
struct Chain {
  Eigen::Matrix3d trunk, ua;
  Eigen::Vector3d shoulder, elbow;
};
}  // namespace

Eigen::Matrix<double, 3, kJointCount> Body::jacobian(const JointVector& q) const {
  constexpr double h = 1e-6;
  const Eigen::Vector3d hip(0.0, 0.0, segments_.hip_height_m);
  const Eigen::Vector3d shoulder_local(segments_.shoulder_offset_m, 0.0, segments_.trunk_m);
  const Eigen::Vector3d upper_arm(0.0, 0.0, -segments_.upper_arm_m);
  Eigen::Vector3d tip;
  if (arm_ == ArmCondition::kNatural) {
    const double along = segments_.forearm_m + geometry_.pen_along_hand_fraction * segments_.hand_m;
    tip = Eigen::Vector3d(0.0, -geometry_.pen_length_m, -along);
  } else {
    tip = Eigen::Vector3d(0.0, -geometry_.prosthetic_pen_length_m, -geometry_.prosthetic_forearm_m);
  }
  auto with_trunk = [&](const Eigen::Matrix3d& flex, const Eigen::Matrix3d& axial, Chain& c) {
    c.trunk = flex * axial;
    c.shoulder = hip + c.trunk * shoulder_local;
  };
  auto with_arm = [&](const Eigen::Matrix3d& abd, const Eigen::Matrix3d& sflex, Chain& c) {
    c.ua = c.trunk * abd * sflex;
    c.elbow = c.shoulder + c.ua * upper_arm;
  };
  auto tip_of = [&](const Chain& c, const Eigen::Matrix3d& el) -> Eigen::Vector3d {
    const Eigen::Matrix3d fa = c.ua * el;
    return c.elbow + fa * tip;
  };
  const Eigen::Matrix3d flex = rot_x(-q[kTrunkFlexion]), axial = rot_z(q[kTrunkRotation]);
  const Eigen::Matrix3d abd = rot_z(-q[kShoulderAbduction]), sflex = rot_x(q[kShoulderFlexion]);
  const Eigen::Matrix3d el = rot_x(q[kElbow]);
  Chain base;
  with_trunk(flex, axial, base);
  with_arm(abd, sflex, base);

  Eigen::Matrix<double, 3, kJointCount> j;
  Eigen::Vector3d pen_at[2];
  for (int i = 0; i < kJointCount; ++i) {
    for (int s = 0; s < 2; ++s) {
      const double v = s == 0 ? q[i] + h : q[i] - h;  // the value pen(a) / pen(b) would see
      Chain c = base;
      switch (i) {
        case kTrunkFlexion:
          with_trunk(rot_x(-v), axial, c);
          with_arm(abd, sflex, c);
          pen_at[s] = tip_of(c, el);
          break;
        case kTrunkRotation:
          with_trunk(flex, rot_z(v), c);
          with_arm(abd, sflex, c);
          pen_at[s] = tip_of(c, el);
          break;
        case kShoulderFlexion:
          with_arm(abd, rot_x(v), c);
          pen_at[s] = tip_of(c, el);
          break;
        case kShoulderAbduction:
          with_arm(rot_z(-v), sflex, c);
          pen_at[s] = tip_of(c, el);
          break;
        default:
          pen_at[s] = tip_of(c, rot_x(v));
      }
    }
    j.col(i) = (pen_at[0] - pen_at[1]) / (2.0 * h);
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
