// Flatness maps against numerical differentiation along random polynomial trajectories.
#include "needle/core/flatness.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "needle/core/constants.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {
namespace {

// Random quintic with moderate coefficients, so that thrust stays well above zero.
PolynomialSegment RandomQuintic(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd c(3, 6);
  for (int k = 0; k < 6; ++k)
    for (int i = 0; i < 3; ++i) c(i, k) = u(rng) * (k < 2 ? 2.0 : 1.5);
  return PolynomialSegment(c, 1.0);
}

double RandomYawPoly(double t, const Eigen::Vector4d& y, int derivative) {
  if (derivative == 0) return y(0) + y(1) * t + y(2) * t * t + y(3) * t * t * t;
  return y(1) + 2 * y(2) * t + 3 * y(3) * t * t;
}

TEST(Flatness, RotationIsOrthonormalWithZAlongThrust) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng) * 0.5);
    const double yaw = u(rng);
    const auto R = AttitudeFromFlatOutput(a, yaw);
    ASSERT_TRUE(R.has_value());
    EXPECT_LT((R->transpose() * *R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R->determinant(), 1.0, 1e-12);
    const Eigen::Vector3d thrust = a + kGravity * Eigen::Vector3d::UnitZ();
    EXPECT_LT((R->col(2) - thrust.normalized()).norm(), 1e-12);
    // x_b lies in the vertical plane of the heading: y_b is orthogonal to x_c.
    EXPECT_NEAR(R->col(1).dot(Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0)), 0.0, 1e-12);
  }
}

TEST(Flatness, MatchesExplicitFormulasOfSection21) {
  // Eq. 6 and the explicit x_b of sec. 2.1.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d acc(u(rng), u(rng), u(rng) * 0.5);
    const double psi = u(rng);
    const double ax = acc.x(), ay = acc.y(), az = acc.z() + kGravity;
    const double s = std::sin(psi), c = std::cos(psi);
    const double n1 = std::sqrt(ax * ax + ay * ay + az * az);
    const double n2 = std::sqrt(az * az + (ax * s - ay * c) * (ax * s - ay * c));
    const Eigen::Vector3d yb = Eigen::Vector3d(-az * s, az * c, ax * s - ay * c) / n2;
    const Eigen::Vector3d xb = Eigen::Vector3d(az * az * c + ay * ay * c - ax * ay * s,
                                               az * az * s + ax * ax * s - ax * ay * c,
                                               -az * (ax * c + ay * s)) /
                               (n1 * n2);
    const auto R = AttitudeFromFlatOutput(acc, psi);
    ASSERT_TRUE(R.has_value());
    EXPECT_LT((R->col(1) - yb).norm(), 1e-12);
    EXPECT_LT((R->col(0) - xb).norm(), 1e-12);
  }
}

TEST(Flatness, BodyRatesMatchNumericalDerivativeOfRotation) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-5;
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const PolynomialSegment p = RandomQuintic(rng);
    const Eigen::Vector4d yaw_poly(3 * u(rng), 2 * u(rng), u(rng), u(rng));
    for (double t = 0.1; t < 0.95; t += 0.2) {
      auto flat_at = [&](double time) {
        FlatOutput f;
        f.acceleration = p.Evaluate(time, 2);
        f.jerk = p.Evaluate(time, 3);
        f.yaw = RandomYawPoly(time, yaw_poly, 0);
        f.yaw_rate = RandomYawPoly(time, yaw_poly, 1);
        return f;
      };
      const FlatState now = ComputeFlatState(flat_at(t));
      const FlatState plus = ComputeFlatState(flat_at(t + h));
      const FlatState minus = ComputeFlatState(flat_at(t - h));
      ASSERT_EQ(now.status, FlatnessStatus::kOk);
      const Eigen::Matrix3d R_dot = (plus.rotation - minus.rotation) / (2 * h);
      const Eigen::Matrix3d skew = now.rotation.transpose() * R_dot;
      const Eigen::Vector3d numeric(skew(2, 1), skew(0, 2), skew(1, 0));
      EXPECT_LT((now.body_rates - numeric).norm(), 1e-6 * (1.0 + numeric.norm()))
          << "analytic " << now.body_rates.transpose() << " numeric " << numeric.transpose();
      EXPECT_NEAR(now.thrust_acc, (flat_at(t).acceleration + kGravity * Eigen::Vector3d::UnitZ()).norm(),
                  1e-12);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1000);
}

