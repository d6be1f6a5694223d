#include "needle/optimize/whole_body_penalty.hpp"

#include <cmath>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"

namespace needle {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& u) {
  Eigen::Matrix3d s;
  s << 0.0, -u.z(), u.y(), u.z(), 0.0, -u.x(), -u.y(), u.x(), 0.0;
  return s;
}

// Cubic penalty of one bound |value| <= bound: cost and d cost / d value.
double AbsBoundPenalty(double value, double bound, double* derivative) {
  const double violation = std::abs(value) - bound;
  if (violation <= 0.0) {
    *derivative = 0.0;
    return 0.0;
  }
  *derivative = 3.0 * violation * violation * (value >= 0.0 ? 1.0 : -1.0);
  return violation * violation * violation;
}

}  // namespace

double CorridorVertexPenaltyAtYaw(const HPolytope& polytope, const std::vector<Eigen::Vector3d>& vertices,
                                  const Eigen::Vector3d& position, const Eigen::Vector3d& acceleration,
                                  double yaw_rad, double margin_m, FlatStateGradient* gradient,
                                  double* gradient_yaw) {
  const std::optional<Eigen::Matrix3d> rotation = AttitudeFromFlatOutput(acceleration, yaw_rad);
  if (!rotation) return 0.0;
  const Eigen::Matrix3d& R = *rotation;
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  double cost = 0.0;
  // Per-vertex gradients weighted by the body coordinates: S_x = sum_k q_kx g_k, etc.
  Eigen::Vector3d grad_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d weighted = Eigen::Matrix3d::Zero();  // column d: sum_k q_k(d) g_k
  for (const Eigen::Vector3d& q : vertices) {
    const Eigen::Vector3d x = R * q + position;
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (Eigen::Index f = 0; f < A.rows(); ++f) {
      const double violation = A.row(f).dot(x) - b(f) + margin_m;
      if (violation <= 0.0) continue;
      cost += violation * violation * violation;
      g += 3.0 * violation * violation * A.row(f).transpose();
    }
    grad_world += g;
    weighted += g * q.transpose();
  }
  if (cost == 0.0 || (gradient == nullptr && gradient_yaw == nullptr)) return cost;

  // Chain rule through R(a, psi), see the header.
  const Eigen::Vector3d thrust = acceleration + kGravity * Eigen::Vector3d::UnitZ();
  const double c = thrust.norm();
  const Eigen::Vector3d y_b = R.col(1), z_b = R.col(2);
  const Eigen::Vector3d x_c(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Eigen::Vector3d y_c(-std::sin(yaw_rad), std::cos(yaw_rad), 0.0);
  const double w_norm = z_b.cross(x_c).norm();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d project_y = (I - y_b * y_b.transpose()) / w_norm;
  if (gradient != nullptr) {
    const Eigen::Matrix3d dz_da = (I - z_b * z_b.transpose()) / c;
    const Eigen::Matrix3d dy_da = project_y * (-Skew(x_c)) * dz_da;
    const Eigen::Matrix3d dx_da = Skew(y_b) * dz_da - Skew(z_b) * dy_da;
    gradient->position += grad_world;
    gradient->acceleration += dx_da.transpose() * weighted.col(0) + dy_da.transpose() * weighted.col(1) +
                              dz_da.transpose() * weighted.col(2);
  }
  if (gradient_yaw != nullptr) {
    const Eigen::Vector3d dy_dpsi = project_y * z_b.cross(y_c);
    const Eigen::Vector3d dx_dpsi = -z_b.cross(dy_dpsi);
    *gradient_yaw += dx_dpsi.dot(weighted.col(0)) + dy_dpsi.dot(weighted.col(1));
  }
  return cost;
}

double CorridorVertexPenalty(const HPolytope& polytope, const std::vector<Eigen::Vector3d>& vertices,
                             const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                             const Eigen::Vector3d& acceleration, const AttitudeModel& attitude,
                             double margin_m, FlatStateGradient* gradient) {
  const HeadingYaw heading = YawFollowingHeading(velocity, acceleration, attitude.fallback_yaw_rad,
                                                 attitude.heading_min_speed_mps);
  double grad_psi = 0.0;
  const double cost = CorridorVertexPenaltyAtYaw(polytope, vertices, position, acceleration, heading.yaw, margin_m,
                                                 gradient, gradient ? &grad_psi : nullptr);
  if (gradient == nullptr || cost == 0.0) return cost;
  // psi = atan2(v_y, v_x) above the heading speed (the fallback, constant, below).
  const double speed_sq = velocity.x() * velocity.x() + velocity.y() * velocity.y();
  if (speed_sq >= attitude.heading_min_speed_mps * attitude.heading_min_speed_mps) {
    gradient->velocity += grad_psi * Eigen::Vector3d(-velocity.y(), velocity.x(), 0.0) / speed_sq;
  }
  return cost;
}

double CentreClearancePenalty(const HPolytope& polytope, const Eigen::Vector3d& position,
                              double clearance_m, FlatStateGradient* gradient) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  double cost = 0.0;
  for (Eigen::Index f = 0; f < A.rows(); ++f) {
    const double violation = A.row(f).dot(position) - b(f) + clearance_m;
    if (violation <= 0.0) continue;
    cost += violation * violation * violation;
    if (gradient) gradient->position += 3.0 * violation * violation * A.row(f).transpose();
  }
  return cost;
}

