#include "needle/core/flatness.hpp"

#include <algorithm>
#include <cmath>

#include "needle/core/constants.hpp"

namespace needle {

std::optional<Eigen::Matrix3d> AttitudeFromFlatOutput(const Eigen::Vector3d& acceleration, double yaw,
                                                      const FlatnessOptions& options) {
  const Eigen::Vector3d thrust = acceleration + kGravity * Eigen::Vector3d::UnitZ();  // Eq. 3
  const double c = thrust.norm();
  if (!(c >= options.min_thrust_acc_mps2)) return std::nullopt;
  const Eigen::Vector3d z_b = thrust / c;                                            // Eq. 4
  const Eigen::Vector3d x_c(std::cos(yaw), std::sin(yaw), 0.0);                      // Eq. 5
  const Eigen::Vector3d w = z_b.cross(x_c);
  const double w_norm = w.norm();
  if (!(w_norm >= options.min_heading_sine)) return std::nullopt;
  const Eigen::Vector3d y_b = w / w_norm;                                            // Eq. 6
  Eigen::Matrix3d R;
  R.col(0) = y_b.cross(z_b);                                                         // Eq. 7
  R.col(1) = y_b;
  R.col(2) = z_b;
  return R;
}

FlatState ComputeFlatState(const FlatOutput& flat, const FlatnessOptions& options) {
  FlatState out;
  const Eigen::Vector3d thrust = flat.acceleration + kGravity * Eigen::Vector3d::UnitZ();
  const double c = thrust.norm();
  if (!(c >= options.min_thrust_acc_mps2)) {
    out.status = FlatnessStatus::kThrustSingular;
    return out;
  }
  const Eigen::Vector3d z_b = thrust / c;
  const Eigen::Vector3d x_c(std::cos(flat.yaw), std::sin(flat.yaw), 0.0);
  const Eigen::Vector3d y_c(-std::sin(flat.yaw), std::cos(flat.yaw), 0.0);
  const Eigen::Vector3d w = z_b.cross(x_c);
  const double w_norm = w.norm();
  if (!(w_norm >= options.min_heading_sine)) {
    out.status = FlatnessStatus::kHeadingSingular;
    return out;
  }
  const Eigen::Vector3d y_b = w / w_norm;
  const Eigen::Vector3d x_b = y_b.cross(z_b);
  out.rotation.col(0) = x_b;
  out.rotation.col(1) = y_b;
  out.rotation.col(2) = z_b;
  out.thrust_acc = c;  // Eq. 32: z_b^T (a + g z_w) = |a + g z_w| here
  // Body rates: derivation in the header (corrects Eq. 33's omega_z).
  const double omega_x = -y_b.dot(flat.jerk) / c;
  const double omega_y = x_b.dot(flat.jerk) / c;
  const double omega_z =
      (flat.yaw_rate * y_c.dot(y_b) * c - x_c.dot(z_b) * y_b.dot(flat.jerk)) / (c * w_norm);
  out.body_rates = Eigen::Vector3d(omega_x, omega_y, omega_z);
  return out;
}

double TiltAngle(const Eigen::Matrix3d& rotation) {
  return std::acos(std::clamp(rotation(2, 2), -1.0, 1.0));
}

HeadingYaw YawFollowingHeading(const Eigen::Vector3d& velocity, const Eigen::Vector3d& acceleration,
                               double fallback_yaw, double min_speed_mps) {
  const double speed_sq = velocity.x() * velocity.x() + velocity.y() * velocity.y();
  if (!(speed_sq >= min_speed_mps * min_speed_mps)) return {fallback_yaw, 0.0};
  return {std::atan2(velocity.y(), velocity.x()),
          (velocity.x() * acceleration.y() - velocity.y() * acceleration.x()) / speed_sq};
}

}  // namespace needle
