#pragma once
// Hand-written reference trajectories shared by the controller and flight tests, written
// out so that they are independent of the planners and of WaypointTrajectory.
#include <Eigen/Core>
#include <cmath>

#include "needle/core/trajectory.hpp"

namespace needle::reference {

// Rest-to-rest minimum-jerk segment p0 -> p1 over T (quintic 10 s^3 - 15 s^4 + 6 s^5).
inline PolynomialSegment MinimumJerk(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double T) {
  Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 6);
  const Eigen::Vector3d d = p1 - p0;
  c.col(0) = p0;
  c.col(3) = 10.0 * d / std::pow(T, 3);
  c.col(4) = -15.0 * d / std::pow(T, 4);
  c.col(5) = 6.0 * d / std::pow(T, 5);
  return PolynomialSegment(c, T);
}

// Two gentle rest-to-rest legs (about 2 m/s peak), 7.5 s.
inline Trajectory GentleTwoLegs() {
  Trajectory t;
  t.Append(MinimumJerk({0, 0, 1}, {6, 4, 2}, 4.0));
  t.Append(MinimumJerk({6, 4, 2}, {2, 9, 1.5}, 3.5));
  return t;
}

}  // namespace needle::reference
