// Properties of the independent verifier: collisions are caught where they begin, the
// sampling cannot tunnel through thin obstacles even at 10 m/s, the attitude from
// flatness is used (a rolled body fits a slot a level one does not), limits are exact
// and attributed to the right quantity and time, and clearances agree with an
// independent dense reference built on FCL's box primitive instead of the convex body.
#include "needle/verify/verifier.hpp"

#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <random>
#include <stdexcept>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"

namespace needle {
namespace {

// p(t) = p_c + v (t - t_c) + a (t - t_c)^2 / 2 on [0, duration].
PolynomialSegment Parabola(const Eigen::Vector3d& p_c, const Eigen::Vector3d& v,
                           const Eigen::Vector3d& a, double t_c, double duration) {
  Eigen::Matrix3Xd c(3, 3);
  c.col(0) = p_c - v * t_c + 0.5 * a * t_c * t_c;
  c.col(1) = v - a * t_c;
  c.col(2) = 0.5 * a;
  return PolynomialSegment(c, duration);
}

Trajectory Line(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity, double duration) {
  return Trajectory({Parabola(start, velocity, Eigen::Vector3d::Zero(), 0.0, duration)});
}

GroundTruthBox Box(const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                   const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  GroundTruthBox b;
  b.center = center;
  b.half_extents = half;
  b.rotation = rotation;
  return b;
}

VerifyOptions GeometryOnly() {
  VerifyOptions o;
  o.check_limits = false;
  return o;
}

const BodyShape kBody;  // the paper's cuboid: 0.35 x 0.35 x 0.075 half-lengths

TEST(VerifierTest, StraightLineThroughABoxIsCaughtWithinOneStepOfEntry) {
  GroundTruth truth;
  truth.boxes.push_back(Box({0, 0, 1}, {0.5, 0.5, 0.5}));
  const double speed = 2.0;
  const Trajectory traj = Line({-3, 0, 1}, {speed, 0, 0}, 3.0);
  const VerifyOptions options = GeometryOnly();
  const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_FALSE(r.collision_free);
  EXPECT_FALSE(r.ok());
  // The front face (x + 0.35) meets the box face x = -0.5 at p_x = -0.85.
  const double entry = (3.0 - 0.85) / speed;
  ASSERT_TRUE(r.first_collision_time_s.has_value());
  EXPECT_GE(*r.first_collision_time_s, entry - 1e-9);
  EXPECT_LE(*r.first_collision_time_s, entry + options.max_step_m / speed + 1e-9);
  // Centred inside, the shallowest way out is vertical: 0.5 + 0.075 m. EPA may understate
  // deep penetrations, never overstate them.
  EXPECT_LT(r.min_clearance_m, -0.3);
  EXPECT_GE(r.min_clearance_m, -0.575 - 1e-6);
  ASSERT_TRUE(r.min_clearance_obstacle.has_value());
  EXPECT_EQ(r.min_clearance_obstacle->kind, ObstacleRef::Kind::kBox);
}

// A 10 m/s pass beside a 0.1 m thin wall (and under a thin plate), with the body's face
// 5 mm clear or 5 mm into it: fixed-time sampling at 0.1 s would jump 1 m per sample.
TEST(VerifierTest, FastPassAtFiveMillimetresIsSafeAndAtMinusFiveIsCaught) {
  const double gap = 0.005;
  const VerifyOptions options = GeometryOnly();
  const Trajectory traj = Line({-4, 0, 1}, {10, 0, 0}, 0.8);
  struct Case {
    Eigen::Vector3d face_normal;  // from the body towards the obstacle
    double body_half;             // body half-extent along it
  };
  for (const Case& c : {Case{Eigen::Vector3d::UnitY(), 0.35}, Case{-Eigen::Vector3d::UnitY(), 0.35},
                        Case{Eigen::Vector3d::UnitZ(), 0.075}}) {
    for (const double signed_gap : {gap, -gap}) {
      // Obstacle 0.1 m thick along x, its face signed_gap beyond the body's face.
      const Eigen::Vector3d half = Eigen::Vector3d(0.05, 0.5, 0.5);
      const Eigen::Vector3d center = Eigen::Vector3d(0, 0, 1) +
                                     (c.body_half + signed_gap + 0.5) * c.face_normal;
      GroundTruth truth;
      truth.boxes.push_back(Box(center, half));
      const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
      ASSERT_EQ(r.status, Status::kSuccess) << r.message;
      EXPECT_EQ(r.collision_free, signed_gap > 0) << c.face_normal.transpose();
      EXPECT_NEAR(r.min_clearance_m, signed_gap, 0.002) << c.face_normal.transpose();
      EXPECT_NEAR(r.min_clearance_position.x(), 0.0, 0.35 + 0.05 + 1e-6);
    }
  }
}

// Constant lateral acceleration a_y gives a pure roll atan(a_y / g) (paper sec. 2.1).
// At 60 deg the body's y-extent is 2 (0.35 cos + 0.075 sin) = 0.48 m: it passes a 0.62 m
// slot that the 0.70 m level body cannot.
TEST(VerifierTest, RolledBodyPassesASlotNarrowerThanItsSpan) {
  const double roll = std::numbers::pi / 3.0;
  const double a_y = kGravity * std::tan(roll);
  const double y_c = 0.2;
  const double slot_width = 0.62;
  // At 10 m/s the body spends 0.08 s in the 0.1 m wall; the parabola drifts 0.5 a_y
  // (0.04 s)^2 = 14 mm outward there, so the slot is centred half of that outward.
  const double slot_center = y_c + 0.007;
  GroundTruth truth;
  truth.boxes.push_back(Box({0, slot_center - 0.5 * slot_width - 1.0, 1.5}, {0.05, 1.0, 2.0}));
  truth.boxes.push_back(Box({0, slot_center + 0.5 * slot_width + 1.0, 1.5}, {0.05, 1.0, 2.0}));
  const Eigen::Vector3d p_c(0, y_c, 1.5);
  const Eigen::Vector3d v(10, 0, 0);

  const Trajectory rolled({Parabola(p_c, v, {0, a_y, 0}, 0.5, 1.0)});
  const VerifyResult r = VerifyTrajectory(rolled, kBody, truth, GeometryOnly());
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_TRUE(r.collision_free) << r.min_clearance_m;
  EXPECT_GT(r.min_clearance_m, 0.01);
  EXPECT_NEAR(r.max_tilt_rad, roll, 1e-9);

  const Trajectory level({Parabola(p_c, v, Eigen::Vector3d::Zero(), 0.5, 1.0)});
  const VerifyResult r0 = VerifyTrajectory(level, kBody, truth, GeometryOnly());
  EXPECT_FALSE(r0.collision_free);
  EXPECT_NEAR(r0.min_clearance_m, -(0.35 - 0.5 * slot_width) - 0.007, 0.002);
}

TEST(VerifierTest, CylinderAndRotatedBoxClearancesMatchGeometry) {
  const VerifyOptions options = GeometryOnly();
  const Trajectory traj = Line({-3, 0, 1}, {3, 0, 0}, 2.0);
  {  // Side face y = 0.35 against a vertical cylinder of radius 0.2 at y = 0.6.
    GroundTruth truth;
    truth.cylinders.push_back({Eigen::Vector2d(0.0, 0.6), 0.0, 0.2, 3.0});
    const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
    EXPECT_TRUE(r.collision_free);
    EXPECT_GE(r.min_clearance_m, 0.05 - 1e-6);
    EXPECT_LE(r.min_clearance_m, 0.05 + options.max_step_m);
    ASSERT_TRUE(r.min_clearance_obstacle.has_value());
    EXPECT_EQ(r.min_clearance_obstacle->kind, ObstacleRef::Kind::kCylinder);
  }
  {  // Over a short cylinder: base 0, height 0.8; the body bottom is at 1 - 0.075.
    GroundTruth truth;
    truth.cylinders.push_back({Eigen::Vector2d(0.0, 0.0), 0.0, 0.3, 0.8});
    const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
    EXPECT_TRUE(r.collision_free);
    EXPECT_GE(r.min_clearance_m, 0.125 - 1e-6);
    EXPECT_LE(r.min_clearance_m, 0.125 + options.max_step_m);
  }
  {  // A box turned 45 deg about z points its edge at the body: 0.2 sqrt(2) from centre.
    GroundTruth truth;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    truth.boxes.push_back(Box({0, 0.7, 1}, {0.2, 0.2, 1.0}, R));
    const double expected = 0.7 - 0.2 * std::sqrt(2.0) - 0.35;
    const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
    EXPECT_TRUE(r.collision_free);
    EXPECT_GE(r.min_clearance_m, expected - 1e-6);
    EXPECT_LE(r.min_clearance_m, expected + options.max_step_m);
    // Unrotated, the same box's face is at 0.5: clearance 0.15.
    truth.boxes[0].rotation = Eigen::Matrix3d::Identity();
    const VerifyResult r2 = VerifyTrajectory(traj, kBody, truth, options);
    EXPECT_GE(r2.min_clearance_m, 0.15 - 1e-6);
    EXPECT_LE(r2.min_clearance_m, 0.15 + options.max_step_m);
  }
}

// From rest along the diagonal, the heading yaw jumps from its 0 fallback to 45 deg at
// heading_min_speed_mps: the jump is bracketed and counted, both sides checked.
TEST(VerifierTest, YawSwitchAtHeadingSpeedIsCountedAsDiscontinuity) {
  GroundTruth truth;
  truth.boxes.push_back(Box({3, 0, 1}, {0.2, 0.2, 0.2}));
  const Eigen::Vector3d a = Eigen::Vector3d(1, 1, 0).normalized();
  const Trajectory traj({Parabola({0, 0, 1}, Eigen::Vector3d::Zero(), a, 0.0, 1.0)});
  VerifyResult r = VerifyTrajectory(traj, kBody, truth, GeometryOnly());
  EXPECT_GE(r.attitude_discontinuities, 1u);
  EXPECT_TRUE(r.collision_free);
  VerifyOptions fixed = GeometryOnly();
  fixed.yaw_follows_heading = false;
  r = VerifyTrajectory(traj, kBody, truth, fixed);
  EXPECT_EQ(r.attitude_discontinuities, 0u);
}

TEST(VerifierTest, RequiredClearanceIsEnforced) {
  GroundTruth truth;
  truth.cylinders.push_back({Eigen::Vector2d(0.0, 0.6), 0.0, 0.2, 3.0});
  VerifyOptions options = GeometryOnly();
  options.min_clearance_required_m = 0.1;
  const VerifyResult r = VerifyTrajectory(Line({-3, 0, 1}, {3, 0, 0}, 2.0), kBody, truth, options);
  EXPECT_TRUE(r.collision_free);
  EXPECT_FALSE(r.clearance_ok);
  EXPECT_FALSE(r.ok());
  options.min_clearance_required_m = 0.04;
  EXPECT_TRUE(VerifyTrajectory(Line({-3, 0, 1}, {3, 0, 0}, 2.0), kBody, truth, options).ok());
}

// Two parabolas meeting at t = 1 s with accelerations (2, 0, 0) and (-1, 3, 0): a step of
// |(-3, 3, 0)| = 3 sqrt 2 there; a C2 join reports none.
TEST(VerifierTest, AccelerationStepAtAJunctionIsReported) {
  const Eigen::Vector3d a1(2, 0, 0), a2(-1, 3, 0);
  const PolynomialSegment first = Parabola({0, 0, 1}, {1, 0, 0}, a1, 0.0, 1.0);
  const PolynomialSegment second =
      Parabola(first.Evaluate(1.0), first.Evaluate(1.0, 1), a2, 0.0, 0.5);
  const VerifyResult r = VerifyTrajectory(Trajectory({first, second}), kBody, GroundTruth(), GeometryOnly());
  EXPECT_NEAR(r.max_acceleration_jump_mps2, 3.0 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(r.max_acceleration_jump_time_s, 1.0, 1e-12);
  const PolynomialSegment smooth =
      Parabola(first.Evaluate(1.0), first.Evaluate(1.0, 1), a1, 0.0, 0.5);
  EXPECT_NEAR(VerifyTrajectory(Trajectory({first, smooth}), kBody, GroundTruth(), GeometryOnly())
                  .max_acceleration_jump_mps2,
              0.0, 1e-9);
}

// Segment 2 has v_x = 4 + 16 t - 8 t^2: peak 12 m/s at its t = 1 (global 2 s), and
// |a_x| = 16 at its ends.
TEST(VerifierTest, LimitViolationsNameQuantityAndTime) {
  Eigen::Matrix3Xd c1 = Eigen::Matrix3Xd::Zero(3, 2);
  c1.col(0) = Eigen::Vector3d(0, 0, 1);
  c1.col(1) = Eigen::Vector3d(4, 0, 0);
  Eigen::Matrix3Xd c2 = Eigen::Matrix3Xd::Zero(3, 4);
  c2.col(0) = Eigen::Vector3d(4, 0, 1);
  c2(0, 1) = 4.0;
  c2(0, 2) = 8.0;
  c2(0, 3) = -8.0 / 3.0;
  const Trajectory traj({PolynomialSegment(c1, 1.0), PolynomialSegment(c2, 2.0)});
  const VerifyResult r = VerifyTrajectory(traj, kBody, GroundTruth{}, VerifyOptions{});
  ASSERT_EQ(r.status, Status::kSuccess);
  EXPECT_TRUE(r.collision_free);
  EXPECT_FALSE(r.limits_ok);
  ASSERT_EQ(r.violations.size(), 2u);
  EXPECT_EQ(r.violations[0].quantity, "velocity");
  EXPECT_NEAR(r.violations[0].time_s, 2.0, 1e-7);
  EXPECT_NEAR(r.violations[0].value, 12.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.violations[0].limit, 10.0);
  EXPECT_EQ(r.violations[1].quantity, "acceleration");
  EXPECT_TRUE(std::abs(r.violations[1].time_s - 1.0) < 1e-9 ||
              std::abs(r.violations[1].time_s - 3.0) < 1e-9);
  EXPECT_NEAR(r.violations[1].value, 16.0, 1e-9);
  EXPECT_NEAR(r.max_speed_mps, 12.0, 1e-9);
  EXPECT_NEAR(r.max_acc_mps2, 16.0, 1e-9);
  EXPECT_NEAR(r.max_tilt_rad, std::atan2(16.0, kGravity), 1e-9);
  EXPECT_TRUE(std::isinf(r.min_clearance_m));  // no obstacles
}

bool HasViolation(const VerifyResult& r, const std::string& quantity) {
  return std::any_of(r.violations.begin(), r.violations.end(),
                     [&](const LimitViolation& v) { return v.quantity == quantity; });
}

TEST(VerifierTest, ThrustTiltAndJerkLimits) {
  GroundTruth truth;  // an obstacle nearby so the attitude sampling runs too
  truth.boxes.push_back(Box({0, 3, 1}, {0.5, 0.5, 0.5}));
  {  // Free fall: zero thrust, flatness singular. A violation, never NaN.
    const Trajectory fall({Parabola({0, 0, 5}, {1, 0, 0}, {0, 0, -kGravity}, 0.0, 1.0)});
    const VerifyResult r = VerifyTrajectory(fall, kBody, truth, VerifyOptions{});
    ASSERT_EQ(r.status, Status::kSuccess);
    EXPECT_TRUE(HasViolation(r, "thrust_min"));
    EXPECT_NEAR(r.min_thrust_acc_mps2, 0.0, 1e-9);
    EXPECT_TRUE(std::isfinite(r.max_tilt_rad));
    EXPECT_TRUE(std::isfinite(r.min_clearance_m));
    EXPECT_TRUE(r.collision_free);
  }
  {  // Strong climb: |a + g e3| = 34.81 > 30 (and a_z = 25 > 10 per axis).
    const Trajectory climb({Parabola({0, 0, 1}, {0, 0, 0}, {0, 0, 25}, 0.0, 0.5)});
    const VerifyResult r = VerifyTrajectory(climb, kBody, truth, VerifyOptions{});
    EXPECT_TRUE(HasViolation(r, "thrust_max"));
    EXPECT_TRUE(HasViolation(r, "acceleration"));
    EXPECT_FALSE(HasViolation(r, "thrust_min"));
    EXPECT_NEAR(r.max_thrust_acc_mps2, 25 + kGravity, 1e-9);
  }
  {  // a_x = 8: tilt atan(8 / g) = 0.684 rad against a 0.5 rad limit.
    VerifyOptions options;
    options.limits.max_tilt_rad = 0.5;
    const Trajectory lean({Parabola({0, 0, 1}, {0, 0, 0}, {8, 0, 0}, 0.0, 1.0)});
    const VerifyResult r = VerifyTrajectory(lean, kBody, truth, options);
    ASSERT_EQ(r.violations.size(), 1u);
    EXPECT_EQ(r.violations[0].quantity, "tilt");
    EXPECT_NEAR(r.violations[0].value, std::atan2(8.0, kGravity), 1e-9);
    options.limits.max_tilt_rad = 0.7;
    EXPECT_TRUE(VerifyTrajectory(lean, kBody, truth, options).limits_ok);
  }
  {  // Jerk 100 > 60 along y from rest: peak at the start, value exact.
    Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 4);
    c.col(0) = Eigen::Vector3d(0, 0, 1);
    c(1, 3) = 100.0 / 6.0;
    const Trajectory jerky({PolynomialSegment(c, 0.2)});
    const VerifyResult r = VerifyTrajectory(jerky, kBody, truth, VerifyOptions{});
    ASSERT_TRUE(HasViolation(r, "jerk"));
    EXPECT_NEAR(r.max_jerk_mps3, 100.0, 1e-9);
  }
}

TEST(VerifierTest, ViolationsAreCappedPerQuantity) {
  Trajectory traj;
  for (int i = 0; i < 20; ++i) {
    traj.Append(Parabola({12.0 * i, 0, 1}, {12, 0, 0}, Eigen::Vector3d::Zero(), 0.0, 1.0));
  }
  VerifyOptions options;
  options.max_violations_per_quantity = 3;
  const VerifyResult r = VerifyTrajectory(traj, kBody, GroundTruth{}, options);
  EXPECT_FALSE(r.limits_ok);
  ASSERT_EQ(r.violations.size(), 3u);
  EXPECT_NEAR(r.violations[2].time_s, 2.0, 1e-9);  // first segment peaks at its start
}

TEST(VerifierTest, BadInputsGiveClearAnswers) {
  EXPECT_THROW(VerifyTrajectory(Trajectory{}, kBody, GroundTruth{}, VerifyOptions{}),
               std::invalid_argument);
  const Trajectory traj = Line({0, 0, 1}, {1, 0, 0}, 1.0);
  VerifyOptions options;
  options.max_step_m = 0.0;
  VerifyResult r = VerifyTrajectory(traj, kBody, GroundTruth{}, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message.find("max_step_m"), std::string::npos) << r.message;
  options = VerifyOptions{};
  options.limits.max_velocity_mps = -1.0;
  r = VerifyTrajectory(traj, kBody, GroundTruth{}, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("limits.max_velocity_mps"), std::string::npos) << r.message;
  options = VerifyOptions{};
  options.max_violations_per_quantity = 0;
  EXPECT_NE(VerifyOptions{}.Validate(), options.Validate());
  EXPECT_THROW(GroundTruthFromCloud({}, 0.0), std::invalid_argument);
  // FCL squares coordinates: a point beyond +-1e9 m is refused, not handed to it.
  EXPECT_THROW(GroundTruthFromCloud({Eigen::Vector3d(2e154, 0, 0)}, 0.1), std::invalid_argument);
  EXPECT_THROW(GroundTruthFromCloud({Eigen::Vector3d(0, -1.1e9, 0)}, 0.1), std::invalid_argument);
}

// Duplicated points make no extra boxes, and a far point does not disturb the verdict.
TEST(VerifierTest, CloudGroundTruthDeduplicatesPoints) {
  std::vector<Eigen::Vector3d> cloud;
  for (int copy = 0; copy < 50; ++copy) {
    for (int k = 0; k < 20; ++k) cloud.emplace_back(1.05, 0.05, 0.05 + 0.1 * k);
  }
  const GroundTruth truth = GroundTruthFromCloud(cloud, 0.1);
  ASSERT_EQ(truth.boxes.size(), 1u);
  EXPECT_NEAR(truth.boxes[0].half_extents.z(), 1.0, 1e-6);
  EXPECT_NEAR(truth.boxes[0].center.z(), 1.0, 1e-12);
}

// A solid 1.0 x 0.6 x 2.0 box as 1200 voxels of 0.1 m agrees with the box itself.
TEST(VerifierTest, CloudGroundTruthAgreesWithEquivalentBox) {
  const double res = 0.1;
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 20; ++k) cloud.emplace_back(-0.45 + res * i, -0.25 + res * j, 0.05 + res * k);
    }
  }
  const GroundTruth voxels = GroundTruthFromCloud(cloud, res);
  ASSERT_EQ(voxels.boxes.size(), 1u);  // a solid's voxels merge into one box
  GroundTruth box;
  box.boxes.push_back(Box({0, 0, 1}, {0.5, 0.3, 1.0}));
  const VerifyOptions options = GeometryOnly();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::uniform_real_distribution<double> offset(-1.2, 1.2);
  std::uniform_real_distribution<double> height(0.3, 1.7);
  int collisions = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const double th = angle(rng);
    const Eigen::Vector3d dir(std::cos(th), std::sin(th), 0.0);
    const Eigen::Vector3d side(-dir.y(), dir.x(), 0.0);
    const Eigen::Vector3d start = -3.0 * dir + offset(rng) * side + Eigen::Vector3d(0, 0, height(rng));
    const Trajectory traj = Line(start, 3.0 * dir, 2.0);
    const VerifyResult rv = VerifyTrajectory(traj, kBody, voxels, options);
    const VerifyResult rb = VerifyTrajectory(traj, kBody, box, options);
    EXPECT_EQ(rv.collision_free, rb.collision_free) << trial;
    if (rb.collision_free) {
      EXPECT_NEAR(rv.min_clearance_m, rb.min_clearance_m, options.max_step_m + 1e-6) << trial;
    }
    collisions += rb.collision_free ? 0 : 1;
  }
  EXPECT_GT(collisions, 2);   // the trials exercise both verdicts
  EXPECT_LT(collisions, 18);
}

