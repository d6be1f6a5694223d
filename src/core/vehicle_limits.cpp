#include "needle/core/vehicle_limits.hpp"

#include <cmath>
#include <numbers>

#include "needle/core/constants.hpp"

namespace needle {
namespace {
bool Positive(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

std::string VehicleLimits::Validate() const {
  if (!Positive(max_velocity_mps)) return "max_velocity_mps must be finite and > 0";
  if (!Positive(max_acceleration_mps2)) return "max_acceleration_mps2 must be finite and > 0";
  if (!Positive(max_jerk_mps3)) return "max_jerk_mps3 must be finite and > 0";
  if (!Positive(min_thrust_acc_mps2)) return "min_thrust_acc_mps2 must be finite and > 0";
  if (!Positive(max_thrust_acc_mps2) || max_thrust_acc_mps2 <= min_thrust_acc_mps2) {
    return "max_thrust_acc_mps2 must be finite and > min_thrust_acc_mps2";
  }
  if (max_thrust_acc_mps2 < kGravity) return "max_thrust_acc_mps2 must be >= g to hover";
  if (min_thrust_acc_mps2 > kGravity) return "min_thrust_acc_mps2 must be <= g to hover";
  if (!Positive(max_tilt_rad) || max_tilt_rad > std::numbers::pi) {
    return "max_tilt_rad must be in (0, pi]";
  }
  if (!Positive(max_body_rate_radps)) return "max_body_rate_radps must be finite and > 0";
  if (!Positive(max_yaw_rate_radps)) return "max_yaw_rate_radps must be finite and > 0";
  return {};
}

}  // namespace needle
