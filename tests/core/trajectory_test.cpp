#include "needle/core/trajectory.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "needle/core/body_shape.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/core/vehicle_limits.hpp"

namespace needle {
namespace {

TEST(PolynomialSegment, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int degree : {1, 3, 5, 7}) {
    Eigen::Matrix3Xd c(3, degree + 1);
    for (int k = 0; k <= degree; ++k) c.col(k) = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const PolynomialSegment seg(c, 1.5);
    const double h = 1e-6;
    for (int d = 0; d < 3; ++d) {
      const Eigen::Vector3d numeric = (seg.Evaluate(0.7 + h, d) - seg.Evaluate(0.7 - h, d)) / (2 * h);
      EXPECT_LT((numeric - seg.Evaluate(0.7, d + 1)).norm(), 1e-5) << "degree " << degree;
    }
  }
}

TEST(PolynomialSegment, JerkCostMatchesQuadrature) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::Matrix3Xd c(3, 6);
  for (int k = 0; k < 6; ++k) c.col(k) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const PolynomialSegment seg(c, 1.3);
  const int n = 20000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) * seg.duration() / n;
    sum += seg.Evaluate(t, 3).squaredNorm() * seg.duration() / n;
  }
  EXPECT_NEAR(seg.JerkCost(), sum, 1e-6 * sum);
}

TEST(PolynomialSegment, ConstantInputMatchesIntegration) {
  State s;
  s.position = {1, 2, 3};
  s.velocity = {0.5, -1, 0.2};
  s.acceleration = {1, 0, -2};
  const Eigen::Vector3d jerk(3, -6, 1);
  const auto seg = PolynomialSegment::FromConstantInput(s, jerk, 3, 0.2);
  // Euler integration of the triple integrator with a tiny step.
  Eigen::Vector3d p = s.position, v = s.velocity, a = s.acceleration;
  const int n = 200000;
  const double dt = 0.2 / n;
  for (int i = 0; i < n; ++i) {
    p += v * dt + 0.5 * a * dt * dt + jerk * dt * dt * dt / 6;
    v += a * dt + 0.5 * jerk * dt * dt;
    a += jerk * dt;
  }
  EXPECT_LT((seg.Evaluate(0.2, 0) - p).norm(), 1e-9);
  EXPECT_LT((seg.Evaluate(0.2, 1) - v).norm(), 1e-9);
  EXPECT_LT((seg.Evaluate(0.2, 2) - a).norm(), 1e-9);
  EXPECT_LT((seg.Evaluate(0.1, 3) - jerk).norm(), 1e-12);
  const auto acc_seg = PolynomialSegment::FromConstantInput(s, jerk, 2, 0.2);
  EXPECT_LT((acc_seg.Evaluate(0.1, 2) - jerk).norm(), 1e-12);
}

TEST(PolynomialSegment, PartIsTheSameMotion) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coefficient(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix3Xd c(3, 6);
    for (int i = 0; i < c.size(); ++i) c.data()[i] = coefficient(rng);
    PolynomialSegment segment(c, 1.5, SegmentType::kAttitudeAware, 4);
    segment.set_yaw(Eigen::Vector4d(0.3, -0.2, 0.5, 0.1));
    const double t0 = 0.2 + 0.01 * trial, t1 = 1.4;
    const PolynomialSegment part = segment.Part(t0, t1);
    EXPECT_DOUBLE_EQ(part.duration(), t1 - t0);
    EXPECT_EQ(part.type(), SegmentType::kAttitudeAware);
    EXPECT_EQ(part.corridor_index(), std::optional<std::size_t>(4));
    for (double s : {0.0, 0.3, 0.7, t1 - t0}) {
      for (int d = 0; d <= 3; ++d) EXPECT_NEAR(part.Yaw(s, d), segment.Yaw(t0 + s, d), 1e-9);
      for (int d = 0; d <= 5; ++d) {
        EXPECT_LT((part.Evaluate(s, d) - segment.Evaluate(t0 + s, d)).norm(), 1e-9 * (1.0 + segment.Evaluate(t0 + s, d).norm()));
      }
    }
  }
  const PolynomialSegment segment(Eigen::Matrix3Xd::Ones(3, 2), 1.0);
  EXPECT_THROW(segment.Part(0.5, 0.5), std::invalid_argument);
  EXPECT_THROW(segment.Part(-0.1, 0.5), std::invalid_argument);
  EXPECT_THROW(segment.Part(0.2, 1.1), std::invalid_argument);
}

TEST(PolynomialSegment, HermiteYawMeetsItsEnds) {
  for (double T : {0.05, 0.3, 2.0}) {
    PolynomialSegment segment(Eigen::Matrix3Xd::Zero(3, 2), T);
    segment.set_yaw(PolynomialSegment::HermiteYaw(0.4, -1.0, 1.1, 2.5, T));
    EXPECT_NEAR(segment.Yaw(0.0), 0.4, 1e-12);
    EXPECT_NEAR(segment.Yaw(0.0, 1), -1.0, 1e-12);
    EXPECT_NEAR(segment.Yaw(T), 1.1, 1e-9);
    EXPECT_NEAR(segment.Yaw(T, 1), 2.5, 1e-9);
  }
}