// Independent reference: uniform dense sampling, the body as an fcl::Box (not the convex
// hull), attitude from AttitudeFromFlatOutput. With the reference's own sampling gap
// Delta (largest vertex displacement between its samples): ref - Delta <= m <= ref + step.
TEST(VerifierTest, AgreesWithDenseBoxBodyReferenceOnRandomTrajectories) {
  std::mt19937 rng(2026);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const VerifyOptions options = GeometryOnly();
  const Eigen::Vector3d he = kBody.half_extents();
  auto body_box = std::make_shared<fcl::Boxd>(2.0 * he);
  int clear = 0;
  int colliding = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Trajectory traj;
    // Two quintic segments joined with continuous p, v, a (so the attitude is continuous).
    State start;
    start.position = Eigen::Vector3d(0, 0, 1.5);
    start.velocity = Eigen::Vector3d(2.0 + n01(rng), 2.0 * n01(rng), 0.3 * n01(rng));
    for (int s = 0; s < 2; ++s) {
      Eigen::Matrix3Xd c(3, 6);
      c.col(0) = start.position;
      c.col(1) = start.velocity;
      c.col(2) = 0.5 * start.acceleration;
      for (int k = 3; k < 6; ++k) c.col(k) = Eigen::Vector3d(n01(rng), n01(rng), 0.3 * n01(rng));
      traj.Append(PolynomialSegment(c, 1.0));
      start = traj.StateAt(traj.duration());
    }
    GroundTruth truth;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d q = traj.Evaluate(traj.duration() * u01(rng));
      const Eigen::Vector3d dir = Eigen::Vector3d(n01(rng), n01(rng), 0.2 * n01(rng)).normalized();
      const Eigen::Vector3d half(0.05 + 0.2 * u01(rng), 0.05 + 0.2 * u01(rng), 0.1 + 0.4 * u01(rng));
      const Eigen::Matrix3d R = Eigen::AngleAxisd(3.0 * n01(rng), Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized()).toRotationMatrix();
      if (i % 2 == 0) {
        truth.boxes.push_back(Box(q + (0.9 + 1.2 * u01(rng)) * dir, half, R));
      } else {
        const Eigen::Vector3d c = q + (0.9 + 1.2 * u01(rng)) * dir;
        truth.cylinders.push_back({c.head<2>(), c.z() - 1.0, half.x(), 2.0});
      }
    }
    const VerifyResult r = VerifyTrajectory(traj, kBody, truth, options);
    ASSERT_EQ(r.status, Status::kSuccess);

    std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
    for (const auto& b : truth.boxes) {
      obstacles.push_back(std::make_unique<fcl::CollisionObjectd>(
          std::make_shared<fcl::Boxd>(2.0 * b.half_extents), b.rotation, b.center));
    }
    for (const auto& cyl : truth.cylinders) {
      obstacles.push_back(std::make_unique<fcl::CollisionObjectd>(
          std::make_shared<fcl::Cylinderd>(cyl.radius, cyl.height), Eigen::Matrix3d::Identity(),
          Eigen::Vector3d(cyl.center_xy.x(), cyl.center_xy.y(), cyl.base_z + 0.5 * cyl.height)));
    }
    // Distance from FCL's own GJK (libccd's is wrong for face-aligned boxes, FCL #508);
    // penetration depth from libccd's EPA.
    fcl::DistanceRequestd request;
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::CollisionRequestd penetration_request;
    penetration_request.enable_contact = true;
    penetration_request.gjk_solver_type = fcl::GST_INDEP;
    const int n = 3000;
    double ref = std::numeric_limits<double>::infinity();
    double gap = 0.0;
    Eigen::Matrix3d prev_R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d prev_p = Eigen::Vector3d::Zero();
    for (int i = 0; i <= n; ++i) {
      const double t = traj.duration() * i / n;
      const State st = traj.StateAt(t);
      const HeadingYaw yaw = YawFollowingHeading(st.velocity, st.acceleration, 0.0);
      const auto R = AttitudeFromFlatOutput(st.acceleration, yaw.yaw);
      ASSERT_TRUE(R.has_value());
      if (i > 0) {
        for (const auto& v : kBody.vertices()) {
          gap = std::max(gap, ((*R - prev_R) * v + st.position - prev_p).norm());
        }
      }
      prev_R = *R;
      prev_p = st.position;
      fcl::CollisionObjectd body(body_box, *R, st.position);
      for (const auto& o : obstacles) {
        fcl::DistanceResultd result;
        fcl::distance(&body, o.get(), request, result);
        if (result.min_distance < 0.0) {
          fcl::CollisionResultd contact;
          fcl::collide(&body, o.get(), penetration_request, contact);
          result.min_distance = 0.0;
          for (std::size_t k = 0; k < contact.numContacts(); ++k) {
            result.min_distance = std::min(result.min_distance, -std::abs(contact.getContact(k).penetration_depth));
          }
        }
        ref = std::min(ref, result.min_distance);
      }
    }
    if (ref > options.max_step_m) {
      EXPECT_GE(r.min_clearance_m, ref - gap - 1e-6) << trial;
      EXPECT_LE(r.min_clearance_m, ref + options.max_step_m + 1e-6) << trial;
      EXPECT_TRUE(r.collision_free);
      ++clear;
    } else if (ref < -(gap + options.max_step_m)) {
      EXPECT_FALSE(r.collision_free) << trial;
      ++colliding;
    }
  }
  EXPECT_GE(clear, 6);  // both verdicts are exercised
  EXPECT_GE(colliding, 3);
}

