#pragma once
// Differential flatness of the quadrotor (paper sec. 2.1 and Eq. 32-33), with the
// body rates derived for the attitude construction actually used here.
//
// Attitude (sec. 2.1, Eq. 3-6): with a = p'' + g e3,
//   z_b = a / |a|,  x_c = [cos psi, sin psi, 0],  y_b = N(z_b x x_c),  x_b = y_b x z_b.
// Collective thrust (mass normalised, Eq. 7/32): c = z_b^T a = |a|.
// Body rates, omega = (R^T R')^vee. From R' = R [omega]_x:
//   z_b' = omega_y x_b - omega_x y_b, and z_b' = (I - z_b z_b^T) j / c, so
//   omega_x = -y_b^T j / c,   omega_y = x_b^T j / c                    (as Eq. 33)
//   y_b' = -omega_z x_b + omega_x z_b, so omega_z = -x_b^T y_b'. With w = z_b x x_c,
//   y_b = w/|w|, x_b orthogonal to w, x_c' = psi' y_c:
//   omega_z = [ psi' (y_c^T y_b) c - (x_c^T z_b)(y_b^T j) ] / ( c |z_b x x_c| ).
// Eq. 33's omega_z (psi' c x_c^T x_b + (y_c^T z_b)(x_b^T j)) / (c |y_c x z_b|) belongs to
// the other construction, x_b = N(y_c x z_b); it disagrees with sec. 2.1's attitude
// whenever roll and pitch are both non-zero. tests/core/flatness_test.cpp proves the
// formulas above against numerical differentiation of R(t) (docs/design.md#body-rates).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

namespace needle {

enum class FlatnessStatus {
  kOk,
  kThrustSingular,   // |a + g e3| below the minimum: no thrust direction
  kHeadingSingular,  // z_b (nearly) parallel to the heading x_c: yaw undefined
};

struct FlatnessOptions {
  double min_thrust_acc_mps2 = 1e-3;  // below this, the thrust direction is undefined
  double min_heading_sine = 1e-6;     // below this |z_b x x_c|, the yaw is undefined
};

struct FlatOutput {
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // p'' (gravity not included)
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          // p'''
  double yaw = 0.0;                                        // psi, rad
  double yaw_rate = 0.0;                                   // psi', rad/s
};

struct FlatState {
  FlatnessStatus status = FlatnessStatus::kOk;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // [x_b y_b z_b], world from body
  double thrust_acc = 0.0;                                 // c = |a + g e3|, m/s^2
  Eigen::Vector3d body_rates = Eigen::Vector3d::Zero();    // omega in the body frame, rad/s
};

// Attitude only (sec. 2.1): the hot path of attitude-aware collision checking.
// nullopt at a singularity.
std::optional<Eigen::Matrix3d> AttitudeFromFlatOutput(const Eigen::Vector3d& acceleration, double yaw,
                                                      const FlatnessOptions& options = {});

// Attitude, collective thrust and body rates. At a singularity the status says which,
// and the numeric fields are left at their defaults (never NaN).
FlatState ComputeFlatState(const FlatOutput& flat, const FlatnessOptions& options = {});

// Tilt: the angle between body z and world z, rad.
double TiltAngle(const Eigen::Matrix3d& rotation);

// Yaw that follows the horizontal heading of the velocity (sec. 3.1), and its rate
// d/dt atan2(v_y, v_x) = (v_x a_y - v_y a_x) / (v_x^2 + v_y^2). Below `min_speed_mps`
// of horizontal speed the heading is undefined and `fallback_yaw` is returned with
// rate 0.
struct HeadingYaw {
  double yaw = 0.0;
  double yaw_rate = 0.0;
};
HeadingYaw YawFollowingHeading(const Eigen::Vector3d& velocity, const Eigen::Vector3d& acceleration,
                               double fallback_yaw, double min_speed_mps = 0.1);

}  // namespace needle
