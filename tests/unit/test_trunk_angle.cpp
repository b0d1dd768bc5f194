// Trunk flexion from the tracker orientation: the properties the controller relies on.
#include <gtest/gtest.h>

#include <cmath>

#include "kinematics/trunk_angle.hpp"

using ceac::kinematics::TrunkAngleEstimator;
using ceac::kinematics::WorldAxes;
using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A tracker mounted at some arbitrary orientation on the back.
Quaterniond mount() { return Quaterniond(AngleAxisd(0.4, Vector3d(0.3, 0.8, -0.2).normalized())); }

struct Body {
  Vector3d up{0, 1, 0}, forward{0, 0, -1};
  Vector3d lateral() const { return up.cross(forward); }  // mediolateral axis
  // Orientation after flexion f, twist about vertical w, lateral bend b (deg), applied to the
  // upright body: flexion about the lateral axis, bend about forward, then twist about vertical.
  Quaterniond pose(double f, double w = 0, double b = 0) const {
    const Quaterniond flex(AngleAxisd(f * kDeg, lateral()));  // + f leans forward
    const Quaterniond bend(AngleAxisd(b * kDeg, forward));
    const Quaterniond twist(AngleAxisd(w * kDeg, up));
    return twist * bend * flex * mount();
  }
};
}  // namespace

TEST(TrunkAngle, PureFlexionIsRecoveredExactly) {
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(body.pose(0));
  for (double f : {-30.0, -5.0, 0.0, 2.0, 10.0, 45.0, 80.0})
    EXPECT_NEAR(*est.flexion_deg(body.pose(f)), f, 1e-9) << f;
}

TEST(TrunkAngle, ForwardLeanIsPositive) {
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(body.pose(0));
  // Spine tilting toward -z (OpenVR forward) is forward flexion.
  const Vector3d spine_world = (body.pose(20) * mount().inverse()) * Vector3d(0, 1, 0);
  EXPECT_LT(spine_world.z(), 0.0);
  EXPECT_GT(*est.flexion_deg(body.pose(20)), 0.0);
}

TEST(TrunkAngle, TwistAboutTheVerticalLeavesPhiUnchanged) {
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(body.pose(0));
  for (double w : {-90.0, -20.0, 35.0, 170.0}) {
    EXPECT_NEAR(*est.flexion_deg(body.pose(0, w)), 0.0, 1e-9);
    EXPECT_NEAR(*est.flexion_deg(body.pose(25, w)), 25.0, 1e-9);
  }
}

TEST(TrunkAngle, LateralBendingLeavesPhiNearlyUnchanged) {
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(body.pose(0));
  EXPECT_NEAR(*est.flexion_deg(body.pose(0, 0, 15)), 0.0, 1e-9);
  EXPECT_NEAR(*est.flexion_deg(body.pose(20, 0, 10)), 20.0, 1.0);
}