// The paper's Eq. 33 omega_z, kept here only to show that it disagrees with the
// attitude construction of sec. 2.1 (the inconsistency the implementation corrects).
TEST(Flatness, PaperEquation33OmegaZDisagreesWithSection21Attitude) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-5;
  double worst_paper_error = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const PolynomialSegment p = RandomQuintic(rng);
    const Eigen::Vector4d yaw_poly(3 * u(rng), 2 * u(rng), u(rng), u(rng));
    const double t = 0.5;
    auto rotation_at = [&](double time) {
      return *AttitudeFromFlatOutput(p.Evaluate(time, 2), RandomYawPoly(time, yaw_poly, 0));
    };
    const Eigen::Matrix3d R = rotation_at(t);
    const Eigen::Matrix3d skew = R.transpose() * (rotation_at(t + h) - rotation_at(t - h)) / (2 * h);
    const double numeric_wz = skew(1, 0);
    const double psi = RandomYawPoly(t, yaw_poly, 0), psi_dot = RandomYawPoly(t, yaw_poly, 1);
    const Eigen::Vector3d xc(std::cos(psi), std::sin(psi), 0), yc(-std::sin(psi), std::cos(psi), 0);
    const Eigen::Vector3d a = p.Evaluate(t, 2) + kGravity * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d j = p.Evaluate(t, 3);
    const double c = a.norm();
    const double paper_wz = (c * psi_dot * xc.dot(R.col(0)) + yc.dot(R.col(2)) * R.col(0).dot(j)) /
                            (c * yc.cross(R.col(2)).norm());
    worst_paper_error = std::max(worst_paper_error, std::abs(paper_wz - numeric_wz));
  }
  EXPECT_GT(worst_paper_error, 1e-2);
}

TEST(Flatness, SingularitiesAreReportedNotNaN) {
  FlatOutput free_fall;
  free_fall.acceleration = Eigen::Vector3d(0, 0, -kGravity);
  const FlatState s = ComputeFlatState(free_fall);
  EXPECT_EQ(s.status, FlatnessStatus::kThrustSingular);
  EXPECT_TRUE(s.rotation.allFinite());
  EXPECT_TRUE(s.body_rates.allFinite());
  EXPECT_FALSE(AttitudeFromFlatOutput(free_fall.acceleration, 0.0).has_value());

  // Thrust along the heading x_c = e_x: yaw undefined.
  FlatOutput sideways;
  sideways.acceleration = Eigen::Vector3d(5.0, 0.0, -kGravity);
  sideways.yaw = 0.0;
  EXPECT_EQ(ComputeFlatState(sideways).status, FlatnessStatus::kHeadingSingular);
}

TEST(Flatness, HeadingYawAndRate) {
  const HeadingYaw h = YawFollowingHeading({1.0, 1.0, 0.0}, {0.0, 1.0, 0.0}, 0.3);
  EXPECT_NEAR(h.yaw, M_PI / 4, 1e-12);
  // d/dt atan2(vy, vx) numerically.
  const double dt = 1e-6;
  const double yaw_next = std::atan2(1.0 + dt, 1.0);
  EXPECT_NEAR(h.yaw_rate, (yaw_next - h.yaw) / dt, 1e-5);
  const HeadingYaw slow = YawFollowingHeading({0.01, 0.0, 1.0}, {1.0, 0.0, 0.0}, 0.3);
  EXPECT_EQ(slow.yaw, 0.3);
  EXPECT_EQ(slow.yaw_rate, 0.0);
}

TEST(Flatness, TiltAngle) {
  const auto R = AttitudeFromFlatOutput(Eigen::Vector3d(kGravity, 0, 0), M_PI / 2);
  ASSERT_TRUE(R.has_value());
  EXPECT_NEAR(TiltAngle(*R), M_PI / 4, 1e-12);
}

}  // namespace
}  // namespace needle
