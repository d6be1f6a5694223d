#pragma once
// Reference trajectories for the simulator tests.
#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <vector>

#include "needle/core/state.hpp"
#include "needle/core/trajectory.hpp"

namespace needle::test {

// Septic pieces matching position, velocity, acceleration and jerk of `exact` at every knot
// (C3 continuous, so the flat body rates are continuous).
inline Trajectory FitSeptic(const std::function<State(double)>& exact, double duration_s,
                            double piece_s) {
  Trajectory trajectory;
  const int pieces = static_cast<int>(std::ceil(duration_s / piece_s - 1e-9));
  for (int k = 0; k < pieces; ++k) {
    const double t0 = k * piece_s;
    const double T = std::min(piece_s, duration_s - t0);
    const State a = exact(t0), b = exact(t0 + T);
    Eigen::Matrix3Xd c(3, 8);
    c.col(0) = a.position;
    c.col(1) = a.velocity;
    c.col(2) = a.acceleration / 2.0;
    c.col(3) = a.jerk / 6.0;
    // Rows: d^n/dt^n of sum_{k=4..7} c_k t^k at t = T, for n = 0..3.
    Eigen::Matrix4d M;
    Eigen::Matrix<double, 4, 3> rhs;
    for (int n = 0; n < 4; ++n) {
      for (int j = 0; j < 4; ++j) {
        const int power = 4 + j;
        double factor = 1.0;
        for (int d = 0; d < n; ++d) factor *= power - d;
        M(n, j) = factor * std::pow(T, power - n);
      }
    }
    const Eigen::Vector3d head_p = a.position + a.velocity * T + a.acceleration * T * T / 2 +
                                   a.jerk * T * T * T / 6;
    const Eigen::Vector3d head_v = a.velocity + a.acceleration * T + a.jerk * T * T / 2;
    const Eigen::Vector3d head_a = a.acceleration + a.jerk * T;
    const Eigen::Vector3d head_j = a.jerk;
    rhs.row(0) = (b.position - head_p).transpose();
    rhs.row(1) = (b.velocity - head_v).transpose();
    rhs.row(2) = (b.acceleration - head_a).transpose();
    rhs.row(3) = (b.jerk - head_j).transpose();
    const Eigen::Matrix<double, 4, 3> tail = M.partialPivLu().solve(rhs);
    for (int j = 0; j < 4; ++j) c.col(4 + j) = tail.row(j).transpose();
    trajectory.Append(PolynomialSegment(c, T));
  }
  return trajectory;
}

// Horizontal circle of radius r at height z, speed v, counter-clockwise, starting at
// (r, 0, z) heading +y.
inline State CircleState(double t, double radius_m, double speed_mps, double height_m) {
  const double w = speed_mps / radius_m;
  const double c = std::cos(w * t), s = std::sin(w * t);
  State st;
  st.position = Eigen::Vector3d(radius_m * c, radius_m * s, height_m);
  st.velocity = Eigen::Vector3d(-radius_m * w * s, radius_m * w * c, 0);
  st.acceleration = Eigen::Vector3d(-radius_m * w * w * c, -radius_m * w * w * s, 0);
  st.jerk = Eigen::Vector3d(radius_m * w * w * w * s, -radius_m * w * w * w * c, 0);
  return st;
}

inline Trajectory Circle(double radius_m, double speed_mps, double height_m, double duration_s) {
  return FitSeptic([=](double t) { return CircleState(t, radius_m, speed_mps, height_m); },
                   duration_s, 0.1);
}

}  // namespace needle::test