// ---------------------------------------------------------------------------------------
// Speed figures (not assertions; run with --gtest_also_run_disabled_tests). A forest of
// 150 pillars and boxes around a 5 s weaving trajectory, and the same forest as ~1e5
// voxels of 0.1 m.
struct Forest {
  Trajectory trajectory;
  GroundTruth truth;
};

Forest MakeForest() {
  Forest f;
  Eigen::Vector3d p(0, 0, 1.5);
  for (int s = 0; s < 5; ++s) {  // 1 s segments: v_x = 4 m/s, weaving in y and z
    Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 6);
    c.col(0) = p;
    c.col(1) = Eigen::Vector3d(4.0, 0.0, 0.0);
    c.col(2) = Eigen::Vector3d(0.0, (s % 2 == 0 ? 3.0 : -3.0), 0.0);
    c.col(3) = Eigen::Vector3d(0.0, (s % 2 == 0 ? -2.0 : 2.0), 0.2);
    c.col(4) = Eigen::Vector3d(0.0, 0.0, -0.2);
    f.trajectory.Append(PolynomialSegment(c, 1.0));
    p = f.trajectory.Evaluate(f.trajectory.duration());
  }
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(-2.0, 22.0), y(-6.0, 6.0), u(0.0, 1.0);
  while (f.truth.boxes.size() + f.truth.cylinders.size() < 150) {
    const Eigen::Vector3d c(x(rng), y(rng), 1.5);
    double nearest = 1e9;
    for (int i = 0; i <= 200; ++i) {
      const Eigen::Vector3d q = f.trajectory.Evaluate(f.trajectory.duration() * i / 200.0);
      nearest = std::min(nearest, (q - c).head<2>().norm());
    }
    if (nearest < 1.0) continue;  // keep the flight path clear
    if (u(rng) < 0.5) {
      f.truth.cylinders.push_back({c.head<2>(), 0.0, 0.15 + 0.15 * u(rng), 3.0});
    } else {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      f.truth.boxes.push_back(Box(c, {0.2, 0.2, 1.5}, R));
    }
  }
  return f;
}

