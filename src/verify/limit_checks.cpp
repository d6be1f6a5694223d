#include "verify/limit_checks.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "needle/core/constants.hpp"
#include "verify/polynomial.hpp"

namespace needle::verify_detail {
namespace {

struct Peak {
  double value = 0.0;
  double time = 0.0;
};

// Largest f(t) over the candidate times.
template <typename F>
Peak MaxOver(const std::vector<double>& times, F f) {
  Peak peak{-std::numeric_limits<double>::infinity(), 0.0};
  for (double t : times) {
    const double v = f(t);
    if (v > peak.value) peak = {v, t};
  }
  return peak;
}

// d-th derivative of each axis of the segment as scalar polynomials.
std::array<Poly, 3> AxisDerivative(const PolynomialSegment& segment, int derivative) {
  std::array<Poly, 3> out;
  for (int i = 0; i < 3; ++i) {
    Poly p = segment.coefficients().row(i).transpose();
    for (int d = 0; d < derivative; ++d) p = PolyDerivative(p);
    out[i] = p;
  }
  return out;
}

Poly SquaredNorm(const std::array<Poly, 3>& q) {
  Poly s = PolyMultiply(q[0], q[0]);
  s = PolyAdd(s, PolyMultiply(q[1], q[1]));
  return PolyAdd(s, PolyMultiply(q[2], q[2]));
}

// Largest |q_i(t)| over the axes, exact: extrema of each component.
Peak AxisPeak(const std::array<Poly, 3>& q, double duration) {
  Peak best;
  for (const Poly& p : q) {
    const Peak peak = MaxOver(ExtremumCandidates(p, 0.0, duration),
                              [&](double t) { return std::abs(PolyEval(p, t)); });
    if (peak.value > best.value) best = peak;
  }
  return best;
}

double NormPeak(const std::array<Poly, 3>& q, double duration) {
  const Poly s = SquaredNorm(q);
  const Peak peak = MaxOver(ExtremumCandidates(s, 0.0, duration),
                            [&](double t) { return PolyEval(s, t); });
  return std::sqrt(std::max(peak.value, 0.0));
}

}  // namespace

SegmentExtremes ComputeSegmentExtremes(const PolynomialSegment& segment) {
  const double T = segment.duration();
  const auto vel = AxisDerivative(segment, 1);
  const auto acc = AxisDerivative(segment, 2);
  const auto jerk = AxisDerivative(segment, 3);

  SegmentExtremes e;
  Peak peak = AxisPeak(vel, T);
  e.max_axis_velocity = peak.value;
  e.max_axis_velocity_time = peak.time;
  peak = AxisPeak(acc, T);
  e.max_axis_acceleration = peak.value;
  e.max_axis_acceleration_time = peak.time;
  peak = AxisPeak(jerk, T);
  e.max_axis_jerk = peak.value;
  e.max_axis_jerk_time = peak.time;
  e.max_speed = NormPeak(vel, T);
  e.max_acc_norm = NormPeak(acc, T);
  e.max_jerk_norm = NormPeak(jerk, T);

  // Thrust vector a + g e3 (paper Eq. 3): c^2 is a polynomial, its extrema exact.
  std::array<Poly, 3> thrust = acc;
  thrust[2] = PolyAdd(thrust[2], Poly::Constant(1, kGravity));
  const Poly c2 = SquaredNorm(thrust);
  const std::vector<double> c2_times = ExtremumCandidates(c2, 0.0, T);
  peak = MaxOver(c2_times, [&](double t) { return PolyEval(c2, t); });
  e.max_thrust = std::sqrt(std::max(peak.value, 0.0));
  e.max_thrust_time = peak.time;
  peak = MaxOver(c2_times, [&](double t) { return -PolyEval(c2, t); });
  e.min_thrust = std::sqrt(std::max(-peak.value, 0.0));
  e.min_thrust_time = peak.time;

  // Tilt = atan2(s, w), s = |a_xy|, w = a_z + g. d tilt/dt = (w s' - s w') / (s^2 + w^2)
  // and s s' = a_xy . j_xy, so its sign is that of h = w (a_xy . j_xy) - s^2 j_z.
  const Poly& w = thrust[2];
  const Poly s2 = PolyAdd(PolyMultiply(acc[0], acc[0]), PolyMultiply(acc[1], acc[1]));
  const Poly axy_dot_jxy = PolyAdd(PolyMultiply(acc[0], jerk[0]), PolyMultiply(acc[1], jerk[1]));
  const Poly h = PolyAdd(PolyMultiply(w, axy_dot_jxy), -PolyMultiply(s2, jerk[2]));
  std::vector<double> tilt_times = PolyRootsIn(h, 0.0, T);
  tilt_times.push_back(0.0);
  tilt_times.push_back(T);
  peak = MaxOver(tilt_times, [&](double t) {
    return std::atan2(std::sqrt(std::max(PolyEval(s2, t), 0.0)), PolyEval(w, t));
  });
  e.max_tilt = peak.value;
  e.max_tilt_time = peak.time;
  return e;
}

void AppendViolations(const SegmentExtremes& e, double start_time_s, const VehicleLimits& limits,
                      double relative_tolerance, std::vector<LimitViolation>& out) {
  const double above = 1.0 + relative_tolerance;
  auto check_max = [&](const char* quantity, double value, double time, double limit) {
    if (value > limit * above) out.push_back({quantity, start_time_s + time, value, limit});
  };
  check_max("velocity", e.max_axis_velocity, e.max_axis_velocity_time, limits.max_velocity_mps);
  check_max("acceleration", e.max_axis_acceleration, e.max_axis_acceleration_time,
            limits.max_acceleration_mps2);
  check_max("jerk", e.max_axis_jerk, e.max_axis_jerk_time, limits.max_jerk_mps3);
  if (e.min_thrust < limits.min_thrust_acc_mps2 * (1.0 - relative_tolerance)) {
    out.push_back({"thrust_min", start_time_s + e.min_thrust_time, e.min_thrust,
                   limits.min_thrust_acc_mps2});
  }
  check_max("thrust_max", e.max_thrust, e.max_thrust_time, limits.max_thrust_acc_mps2);
  check_max("tilt", e.max_tilt, e.max_tilt_time, limits.max_tilt_rad);
}

}  // namespace needle::verify_detail