double DynamicLimitPenalty(const Eigen::Vector3d& velocity, const Eigen::Vector3d& acceleration,
                           const Eigen::Vector3d& jerk, const DynamicBounds& bounds,
                           FlatStateGradient* gradient) {
  double cost = 0.0;
  double derivative = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    cost += AbsBoundPenalty(velocity(axis), bounds.max_velocity_mps, &derivative);
    if (gradient) gradient->velocity(axis) += derivative;
    cost += AbsBoundPenalty(acceleration(axis), bounds.max_acceleration_mps2, &derivative);
    if (gradient) gradient->acceleration(axis) += derivative;
    cost += AbsBoundPenalty(jerk(axis), bounds.max_jerk_mps3, &derivative);
    if (gradient) gradient->jerk(axis) += derivative;
  }
  const Eigen::Vector3d thrust = acceleration + kGravity * Eigen::Vector3d::UnitZ();
  const double c = thrust.norm();
  // Below this the thrust direction (and the gradients of c and the tilt) are undefined;
  // only the 0 <= c < min_thrust branch applies there, with no gradient.
  constexpr double kThrustDirectionFloor = 1e-9;
  const double over = c - bounds.max_thrust_acc_mps2;
  const double under = bounds.min_thrust_acc_mps2 - c;
  if (over > 0.0) {
    cost += over * over * over;
    if (gradient) gradient->acceleration += 3.0 * over * over * thrust / c;
  }
  if (under > 0.0) {
    cost += under * under * under;
    if (gradient && c > kThrustDirectionFloor) {
      gradient->acceleration -= 3.0 * under * under * thrust / c;
    }
  }
  if (c > kThrustDirectionFloor) {
    // cos(tilt) = z_b . e3 = (a_z + g) / c, the verifier's TiltAngle.
    const double cos_tilt = thrust.z() / c;
    const double violation = std::cos(bounds.max_tilt_rad) - cos_tilt;
    if (violation > 0.0) {
      cost += violation * violation * violation;
      if (gradient) {
        const Eigen::Vector3d dcos_da =
            Eigen::Vector3d::UnitZ() / c - thrust.z() * thrust / (c * c * c);
        gradient->acceleration -= 3.0 * violation * violation * dcos_da;
      }
    }
    if (std::isfinite(bounds.max_tilt_rate_radps)) {
      // q = |(I - z z^T) j|^2 / c^2 = omega_xy^2, z = thrust / c.
      const Eigen::Vector3d z = thrust / c;
      const double zj = z.dot(jerk);
      const double q = (jerk.squaredNorm() - zj * zj) / (c * c);
      const double omega = std::sqrt(std::max(q, 0.0));
      const double excess = omega - bounds.max_tilt_rate_radps;
      if (excess > 0.0) {
        cost += excess * excess * excess;
        if (gradient) {
          const double scale = 3.0 * excess * excess / (2.0 * omega);
          const Eigen::Vector3d perpendicular = jerk - zj * z;  // (I - z z^T) j
          gradient->jerk += scale * 2.0 * perpendicular / (c * c);
          gradient->acceleration -=
              scale * 2.0 / (c * c * c) * (zj * perpendicular + (jerk.squaredNorm() - zj * zj) * z);
        }
      }
    }
  }
  if (std::isfinite(bounds.max_heading_rate_radps)) {
    const double speed_sq = velocity.head<2>().squaredNorm();
    if (speed_sq >= bounds.heading_min_speed_mps * bounds.heading_min_speed_mps) {
      const double numerator = velocity.x() * acceleration.y() - velocity.y() * acceleration.x();
      const double rate = numerator / speed_sq;
      const double excess = std::abs(rate) - bounds.max_heading_rate_radps;
      if (excess > 0.0) {
        cost += excess * excess * excess;
        if (gradient) {
          const double scale = 3.0 * excess * excess * (rate >= 0.0 ? 1.0 : -1.0);
          gradient->acceleration += scale * Eigen::Vector3d(-velocity.y(), velocity.x(), 0.0) / speed_sq;
          gradient->velocity +=
              scale * (Eigen::Vector3d(acceleration.y(), -acceleration.x(), 0.0) / speed_sq -
                       2.0 * numerator / (speed_sq * speed_sq) *
                           Eigen::Vector3d(velocity.x(), velocity.y(), 0.0));
        }
      }
    }
  }
  return cost;
}

}  // namespace needle
