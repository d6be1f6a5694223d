#pragma once
// Exact dynamic-limit checks of one polynomial segment (see verifier.hpp: every
// quantity is evaluated at its end points and at the real roots of its derivative).
// Private to the verify stage.
#include <vector>

#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/verify/verifier.hpp"

namespace needle::verify_detail {

struct SegmentExtremes {
  // Per-axis peaks: largest |component| over the three axes, and its local time.
  double max_axis_velocity = 0.0, max_axis_velocity_time = 0.0;
  double max_axis_acceleration = 0.0, max_axis_acceleration_time = 0.0;
  double max_axis_jerk = 0.0, max_axis_jerk_time = 0.0;
  // Norm peaks.
  double max_speed = 0.0, max_acc_norm = 0.0, max_jerk_norm = 0.0;
  // Collective thrust |a + g e3| extremes and tilt peak, with local times.
  double min_thrust = 0.0, min_thrust_time = 0.0;
  double max_thrust = 0.0, max_thrust_time = 0.0;
  double max_tilt = 0.0, max_tilt_time = 0.0;
};

SegmentExtremes ComputeSegmentExtremes(const PolynomialSegment& segment);

// Appends one violation per quantity the segment breaks (time global: start_time_s + local).
void AppendViolations(const SegmentExtremes& extremes, double start_time_s,
                      const VehicleLimits& limits, double relative_tolerance,
                      std::vector<LimitViolation>& out);

}  // namespace needle::verify_detail