std::vector<Eigen::Vector3d> Voxelize(const GroundTruth& truth, double res) {
  std::vector<Eigen::Vector3d> cloud;
  auto inside_box = [](const GroundTruthBox& b, const Eigen::Vector3d& q) {
    return ((b.rotation.transpose() * (q - b.center)).cwiseAbs() - b.half_extents).maxCoeff() <= 0.0;
  };
  for (const auto& b : truth.boxes) {
    const double r = b.half_extents.norm();
    for (double qx = std::floor((b.center.x() - r) / res) * res + 0.5 * res; qx < b.center.x() + r; qx += res)
      for (double qy = std::floor((b.center.y() - r) / res) * res + 0.5 * res; qy < b.center.y() + r; qy += res)
        for (double qz = 0.5 * res; qz < 3.0; qz += res)
          if (inside_box(b, {qx, qy, qz})) cloud.emplace_back(qx, qy, qz);
  }
  for (const auto& c : truth.cylinders) {
    for (double qx = std::floor((c.center_xy.x() - c.radius) / res) * res + 0.5 * res; qx < c.center_xy.x() + c.radius; qx += res)
      for (double qy = std::floor((c.center_xy.y() - c.radius) / res) * res + 0.5 * res; qy < c.center_xy.y() + c.radius; qy += res)
        for (double qz = 0.5 * res; qz < c.height; qz += res)
          if ((Eigen::Vector2d(qx, qy) - c.center_xy).norm() <= c.radius) cloud.emplace_back(qx, qy, qz);
  }
  return cloud;
}

// Process CPU time, ms: the machine running the tests is shared, so wall time (time_ms)
// overstates the cost under load.
// The voxel world of a cloud contains the primitives it was sampled from, so the clearance
// against it can only be smaller (up to the sampling accuracy max_step_m).
TEST(VerifierVoxels, VoxelWorldIsConservative) {
  const Forest forest = MakeForest();
  const VerifyOptions options;
  const VerifyResult exact = VerifyTrajectory(forest.trajectory, kBody, forest.truth, options);
  const GroundTruth voxels = GroundTruthFromCloud(Voxelize(forest.truth, 0.1), 0.1);
  const VerifyResult voxel = VerifyTrajectory(forest.trajectory, kBody, voxels, options);
  ASSERT_EQ(exact.status, Status::kSuccess);
  ASSERT_EQ(voxel.status, Status::kSuccess);
  EXPECT_LE(voxel.min_clearance_m, exact.min_clearance_m + options.max_step_m);
  EXPECT_GT(voxel.samples, 0u);
}

}  // namespace
}  // namespace needle
