#include "needle/collision/ellipsoid_check.hpp"

#include <cmath>

#include "sample_times.hpp"

namespace needle {
namespace {

// Bisection steps on the Lagrange multiplier; each halves the bracket, and the verdict is
// usually settled within a few steps. When it is not, the point counts as too close.
constexpr int kMaxBisectionSteps = 80;

}  // namespace

bool PointClearOfEllipsoid(const Eigen::Vector3d& y_signed, const Eigen::Vector3d& semi_axes,
                           double radius_m) {
  const Eigen::Vector3d y = y_signed.cwiseAbs();
  const double inside_measure = y.cwiseQuotient(semi_axes).squaredNorm();
  if (inside_measure <= 1.0) return false;  // the point is in the ellipsoid
  if (radius_m <= 0.0) return true;
  if ((y.array() > semi_axes.array() + radius_m).any()) return true;  // outside the box hull
  const double a_max = semi_axes.maxCoeff();
  if (y.norm() - a_max > radius_m) return true;  // outside the bounding ball
  // Closest point of the ellipsoid to y (outside it): x_i = a_i^2 y_i / (t + a_i^2) with
  // t > 0 the root of F(t) = sum (a_i y_i / (t + a_i^2))^2 - 1, decreasing in t; the
  // distance |y - x(t)| grows with t, so a bracket on t brackets the distance.
  const Eigen::Vector3d a2 = semi_axes.cwiseProduct(semi_axes);
  const double r2 = radius_m * radius_m;
  auto constraint = [&](double t) {
    return (semi_axes.cwiseProduct(y).array() / (a2.array() + t)).square().sum() - 1.0;
  };
  auto distance_sq = [&](double t) { return (t * y.array() / (a2.array() + t)).square().sum(); };
  double lo = 0.0;              // F(lo) > 0
  double hi = a_max * y.norm(); // F(hi) <= 0 because |a_i y_i| / (hi + a_i^2) <= |y_i| / |y|
  for (int step = 0; step < kMaxBisectionSteps; ++step) {
    if (distance_sq(hi) <= r2) return false;  // the true distance is at most dist(hi)
    if (distance_sq(lo) > r2) return true;    // ... and at least dist(lo)
    const double mid = 0.5 * (lo + hi);
    if (constraint(mid) > 0.0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return false;
}

bool EllipsoidCollisionCheck(const ObstacleMap& map, const Eigen::Vector3d& position,
                             const Eigen::Matrix3d& rotation, const Eigen::Vector3d& semi_axes,
                             double obstacle_point_radius_m,
                             std::vector<Eigen::Vector3d>* buffer) {
  const double query_radius = semi_axes.maxCoeff() + obstacle_point_radius_m;
  map.PointsWithin(position, query_radius, buffer);
  for (const Eigen::Vector3d& point : *buffer) {
    const Eigen::Vector3d y = rotation.transpose() * (point - position);  // ellipsoid frame
    if (!PointClearOfEllipsoid(y, semi_axes, obstacle_point_radius_m)) return false;
  }
  return true;
}

std::string EllipsoidCheckOptions::Validate() const {
  if (!(std::isfinite(time_resolution_s) && time_resolution_s > 0.0)) {
    return "time_resolution_s must be finite and > 0";
  }
  if (!(std::isfinite(obstacle_point_radius_m) && obstacle_point_radius_m >= 0.0)) {
    return "obstacle_point_radius_m must be finite and >= 0";
  }
  if (!(std::isfinite(min_heading_speed_mps) && min_heading_speed_mps >= 0.0)) {
    return "min_heading_speed_mps must be finite and >= 0";
  }
  return "";
}

EllipsoidSegmentCheck CheckSegmentAgainstMap(const ObstacleMap& map,
                                             const SegmentPolynomial& segment, double fallback_yaw,
                                             const Eigen::Vector3d& semi_axes,
                                             const EllipsoidCheckOptions& options,
                                             std::vector<Eigen::Vector3d>* buffer,
                                             bool check_start_sample) {
  EllipsoidSegmentCheck out;
  double yaw = fallback_yaw;
  const std::size_t n = internal::NumSamplesAfterStart(segment.duration_s,
                                                       options.time_resolution_s);
  for (std::size_t k = check_start_sample ? 0 : 1; k <= n; ++k) {
    const double t = k == 0 ? 0.0
                            : internal::SampleTime(k, n, segment.duration_s,
                                                   options.time_resolution_s);
    const Eigen::Vector3d p = segment.Evaluate(t, 0);
    const Eigen::Vector3d v = segment.Evaluate(t, 1);
    const Eigen::Vector3d a = segment.Evaluate(t, 2);
    // sec. 3.1 with a fixed fallback: the verifier's yaw model.
    yaw = YawFollowingHeading(v, a, fallback_yaw, options.min_heading_speed_mps).yaw;
    out.end_yaw = yaw;
    ++out.samples_checked;
    if (options.require_inside_bounds && !map.bounds().contains(p)) return out;
    const auto rotation = AttitudeFromFlatOutput(a, yaw, options.flatness);
    if (!rotation) return out;
    if (!EllipsoidCollisionCheck(map, p, *rotation, semi_axes, options.obstacle_point_radius_m,
                                 buffer)) {
      return out;
    }
  }
  out.collision_free = true;
  return out;
}

}  // namespace needle
