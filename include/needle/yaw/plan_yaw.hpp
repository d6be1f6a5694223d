#pragma once
// The yaw the vehicle flies, the fourth flat output (sec. 2.1), planned once the positions
// are: a C1 cubic per segment (PolynomialSegment::yaw) that follows the heading of the
// velocity (sec. 3.1) within the yaw-rate limit, so that the trajectory file, the verifier,
// the controller and the viewer all use the same yaw instead of re-deriving a rule.
//
// - A segment whose whole-body check assumed a yaw (attitude-aware, its yaw already set: a
//   passage crossing, a smoothed piece) keeps it; the planned yaw meets it with value and rate.
//   Only its multiple of symmetry_period_rad may change: the cuboid occupies the same space
//   after a half turn about its z axis.
// - Elsewhere the yaw is planned at the segment junctions: the heading atan2(v_y, v_x), taken
//   modulo symmetry_period_rad nearest the previous junction's yaw (a velocity that reverses
//   does not ask for a half turn; every max_knot_interval_s at least), held where the horizontal speed is below
//   min_heading_speed_mps, and limited so that |yaw(t_k) - yaw(t_j)| <= w |t_k - t_j| against
//   its predecessor and every fixed yaw ahead (w = rate_limit_fraction * max_yaw_rate_radps):
//   the yaw never needs more than the limit to reach a held value in time. A junction's rate
//   is the minmod of the secants on either side (0 at a turning point, else the smaller), so
//   every cubic's end rates lie between 0 and its own secant, and its rate never exceeds 1.5
//   times its secant: with w = 2/3 of the limit, the limit holds between junctions too.
// Yaw matters for safety only where a check assumed it: position-only segments keep the
// centre d_safe >= r_s inside their Pos-SFC, safe at any attitude (Eq. 11).
#include <numbers>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"

namespace needle {

struct YawOptions {
  // false: no yaw on the segments; the vehicle follows its heading as the search's checks
  // assume (the paper's model, for the ablation).
  bool enabled = true;
  double rate_limit_fraction = 0.66;  // w, of VehicleLimits::max_yaw_rate_radps
  // Segments whose yaw is planned are cut into pieces no longer than this (s), so that the yaw
  // has a junction to follow the heading at least this often.
  double max_knot_interval_s = 0.1;
  double min_heading_speed_mps = 0.3;
  double symmetry_period_rad = std::numbers::pi;  // 2 pi: the heading itself (a forward camera)
  std::string Validate() const;  // "" or the offending field and constraint
};

struct YawResult {
  Status status = Status::kInvalidInput;
  std::string message;
  Trajectory trajectory;  // the input with every segment's yaw set
  // For every segment of `trajectory`, the input segment it is (a part of).
  std::vector<std::size_t> source_segment;
  double max_yaw_rate_radps = 0.0;  // exact, over the whole trajectory
  std::size_t kept_segments = 0;    // segments whose yaw was kept
  // Where the plan cannot be both continuous and within the rate: a kept segment at the very
  // start whose yaw is not the start's (|difference|, rad; 0 otherwise), and the first kept
  // yaw the yaw cannot reach in time at w ("" when every one is reached).
  double start_mismatch_rad = 0.0;
  std::string unreachable;
  // The start yaw nearest start_yaw_rad from which the first kept yaw is in reach (a vehicle
  // at rest may turn there before it departs; equal to start_yaw_rad when it is in reach).
  double reachable_start_yaw_rad = 0.0;
};

// start_yaw_rad, start_yaw_rate_radps: the vehicle's yaw and yaw rate at the start (a
// re-plan from a state in flight starts with the yaw rate the vehicle has).
YawResult PlanYaw(const Trajectory& trajectory, double start_yaw_rad, const VehicleLimits& limits,
                  const YawOptions& options = {}, double start_yaw_rate_radps = 0.0);

// The exact maximum of |psi'(t)| over a segment with its yaw set (0 without).
double MaxYawRate(const PolynomialSegment& segment);

}  // namespace needle
