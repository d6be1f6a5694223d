#pragma once
// Sampled constraint penalties of the optimisation-based whole-body baseline (Base-B,
// paper sec. 5.2), as in GCOPTER / Fast-Racing: each violation v > 0 costs v^3 (smooth, C^2
// at v = 0: the penalty of Wang et al., "Geometrically constrained trajectory optimization
// for multicopters", IEEE T-RO 2022, sec. VI), with its analytic gradient.
//
// Whole-body corridor term (paper Eq. 14 applied to every polytope): for every body vertex
// q_k and every face (n_f, b_f) of the polytope,
//   v_kf = n_f^T (R(a, psi) q_k + p) - b_f + margin,
// with R the flatness attitude of needle/core/flatness.hpp (AttitudeFromFlatOutput) and psi
// = YawFollowingHeading(v, a, fallback).yaw = atan2(v_y, v_x), exactly the model of the
// independent verifier. Gradient by the chain rule through the construction of R (sec. 2.1,
// Eq. 3-6): with f = a + g e3, c = |f|, z_b = f / c, x_c = [cos psi, sin psi, 0],
// w = z_b x x_c, y_b = w / |w|, x_b = y_b x z_b,
//   dz_b/da   = (I - z_b z_b^T) / c
//   dy_b/da   = (I - y_b y_b^T) / |w| * (-[x_c]_x) * dz_b/da
//   dx_b/da   = [y_b]_x dz_b/da - [z_b]_x dy_b/da
//   dy_b/dpsi = (I - y_b y_b^T) / |w| * (z_b x y_c),  dx_b/dpsi = -[z_b]_x dy_b/dpsi
//   dpsi/dv   = [-v_y, v_x, 0] / (v_x^2 + v_y^2)  (0 below the heading speed: fallback yaw)
// and d(R q)/d. = q_x dx_b/d. + q_y dy_b/d. + q_z dz_b/d. .
//
// Dynamic terms: per-axis |v_i|, |a_i|, |j_i| above their bounds; the collective thrust
// c = |a + g e3| outside [min, max]; tilt: cos(max_tilt) - (a_z + g) / c > 0.
#include <Eigen/Core>
#include <limits>
#include <vector>

#include "needle/core/hpolytope.hpp"

namespace needle {

// Gradient of a sample's penalty with respect to the flat state at that sample.
struct FlatStateGradient {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();
  void SetZero() {
    position.setZero();
    velocity.setZero();
    acceleration.setZero();
    jerk.setZero();
  }
};

struct AttitudeModel {
  double fallback_yaw_rad = 0.0;       // yaw below the heading speed (the start yaw)
  double heading_min_speed_mps = 0.1;  // as YawFollowingHeading / VerifyOptions
};

// sum_k sum_f max(0, v_kf)^3; the gradient is ADDED to *gradient (may be null). At a
// flatness singularity (no attitude) the term is 0: the thrust and tilt terms push away.
// Allocates nothing.
double CorridorVertexPenalty(const HPolytope& polytope, const std::vector<Eigen::Vector3d>& vertices,
                             const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                             const Eigen::Vector3d& acceleration, const AttitudeModel& attitude,
                             double margin_m, FlatStateGradient* gradient);

// sum_f max(0, n_f^T p - b_f + clearance_m)^3: the centre at least clearance_m inside every
// face (paper Eq. 11 with d_safe); the gradient is ADDED to gradient->position (may be null).
double CentreClearancePenalty(const HPolytope& polytope, const Eigen::Vector3d& position,
                              double clearance_m, FlatStateGradient* gradient);

// The same term at a given yaw psi (not the heading): the gradient is ADDED to
// gradient->position and ->acceleration, and d/dpsi to *gradient_yaw (both may be null).
double CorridorVertexPenaltyAtYaw(const HPolytope& polytope, const std::vector<Eigen::Vector3d>& vertices,
                                  const Eigen::Vector3d& position, const Eigen::Vector3d& acceleration,
                                  double yaw_rad, double margin_m, FlatStateGradient* gradient,
                                  double* gradient_yaw);

// The bounds the dynamic penalty enforces (already shrunk by any safety margin).
struct DynamicBounds {
  double max_velocity_mps = 10.0;
  double max_acceleration_mps2 = 10.0;
  double max_jerk_mps3 = 60.0;
  double min_thrust_acc_mps2 = 2.0;
  double max_thrust_acc_mps2 = 30.0;
  double max_tilt_rad = 1.4;
  // Rate at which the thrust direction turns, |omega_xy| = |(I - z_b z_b^T) j| / c (the
  // roll and pitch body rates of Eq. 33), and the rate of the heading yaw
  // (v_x a_y - v_y a_x) / (v_x^2 + v_y^2), above heading_min_speed_mps; infinite = unbounded.
  double max_tilt_rate_radps = std::numeric_limits<double>::infinity();
  double max_heading_rate_radps = std::numeric_limits<double>::infinity();
  double heading_min_speed_mps = 0.1;
};

// Sum of the cubic violations of the dynamic bounds; the gradient is ADDED to *gradient.
double DynamicLimitPenalty(const Eigen::Vector3d& velocity, const Eigen::Vector3d& acceleration,
                           const Eigen::Vector3d& jerk, const DynamicBounds& bounds,
                           FlatStateGradient* gradient);

}  // namespace needle
