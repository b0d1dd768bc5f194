#pragma once
// The participant's kinematic chain, scaled by stature, with the two arm conditions of the paper.
//
// World frame W (metres): origin on the floor below the hip joint, X to the participant's right,
// Y forward (towards the drawing screen), Z up. The task frame (drawing surface) is W translated:
// x, y on the screen (x right, y away from the participant), z = height above the surface.
//
// Joints (radians inside, degrees at the edges), vector order kTrunkFlexion..kElbow:
//   trunk flexion phi (+ forward, about X at the hip), trunk rotation psi (about the trunk's long
//   axis, + to the left), shoulder flexion alpha (+ raises the arm forward from hanging down),
//   shoulder horizontal abduction beta (plane of elevation, + outwards / to the right), elbow
//   flexion theta (0 = straight). For the prosthesis, theta is the E-TWO's flexion: the natural
//   elbow is blocked inside the orthosis and plays no part in the pen position.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace ceac::sim {

enum Joint {
  kTrunkFlexion = 0,
  kTrunkRotation = 1,
  kShoulderFlexion = 2,
  kShoulderAbduction = 3,
  kElbow = 4,
  kJointCount = 5
};
using JointVector = Eigen::Matrix<double, kJointCount, 1>;

enum class ArmCondition { kNatural, kProsthesis };
const char* to_string(ArmCondition arm);

/// Segment lengths as fractions of stature (Drillis & Contini 1966, as tabulated by Winter,
/// "Biomechanics and Motor Control of Human Movement", fig. 4.1).
struct AnthropometricRatios {
  double hip_height = 0.530;       ///< greater trochanter height / H
  double shoulder_height = 0.818;  ///< acromion height / H
  double elbow_height = 0.630;     ///< elbow height standing, arm hanging / H
  double shoulder_width = 0.259;   ///< biacromial width / H
  double upper_arm = 0.186;        ///< shoulder -> elbow / H
  double forearm = 0.146;          ///< elbow -> wrist / H
  double hand = 0.108;             ///< wrist -> finger tip / H
};

/// Lengths of one participant (m).
struct Segments {
  double stature_m = 1.80;
  double hip_height_m = 0.0;
  double trunk_m = 0.0;            ///< hip joint -> shoulder joint
  double shoulder_offset_m = 0.0;  ///< half the biacromial width (right arm: +X)
  double upper_arm_m = 0.0;
  double forearm_m = 0.0;
  double hand_m = 0.0;
  double elbow_height_m = 0.0;  ///< standing upright, arm hanging
};

/// Throws std::invalid_argument outside 1.40-2.20 m (the tables are for adults).
Segments segments_for_stature(double stature_m, const AnthropometricRatios& r = {});

/// Where the pen is mounted, for both arm conditions.
struct ArmGeometry {
  // Natural arm: wrist blocked by an orthosis, the pen rigidly fixed to it.
  double pen_along_hand_fraction = 0.4;  ///< grip point along the hand, fraction of hand length
  double pen_length_m = 0.09;            ///< grip -> tip, perpendicular to the forearm (ventral)
  // Supernumerary prosthesis: E-TWO hinge at the blocked natural elbow.
  double natural_elbow_block_deg = 90.0;  ///< natural elbow flexion held by the orthosis
  double prosthetic_forearm_angle_deg =
      35.0;                               ///< prosthetic vs natural forearm at the start posture
  double prosthetic_forearm_m = 0.30;     ///< E-TWO hinge -> pen mount along the forearm
  double prosthetic_pen_length_m = 0.06;  ///< mount -> tip, perpendicular (ventral)
};

/// Joint ranges (deg) the user respects; the E-TWO has its own stops in the elbow model.
struct JointLimits {
  JointVector min_deg = (JointVector() << -25, -45, -40, -45, 0).finished();
  JointVector max_deg = (JointVector() << 60, 45, 150, 80, 145).finished();
};

/// Forward kinematics of one participant in one arm condition.
class Body {
 public:
  Body(Segments segments, ArmCondition arm, ArmGeometry geometry = {});

  /// Pen tip in W (m).
  Eigen::Vector3d pen(const JointVector& q_rad) const;
  /// Shoulder and elbow joint centres in W (for plots and the motion-capture markers).
  Eigen::Vector3d shoulder(const JointVector& q_rad) const;
  Eigen::Vector3d elbow(const JointVector& q_rad) const;
  /// Trunk orientation (trunk frame -> W): flexion then axial rotation.
  Eigen::Matrix3d trunk_rotation(const JointVector& q_rad) const;
  /// d pen / d q (3 x 5), central differences (the chain is cheap; no singular formulas).
  /// Evaluates only the part of the chain a perturbed joint changes: bit-identical to
  /// jacobian_reference(), about 4x cheaper (the simulation's hot spot).
  Eigen::Matrix<double, 3, kJointCount> jacobian(const JointVector& q_rad) const;
  /// The same central differences over ten full pen() evaluations (the code before issue 20):
  /// the reference jacobian() is tested against, and the baseline of bench_sim.
  Eigen::Matrix<double, 3, kJointCount> jacobian_reference(const JointVector& q_rad) const;

  const Segments& segments() const { return segments_; }
  ArmCondition arm() const { return arm_; }
  const ArmGeometry& geometry() const { return geometry_; }
  /// Height of the drawing table (paper: 10 cm below the elbow with the shoulder neutral).
  double table_height_m() const { return segments_.elbow_height_m - 0.10; }

 private:
  Segments segments_;
  ArmCondition arm_;
  ArmGeometry geometry_;
};

/// Start posture: trunk, shoulder and elbow as given, then shoulder flexion solved so that the pen
/// touches the table (z = table height). nullopt if no shoulder flexion in range achieves it.
std::optional<JointVector> solve_start_posture(const Body& body, JointVector q_guess_rad);

inline double deg(double rad) { return rad * 57.295779513082320876798154814105; }
inline double rad(double deg) { return deg * 0.017453292519943295769236907684886; }

}  // namespace ceac::sim
