#pragma once
// Smooth rest-to-rest references through waypoints: the minimum-jerk or minimum-snap
// piecewise polynomial (one piece per waypoint interval), as used for the aggressive
// tracking experiment of paper sec. 5.3.
//
// For fixed piece durations the minimiser of integral ||p^(r)||^2 (r = 3 jerk, r = 4 snap)
// with the positions fixed at the waypoints is a spline of degree 2r - 1 whose derivatives
// 1 .. 2r - 2 are continuous at the interior waypoints (the Euler-Lagrange condition
// p^(2r) = 0 inside each piece, and the natural junction conditions where only the position
// is prescribed); the derivatives 1 .. r - 1 are zero at both ends (rest to rest). These
// conditions are one square linear system of 2r unknowns per piece and axis, solved densely.
//
// Piece durations: proportional to the waypoint distances, or those minimising
// the same cost for the fixed total duration, by projected gradient descent on the durations
// (Mellinger and Kumar, "Minimum snap trajectory generation and control for quadrotors",
// ICRA 2011, sec. IV.B), which gives the end pieces the longer times a rest-to-rest start
// and stop need; or those minimising the peak use of the per-axis velocity and acceleration
// limits (max over time and axes of |v_i| / v_max and |a_i| / a_max), by a pattern search
// that moves time between pairs of pieces, starting from the minimum-cost durations. The
// latter gives the flattest speed profile for the total, the aim of an "aggressive but
// feasible" reference such as sec. 5.3's (peaks 9.3 m/s and 9.5 m/s^2 against limits of 10).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {

enum class WaypointObjective {
  kMinimumJerk,  // r = 3: quintic pieces, C4 at the waypoints
  kMinimumSnap,  // r = 4: septic pieces, C6 at the waypoints
};

enum class TimeAllocation {
  kProportionalToDistance,  // T_i proportional to |w_{i+1} - w_i|
  kMinimumCost,             // T_i minimising the objective for the fixed total (Mellinger-Kumar)
  kMinimumPeakLimitUse,     // T_i minimising max(|v_i| / v_max, |a_i| / a_max) for the total
};

struct WaypointTrajectoryOptions {
  // Defaults: the pair that gives the sec. 5.3 reference its peaks (per-axis 9.09 m/s and
  // 9.09 m/s^2, horizontal speed 9.32 m/s, within the limits; see tests/flight).
  WaypointObjective objective = WaypointObjective::kMinimumJerk;
  TimeAllocation allocation = TimeAllocation::kMinimumPeakLimitUse;
  // kMinimumCost: gradient iterations, and the relative cost decrease below which it stops.
  int max_allocation_iterations = 200;
  double allocation_tolerance = 1e-6;
  // No piece gets less than this fraction of its proportional-to-distance duration.
  double min_duration_fraction = 0.2;
  // kMinimumPeakLimitUse: the limits the use is measured against, the samples per piece
  // the peaks are taken from, and the pattern search's smallest move (fraction of the total).
  double max_velocity_mps = 10.0;       // per axis (paper sec. 5.2)
  double max_acceleration_mps2 = 10.0;  // per axis
  int peak_samples_per_piece = 200;
  double min_pattern_step_fraction = 1e-4;

  std::string Validate() const;
};

struct WaypointTrajectoryResult {
  Status status = Status::kInvalidInput;
  std::string message;
  Trajectory trajectory;  // one piece per waypoint interval
  std::vector<double> piece_durations_s;
  double cost = 0.0;              // integral ||p^(r)||^2 over the whole trajectory
  int allocation_iterations = 0;  // accepted allocation steps
  // Sampled peaks over the whole trajectory, per axis.
  Eigen::Vector3d peak_velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d peak_acceleration_mps2 = Eigen::Vector3d::Zero();
};

// Entry point. Needs >= 2 finite waypoints, consecutive ones distinct, and a positive finite
// total duration; otherwise kInvalidInput with the reason (also for invalid options).
WaypointTrajectoryResult WaypointTrajectory(const std::vector<Eigen::Vector3d>& waypoints,
                                            double total_duration_s,
                                            const WaypointTrajectoryOptions& options = {});

// The waypoints of paper sec. 5.3 (start (0,0,1), goal (0,66,1) of the `aggressive` scene).
std::vector<Eigen::Vector3d> AggressiveWaypoints();
inline constexpr double kAggressiveDurationS = 11.0;  // paper sec. 5.3

// WaypointTrajectory(AggressiveWaypoints(), kAggressiveDurationS, options).
WaypointTrajectoryResult AggressiveReference(const WaypointTrajectoryOptions& options = {});

}  // namespace needle
