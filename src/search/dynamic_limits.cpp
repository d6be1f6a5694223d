#include "needle/search/dynamic_limits.hpp"

#include <cmath>

#include "needle/core/constants.hpp"
#include "needle/search/polynomial_range.hpp"

namespace needle {
namespace {

// Lattice inputs sit exactly on the limits (u = u_max); rounding must not reject them.
constexpr double kLimitSlack = 1e-9;

// Coefficients of the d-th derivative of one axis.
RangePolynomial AxisDerivative(const SegmentPolynomial& s, int axis, int derivative) {
  const int n = static_cast<int>(s.coefficients.cols()) - derivative;
  if (n <= 0) return RangePolynomial::Zero(1);
  RangePolynomial out(n);
  for (int k = 0; k < n; ++k) {
    double factor = 1.0;
    for (int i = 0; i < derivative; ++i) factor *= static_cast<double>(k + derivative - i);
    out(k) = factor * s.coefficients(axis, k + derivative);
  }
  return out;
}

RangePolynomial Multiply(const RangePolynomial& a, const RangePolynomial& b) {
  RangePolynomial out = RangePolynomial::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    for (Eigen::Index j = 0; j < b.size(); ++j) out(i + j) += a(i) * b(j);
  }
  return out;
}

RangePolynomial Add(const RangePolynomial& a, const RangePolynomial& b, double b_scale) {
  RangePolynomial out = RangePolynomial::Zero(std::max(a.size(), b.size()));
  out.head(a.size()) += a;
  out.head(b.size()) += b_scale * b;
  return out;
}

bool AxisWithin(const SegmentPolynomial& s, int derivative, double bound) {
  for (int axis = 0; axis < 3; ++axis) {
    const PolynomialInterval r = PolynomialRange(AxisDerivative(s, axis, derivative), s.duration_s);
    if (r.max > bound + kLimitSlack || r.min < -bound - kLimitSlack) return false;
  }
  return true;
}

}  // namespace

DynamicLimitViolation CheckDynamicLimits(const SegmentPolynomial& segment, const VehicleLimits& limits,
                                  bool check_jerk) {
  if (!AxisWithin(segment, 1, limits.max_velocity_mps)) return DynamicLimitViolation::kVelocity;
  if (!AxisWithin(segment, 2, limits.max_acceleration_mps2)) return DynamicLimitViolation::kAcceleration;
  if (check_jerk && !AxisWithin(segment, 3, limits.max_jerk_mps3)) return DynamicLimitViolation::kJerk;

  // Thrust vector a(t) + g e3 (sec. 2.1, Eq. 3).
  const RangePolynomial ax = AxisDerivative(segment, 0, 2);
  const RangePolynomial ay = AxisDerivative(segment, 1, 2);
  RangePolynomial az = AxisDerivative(segment, 2, 2);
  az(0) += kGravity;
  // a_z + g >= c_min: collective thrust pushes upward with a margin.
  if (PolynomialRange(az, segment.duration_s).min < limits.min_thrust_acc_mps2 - kLimitSlack) {
    return DynamicLimitViolation::kMinThrust;
  }
  const RangePolynomial az2 = Multiply(az, az);
  const RangePolynomial thrust_sq = Add(Add(Multiply(ax, ax), Multiply(ay, ay), 1.0), az2, 1.0);
  const double c_max = limits.max_thrust_acc_mps2;
  if (PolynomialRange(thrust_sq, segment.duration_s).max > c_max * c_max + kLimitSlack) {
    return DynamicLimitViolation::kMaxThrust;
  }
  // tilt <= theta  <=>  (a_z + g) >= cos(theta) |a + g e3|; with a_z + g > 0 (checked
  // above) and theta < pi/2, square both sides: (a_z + g)^2 - cos^2 |a + g e3|^2 >= 0.
  if (limits.max_tilt_rad < 0.5 * M_PI) {
    const double cos_sq = std::cos(limits.max_tilt_rad) * std::cos(limits.max_tilt_rad);
    const RangePolynomial margin = Add(az2, thrust_sq, -cos_sq);
    if (PolynomialRange(margin, segment.duration_s).min < -kLimitSlack) return DynamicLimitViolation::kTilt;
  }
  return DynamicLimitViolation::kNone;
}

DynamicLimitViolation CheckConstantAcceleration(const Eigen::Vector3d& acceleration,
                                                const VehicleLimits& limits) {
  if ((acceleration.cwiseAbs().array() > limits.max_acceleration_mps2 + kLimitSlack).any()) {
    return DynamicLimitViolation::kAcceleration;
  }
  const Eigen::Vector3d thrust = acceleration + Eigen::Vector3d(0.0, 0.0, kGravity);  // Eq. 3
  if (thrust.z() < limits.min_thrust_acc_mps2 - kLimitSlack) return DynamicLimitViolation::kMinThrust;
  const double c_max = limits.max_thrust_acc_mps2;
  if (thrust.squaredNorm() > c_max * c_max + kLimitSlack) return DynamicLimitViolation::kMaxThrust;
  if (limits.max_tilt_rad < 0.5 * M_PI) {
    const double cos_sq = std::cos(limits.max_tilt_rad) * std::cos(limits.max_tilt_rad);
    if (thrust.z() * thrust.z() - cos_sq * thrust.squaredNorm() < -kLimitSlack) {
      return DynamicLimitViolation::kTilt;
    }
  }
  return DynamicLimitViolation::kNone;
}

}  // namespace needle
