#include "needle/collision/ellipsoid_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace needle {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Distance from y to the axis-aligned ellipsoid surface by dense sampling (upper bound,
// converging from above).
double SampledDistance(const Eigen::Vector3d& y, const Eigen::Vector3d& a, int n) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const double theta = kPi * i / n;
    for (int j = 0; j < 2 * n; ++j) {
      const double phi = kPi * j / n;
      const Eigen::Vector3d x(a.x() * std::sin(theta) * std::cos(phi),
                              a.y() * std::sin(theta) * std::sin(phi), a.z() * std::cos(theta));
      best = std::min(best, (x - y).norm());
    }
  }
  return best;
}

TEST(PointClearOfEllipsoid, MatchesSampledDistanceAndIsConservative) {
  const Eigen::Vector3d axes(0.35, 0.35, 0.075);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  const double radius = 0.0866;
  int clear = 0;
  int touching = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Vector3d y(u(rng), u(rng), 0.4 * u(rng));
    const bool inside = y.cwiseQuotient(axes).squaredNorm() <= 1.0;
    const bool verdict = PointClearOfEllipsoid(y, axes, radius);
    if (inside) {
      EXPECT_FALSE(verdict);
      continue;
    }
    const double d = SampledDistance(y, axes, 200);  // >= true distance, within ~3 mm
    if (verdict) {
      ++clear;
      EXPECT_GT(d, radius) << y.transpose();  // never "clear" when it touches
    } else {
      ++touching;
      EXPECT_LT(d, radius + 0.004) << y.transpose();  // not overly conservative
    }
  }
  EXPECT_GT(clear, 60);
  EXPECT_GT(touching, 60);
}

TEST(PointClearOfEllipsoid, EnlargedAxesWouldNotBeConservative) {
  // The reason for the exact distance test: near the rim of a flat ellipsoid a point can be
  // within r of the surface but outside the ellipsoid with axes a + r.
  const Eigen::Vector3d axes(0.35, 0.35, 0.075);
  const double r = 0.0866;
  const Eigen::Vector3d y(0.30, 0.0, 0.125);
  EXPECT_GT(y.cwiseQuotient(axes + Eigen::Vector3d::Constant(r)).squaredNorm(), 1.0);
  EXPECT_FALSE(PointClearOfEllipsoid(y, axes, r));
}

TEST(EllipsoidCollisionCheck, ThinAxisLetsThePointPass) {
  // One obstacle point 0.2 m above the centre: clear for the upright flat body, hit when
  // the body rolls 90 deg about x (the 0.35 m axis becomes vertical).
  const ObstacleMap map({Eigen::Vector3d(0, 0, 0.2)},
                        Eigen::AlignedBox3d(Eigen::Vector3d(-2, -2, -2), Eigen::Vector3d(2, 2, 2)),
                        0.1);
  const Eigen::Vector3d axes(0.35, 0.35, 0.075);
  std::vector<Eigen::Vector3d> buffer;
  EXPECT_TRUE(EllipsoidCollisionCheck(map, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                                      axes, 0.0866, &buffer));
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).matrix();
  EXPECT_FALSE(EllipsoidCollisionCheck(map, Eigen::Vector3d::Zero(), roll, axes, 0.0866, &buffer));
  // With the point radius, a point 0.14 m above touches (0.075 + 0.0866 > 0.14).
  const ObstacleMap near({Eigen::Vector3d(0, 0, 0.14)}, map.bounds(), 0.1);
  EXPECT_TRUE(EllipsoidCollisionCheck(near, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                                      axes, 0.0, &buffer));
  EXPECT_FALSE(EllipsoidCollisionCheck(near, Eigen::Vector3d::Zero(),
                                       Eigen::Matrix3d::Identity(), axes, 0.0866, &buffer));
}

TEST(CheckSegmentAgainstMap, RejectsLeavingTheBoundsAndHittingPoints) {
  const ObstacleMap map({Eigen::Vector3d(1.0, 0, 0)},
                        Eigen::AlignedBox3d(Eigen::Vector3d(-2, -2, -2), Eigen::Vector3d(2, 2, 2)),
                        0.1);
  const Eigen::Vector3d axes(0.35, 0.35, 0.075);
  EllipsoidCheckOptions options;
  std::vector<Eigen::Vector3d> buffer;
  SegmentPolynomial s;
  s.coefficients.resize(3, 2);
  s.coefficients.col(0) = Eigen::Vector3d(-1, 0.0, 0);
  s.coefficients.col(1) = Eigen::Vector3d(1, 0, 0);
  s.duration_s = 1.0;
  EXPECT_TRUE(CheckSegmentAgainstMap(map, s, 0.0, axes, options, &buffer).collision_free);
  s.duration_s = 2.0;  // reaches the point at x = 1
  EXPECT_FALSE(CheckSegmentAgainstMap(map, s, 0.0, axes, options, &buffer).collision_free);
  s.coefficients.col(0) = Eigen::Vector3d(-1, 1.0, 0);  // passes 1 m beside it...
  s.duration_s = 3.5;                                   // ... but leaves the bounds
  EXPECT_FALSE(CheckSegmentAgainstMap(map, s, 0.0, axes, options, &buffer).collision_free);
  options.require_inside_bounds = false;
  EXPECT_TRUE(CheckSegmentAgainstMap(map, s, 0.0, axes, options, &buffer).collision_free);
}

}  // namespace
}  // namespace needle