TEST(TrunkAngle, QAndMinusQGiveTheSameAngle) {
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(body.pose(0));
  Quaterniond q = body.pose(17, 30, 5);
  Quaterniond neg(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR(*est.flexion_deg(q), *est.flexion_deg(neg), 1e-12);
}

TEST(TrunkAngle, SlightlyNonUnitQuaternionsAreNormalisedDegenerateOnesRefused) {
  using ceac::kinematics::normalised_quaternion;
  Quaterniond q = Body().pose(12);
  auto scaled = normalised_quaternion(1.02 * q.w(), 1.02 * q.x(), 1.02 * q.y(), 1.02 * q.z());
  ASSERT_TRUE(scaled);
  EXPECT_NEAR(scaled->norm(), 1.0, 1e-12);
  TrunkAngleEstimator est;
  est.calibrate(Body().pose(0));
  EXPECT_NEAR(*est.flexion_deg(*scaled), 12.0, 1e-9);
  EXPECT_FALSE(normalised_quaternion(0, 0, 0, 0));
  EXPECT_FALSE(normalised_quaternion(2, 0, 0, 0));
  EXPECT_FALSE(normalised_quaternion(NAN, 0, 0, 1));
  EXPECT_FALSE(normalised_quaternion(INFINITY, 0, 0, 1));
}

TEST(TrunkAngle, ConfigurableWorldAxes) {
  // A z-up world (e.g. a motion-capture convention) with +x forward.
  WorldAxes axes;
  axes.up = Vector3d(0, 0, 1);
  axes.forward = Vector3d(1, 0, 0);
  Body body;
  body.up = axes.up;
  body.forward = axes.forward;
  TrunkAngleEstimator est(axes);
  est.calibrate(body.pose(0));
  EXPECT_NEAR(*est.flexion_deg(body.pose(33, 40)), 33.0, 1e-9);
  WorldAxes bad;
  bad.forward = bad.up;
  EXPECT_THROW(TrunkAngleEstimator{bad}, std::invalid_argument);
}

TEST(TrunkAngle, UndefinedBeforeCalibration) {
  TrunkAngleEstimator est;
  EXPECT_FALSE(est.flexion_deg(Quaterniond::Identity()));
}

TEST(TrunkAngle, ParseVector) {
  auto v = ceac::kinematics::parse_vector3("0, 1,0");
  ASSERT_TRUE(v);
  EXPECT_EQ(*v, Vector3d(0, 1, 0));
  EXPECT_FALSE(ceac::kinematics::parse_vector3("0,1"));
  EXPECT_FALSE(ceac::kinematics::parse_vector3("0,1,2,3"));
  EXPECT_FALSE(ceac::kinematics::parse_vector3("a,b,c"));
}

namespace {
// The participant turned by heading_deg about the vertical (whole body, calibration included),
// leaning forward by f in their own facing direction.
Quaterniond turned(const Body& body, double heading_deg, double f) {
  return Quaterniond(AngleAxisd(heading_deg * kDeg, body.up)) * body.pose(f);
}
// axes.forward: auto, with the tracker axis that points forward as this tracker is mounted.
WorldAxes auto_forward() {
  WorldAxes axes;
  axes.forward_from_tracker = true;
  axes.tracker_forward = mount().inverse() * Vector3d(0, 0, -1);
  return axes;
}
}  // namespace

TEST(TrunkAngle, AConfiguredForwardAxisMisreadsAParticipantFacingElsewhere) {
  // The finding: calibrated facing 90 deg away from axes.forward, a 20 deg lean reads ~0.
  Body body;
  TrunkAngleEstimator est;
  est.calibrate(turned(body, 90, 0));
  EXPECT_NEAR(*est.flexion_deg(turned(body, 90, 20)), 0.0, 1.0);
}

TEST(TrunkAngle, AutoForwardReadsTheSameLeanWhicheverWayTheParticipantFaces) {
  Body body;
  for (double heading : {0.0, 90.0, 180.0, -90.0, 37.0}) {
    TrunkAngleEstimator est(auto_forward());
    est.calibrate(turned(body, heading, 0));
    ASSERT_TRUE(est.calibrated()) << heading;
    for (double f : {-15.0, 0.0, 5.0, 20.0, 45.0})
      EXPECT_NEAR(*est.flexion_deg(turned(body, heading, f)), f, 1e-9) << heading << " " << f;
    // Twist and lateral bending behave as with a configured axis.
    const Quaterniond twisted =
        Quaterniond(AngleAxisd(heading * kDeg, body.up)) * body.pose(20, 35);
    EXPECT_NEAR(*est.flexion_deg(twisted), 20.0, 1e-9) << heading;
  }
}

TEST(TrunkAngle, AutoForwardUsesTheHorizontalProjectionOfTheTrackerAxis) {
  // A tracker whose forward axis tilts 30 deg towards the floor still gives the heading.
  Body body;
  WorldAxes axes = auto_forward();
  const Vector3d lateral_in_tracker = mount().inverse() * body.lateral();
  axes.tracker_forward = AngleAxisd(-30 * kDeg, lateral_in_tracker) * axes.tracker_forward;
  TrunkAngleEstimator est(axes);
  est.calibrate(turned(body, 90, 0));
  EXPECT_NEAR(*est.flexion_deg(turned(body, 90, 20)), 20.0, 1e-9);
  // A forward axis along the spine has no horizontal projection: calibration refused.
  WorldAxes vertical = auto_forward();
  vertical.tracker_forward = mount().inverse() * body.up;
  TrunkAngleEstimator refused(vertical);
  refused.calibrate(turned(body, 90, 0));
  EXPECT_FALSE(refused.calibrated());
  EXPECT_FALSE(refused.flexion_deg(turned(body, 90, 20)));
  WorldAxes bad = auto_forward();
  bad.tracker_forward = Vector3d(0, 0, 0);
  EXPECT_TRUE(ceac::kinematics::validate(bad));
  EXPECT_THROW(TrunkAngleEstimator{bad}, std::invalid_argument);
}
