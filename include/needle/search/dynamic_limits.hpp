#pragma once
// Exact dynamic feasibility of one polynomial segment against VehicleLimits (sec. 3.1:
// the input lies in U = [-u_max, u_max]^3; sec. 5.2: v_max, a_max, j_max per axis) and
// the thrust model of sec. 2.1 (c = |a + g e3|, tilt = angle(z_b, e3)). Everything is
// checked over the whole interval through the polynomials' interior extrema.
#include <Eigen/Core>
#include <string_view>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/vehicle_limits.hpp"

namespace needle {

enum class DynamicLimitViolation {
  kNone,
  kVelocity,      // some |v_k(t)| > max_velocity_mps
  kAcceleration,  // some |a_k(t)| > max_acceleration_mps2
  kJerk,          // some |j_k(t)| > max_jerk_mps3 (only when check_jerk)
  kMinThrust,     // a_z(t) + g < min_thrust_acc_mps2: thrust must push up, not pull
  kMaxThrust,     // |a(t) + g e3| > max_thrust_acc_mps2
  kTilt,          // angle between z_b and e3 > max_tilt_rad
};

constexpr std::string_view ToString(DynamicLimitViolation v) {
  switch (v) {
    case DynamicLimitViolation::kNone: return "none";
    case DynamicLimitViolation::kVelocity: return "velocity";
    case DynamicLimitViolation::kAcceleration: return "acceleration";
    case DynamicLimitViolation::kJerk: return "jerk";
    case DynamicLimitViolation::kMinThrust: return "min_thrust";
    case DynamicLimitViolation::kMaxThrust: return "max_thrust";
    case DynamicLimitViolation::kTilt: return "tilt";
  }
  return "none";
}

// The first violated limit, or kNone. `check_jerk`: the jerk bound applies when jerk is the
// input (s = 3); for s = 2 the search's acceleration steps are instantaneous anyway.
DynamicLimitViolation CheckDynamicLimits(const SegmentPolynomial& segment, const VehicleLimits& limits,
                                  bool check_jerk);

// The acceleration-dependent limits (per-axis |a|, thrust, tilt) of a constant acceleration:
// the whole of an s = 2 primitive's check except its velocity, which is linear in t and so
// extreme at the end points (the search precomputes this once per lattice input).
DynamicLimitViolation CheckConstantAcceleration(const Eigen::Vector3d& acceleration,
                                                const VehicleLimits& limits);

}  // namespace needle