TEST(PolynomialSegment, RejectsBadInput) {
  EXPECT_THROW(PolynomialSegment(Eigen::Matrix3Xd::Zero(3, 2), 0.0), std::invalid_argument);
  EXPECT_THROW(PolynomialSegment(Eigen::Matrix3Xd::Zero(3, 2), -1.0), std::invalid_argument);
  EXPECT_THROW(PolynomialSegment(Eigen::Matrix3Xd::Zero(3, 0), 1.0), std::invalid_argument);
  Eigen::Matrix3Xd nan = Eigen::Matrix3Xd::Zero(3, 2);
  nan(0, 0) = std::nan("");
  EXPECT_THROW(PolynomialSegment(nan, 1.0), std::invalid_argument);
}

TEST(Trajectory, LocateAndJunctions) {
  State s;
  Trajectory traj;
  traj.Append(PolynomialSegment::FromConstantInput(s, {1, 0, 0}, 2, 1.0));
  s = traj.segment(0).StateAt(1.0);
  traj.Append(PolynomialSegment::FromConstantInput(s, {-1, 0, 0}, 2, 1.0, SegmentType::kAttitudeAware));
  EXPECT_DOUBLE_EQ(traj.duration(), 2.0);
  EXPECT_EQ(traj.Locate(1.5).segment_index, 1u);
  EXPECT_NEAR(traj.Locate(1.5).local_time, 0.5, 1e-12);
  EXPECT_NEAR(traj.Evaluate(2.0).x(), 1.0, 1e-12);
  EXPECT_NEAR(traj.MaxJunctionJump(0), 0.0, 1e-12);
  EXPECT_NEAR(traj.MaxJunctionJump(1), 0.0, 1e-12);
  EXPECT_NEAR(traj.MaxJunctionJump(2), 2.0, 1e-12);
  EXPECT_EQ(traj.segment(1).type(), SegmentType::kAttitudeAware);
}

TEST(HPolytope, NormalisesRowsAndMeasuresClearance) {
  HPolytope::Matrix A(2, 3);
  A << 2, 0, 0, 0, -3, 0;
  Eigen::VectorXd b(2);
  b << 2, 3;
  const HPolytope poly(A, b);
  EXPECT_NEAR(poly.A().row(0).norm(), 1.0, 1e-15);
  EXPECT_NEAR(poly.b()(0), 1.0, 1e-15);
  EXPECT_TRUE(poly.Contains({0.5, 0, 0}));
  EXPECT_FALSE(poly.Contains({0.5, 0, 0}, 0.6));
  EXPECT_NEAR(poly.FaceClearance({0.5, 0, 0}), 0.5, 1e-15);
  const HPolytope box = HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3)));
  EXPECT_NEAR(box.FaceClearance({0.5, 1, 1.5}), 0.5, 1e-15);
  EXPECT_FALSE(box.Contains({1.1, 1, 1}));
  HPolytope::Matrix zero = HPolytope::Matrix::Zero(1, 3);
  EXPECT_THROW(HPolytope(zero, Eigen::VectorXd::Ones(1)), std::invalid_argument);
}

TEST(BodyShape, DefaultCuboid) {
  const BodyShape body;
  EXPECT_EQ(body.vertices().size(), 8u);
  EXPECT_NEAR(body.bounding_radius(), std::sqrt(0.35 * 0.35 * 2 + 0.075 * 0.075), 1e-12);
  EXPECT_THROW(BodyShape::Cuboid(0.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_TRUE(body.is_centred_cuboid());
  EXPECT_DOUBLE_EQ(body.inner_radius(), 0.075);  // the half-thickness
  // A cuboid off the origin, or a tetrahedron, gets the lower bound 0.
  std::vector<Eigen::Vector3d> shifted = body.vertices();
  for (auto& v : shifted) v.x() += 0.1;
  EXPECT_FALSE(BodyShape(shifted).is_centred_cuboid());
  EXPECT_EQ(BodyShape(shifted).inner_radius(), 0.0);
  const BodyShape tetrahedron({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, -1, -1}});
  EXPECT_EQ(tetrahedron.inner_radius(), 0.0);
}

TEST(VehicleLimits, Validate) {
  EXPECT_EQ(VehicleLimits{}.Validate(), "");
  VehicleLimits bad;
  bad.max_velocity_mps = 0.0;
  EXPECT_NE(bad.Validate().find("max_velocity_mps"), std::string::npos);
  bad = VehicleLimits{};
  bad.max_jerk_mps3 = std::nan("");
  EXPECT_NE(bad.Validate().find("max_jerk_mps3"), std::string::npos);
}

}  // namespace
}  // namespace needle
