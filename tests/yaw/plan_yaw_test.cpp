// The planned yaw: C1 at every junction, within the yaw-rate limit everywhere (exact maxima),
// the heading where the vehicle moves, held at rest, and kept where a check assumed it.
#include "needle/yaw/plan_yaw.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace needle {
namespace {

// A planar random walk of constant-acceleration segments from rest.
Trajectory RandomWalk(std::mt19937& rng, int segments, double duration_s) {
  std::uniform_real_distribution<double> acc(-6.0, 6.0);
  Trajectory t;
  State s;
  for (int i = 0; i < segments; ++i) {
    const Eigen::Vector3d a(acc(rng), acc(rng), 0.0);
    t.Append(PolynomialSegment::FromConstantInput(s, a, 2, duration_s));
    s = t.segment(t.size() - 1).StateAt(duration_s);
  }
  return t;
}

TEST(PlanYaw, ContinuousAndWithinTheRateLimit) {
  std::mt19937 rng(3);
  VehicleLimits limits;
  for (int trial = 0; trial < 200; ++trial) {
    const Trajectory walk = RandomWalk(rng, 30, 0.1 + 0.01 * (trial % 10));
    const YawResult r = PlanYaw(walk, 0.4, limits);
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    ASSERT_TRUE(r.trajectory.has_yaw());
    EXPECT_NEAR(r.trajectory.segment(0).Yaw(0.0), 0.4, 1e-12);
    for (std::size_t k = 0; k + 1 < r.trajectory.size(); ++k) {
      const PolynomialSegment& a = r.trajectory.segment(k);
      const PolynomialSegment& b = r.trajectory.segment(k + 1);
      EXPECT_NEAR(a.Yaw(a.duration()), b.Yaw(0.0), 1e-9) << "trial " << trial << " junction " << k;
      EXPECT_NEAR(a.Yaw(a.duration(), 1), b.Yaw(0.0, 1), 1e-9) << "trial " << trial << " junction " << k;
    }
    for (const auto& segment : r.trajectory.segments()) {
      EXPECT_LE(MaxYawRate(segment), limits.max_yaw_rate_radps + 1e-9);
    }
    EXPECT_LE(r.max_yaw_rate_radps, limits.max_yaw_rate_radps + 1e-9);
  }
}

TEST(PlanYaw, FollowsTheHeadingModuloAHalfTurn) {
  // Straight along +y at 2 m/s after a 1 s ramp: the heading pi/2 is reached and held.
  Trajectory t;
  State s;
  t.Append(PolynomialSegment::FromConstantInput(s, Eigen::Vector3d(0.0, 2.0, 0.0), 2, 1.0));
  s = t.segment(0).StateAt(1.0);
  for (int i = 0; i < 10; ++i) {
    t.Append(PolynomialSegment::FromConstantInput(s, Eigen::Vector3d::Zero(), 2, 0.2));
    s = t.segment(t.size() - 1).StateAt(0.2);
  }
  const YawResult r = PlanYaw(t, 0.0, VehicleLimits());
  ASSERT_EQ(r.status, Status::kSuccess);
  // The heading modulo pi (from 0, +-pi/2 are equally near).
  EXPECT_NEAR(std::cos(2.0 * (r.trajectory.Yaw(2.5) - std::numbers::pi / 2)), 1.0, 1e-12);
  // Backwards along -y: with the half-turn symmetry the same yaw serves.
  Trajectory back;
  State b;
  back.Append(PolynomialSegment::FromConstantInput(b, Eigen::Vector3d(0.0, -2.0, 0.0), 2, 1.0));
  b = back.segment(0).StateAt(1.0);
  for (int i = 0; i < 10; ++i) {
    back.Append(PolynomialSegment::FromConstantInput(b, Eigen::Vector3d::Zero(), 2, 0.2));
    b = back.segment(back.size() - 1).StateAt(0.2);
  }
  const YawResult rb = PlanYaw(back, std::numbers::pi / 2, VehicleLimits());
  EXPECT_NEAR(rb.trajectory.Yaw(2.5), std::numbers::pi / 2, 1e-9);
}

TEST(PlanYaw, HoldsAtRestAndKeepsCheckedYaw) {
  Trajectory t;
  t.Append(PolynomialSegment(Eigen::Matrix3Xd::Zero(3, 1), 1.0));  // hovering
  PolynomialSegment crossing = PolynomialSegment::FromConstantInput(State(), Eigen::Vector3d(1.0, 0.0, 0.0), 2, 0.5,
                                                                    SegmentType::kAttitudeAware, 0);
  crossing.set_yaw(Eigen::Vector4d(1.0 + std::numbers::pi, 0.0, 0.0, 0.0));
  t.Append(crossing);
  const YawResult r = PlanYaw(t, 1.2, VehicleLimits());
  ASSERT_EQ(r.status, Status::kSuccess);
  EXPECT_EQ(r.kept_segments, 1u);
  // Kept up to its half turn: shifted to the multiple of pi nearest the start yaw.
  EXPECT_NEAR(r.trajectory.Yaw(1.2), 1.0, 1e-12);
  EXPECT_NEAR(r.trajectory.Yaw(0.0), 1.2, 1e-12);
  EXPECT_NEAR(r.trajectory.Yaw(1.0), 1.0, 1e-12);
  // The hover is cut into knot intervals, the crossing kept whole.
  EXPECT_EQ(r.trajectory.size(), 11u);
  EXPECT_EQ(r.source_segment.back(), 1u);
}

TEST(PlanYaw, RejectsBadInput) {
  YawOptions bad;
  bad.rate_limit_fraction = 0.0;
  EXPECT_NE(bad.Validate(), "");
  Trajectory t;
  t.Append(PolynomialSegment(Eigen::Matrix3Xd::Zero(3, 1), 1.0));
  EXPECT_EQ(PlanYaw(t, 0.0, VehicleLimits(), bad).status, Status::kInvalidInput);
  EXPECT_EQ(PlanYaw(t, std::nan(""), VehicleLimits()).status, Status::kInvalidInput);
  EXPECT_EQ(PlanYaw(Trajectory(), 0.0, VehicleLimits()).status, Status::kInvalidInput);
}

}  // namespace
}  // namespace needle
