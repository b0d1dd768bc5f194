#pragma once
// Trunk flexion angle phi from the orientation of a tracker worn on the back.
//
// At calibration the participant stands upright, facing forward. The calibration fixes, in the
// tracker's own frame, the body's up axis (along the spine) and its mediolateral axis. Later,
//   a = current spine axis in the world, m = current mediolateral axis, projected horizontal,
//   f = m x up (the sagittal forward direction of the trunk as it is now),
//   phi = atan2(a . f, a . up)          (deg, + = forward flexion)
// A pure rotation about the mediolateral axis gives phi exactly; twist about the vertical moves m
// and f together and leaves phi unchanged; lateral bending tilts a along m, orthogonal to f.
//
// The forward direction at calibration is either a configured world axis (the participant must
// face it) or, with WorldAxes::forward_from_tracker (config `axes.forward: auto`), the tracker's
// own `tracker_forward` axis at calibration, projected on the horizontal plane: whichever way the
// participant faces, that is forward. tracker_forward is the tracker-frame axis that points the
// way the participant faces as the tracker is worn (default -z: a tracker worn with its axes as
// OpenVR's standing universe, like the simulated one).

#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace ceac::kinematics {

/// World axes of the tracking universe. Default: OpenVR standing universe (+y up, -z forward).
struct WorldAxes {
  Eigen::Vector3d up{0.0, 1.0, 0.0};
  Eigen::Vector3d forward{0.0, 0.0, -1.0};
  /// Forward taken from the tracker at calibration (heading-free); `forward` is then unused.
  bool forward_from_tracker = false;
  /// The tracker-frame axis pointing the way the participant faces (forward_from_tracker).
  Eigen::Vector3d tracker_forward{0.0, 0.0, -1.0};
};

/// Below this, the horizontal projection of the tracker's forward axis at calibration (unit
/// vector: its cosine with the horizontal plane, about 84 deg from horizontal) is too short to
/// give a heading, and the calibration is refused.
constexpr double kMinForwardProjection = 0.1;

/// What is wrong with a WorldAxes: the field ("up", "forward", "tracker_forward"; a
/// configuration's key is axes.<field>) and why.
struct AxesProblem {
  std::string field;
  std::string message;
};

/// Empty if usable (finite, non-zero, not parallel), else the field at fault and why.
std::optional<AxesProblem> check_axes(const WorldAxes& axes);

/// Empty if usable (finite, non-zero, not parallel), else why not.
std::optional<std::string> validate(const WorldAxes& axes);

/// Parses "x,y,z" into a vector; nullopt if malformed.
std::optional<Eigen::Vector3d> parse_vector3(const std::string& text);

/// A quaternion from (w, x, y, z) as delivered, normalised. nullopt if degenerate: non-finite,
/// or its norm further than `norm_tolerance` from 1 (a slightly non-unit one is normalised).
std::optional<Eigen::Quaterniond> normalised_quaternion(double w, double x, double y, double z,
                                                        double norm_tolerance = 0.05);

class TrunkAngleEstimator {
 public:
  /// Throws std::invalid_argument for unusable axes.
  explicit TrunkAngleEstimator(const WorldAxes& axes = {});

  /// Takes the current orientation (tracker -> world) as the upright, facing-forward posture.
  /// With forward_from_tracker, a tracker whose forward axis is (near) vertical cannot give a
  /// heading: the calibration is refused and calibrated() stays as it was.
  void calibrate(const Eigen::Quaterniond& tracker_to_world);
  bool calibrated() const { return calibrated_; }

  /// Flexion angle (deg, + forward). nullopt before calibration or when the mediolateral axis is
  /// (near) vertical, where flexion is undefined.
  std::optional<double> flexion_deg(const Eigen::Quaterniond& tracker_to_world) const;

 private:
  Eigen::Vector3d up_;         // world up (unit)
  Eigen::Vector3d lateral_w_;  // world mediolateral axis up x forward (unit)
  Eigen::Vector3d spine_b_;    // body up axis, in the tracker frame (set at calibration)
  Eigen::Vector3d lateral_b_;  // body mediolateral axis, in the tracker frame (set at calibration)
  bool calibrated_ = false;
  bool forward_from_tracker_ = false;
  Eigen::Vector3d tracker_forward_{0.0, 0.0, -1.0};  // unit, tracker frame
};

}  // namespace ceac::kinematics
