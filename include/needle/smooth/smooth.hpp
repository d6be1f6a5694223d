#pragma once
// Stage 6: whole-body smoothing. What refinement (sec. 3.2.3) keeps as searched, the
// attitude-aware chains of constant-acceleration primitives (Eq. 24) and the runs it could
// not refine within the limits, still joins with steps in acceleration, hence in attitude,
// that no vehicle flies. This stage removes them, first by corner rounding: the trajectory
// blend_s before and after a discontinuity is replaced by the minimum-jerk quintic between
// those two states, checked as the search checks (limits, body rate, the hierarchical corridor
// check); the shortest blend that passes is kept. Steps the search bounds (a few m/s^2) round
// off in 0.1-0.2 s with a deviation of millimetres. What is left gets a window of the
// trajectory around it (window_margin_s on either side, or up to the start / goal, never
// across a passage crossing, passage.hpp, whose states are kept), re-planned as a whole-body
// trajectory optimisation between the window's fixed boundary states, seeded by what it
// replaces at the planned yaw (optimize/window.hpp), and certified. A window that cannot be
// certified keeps the trajectory it had, and the result says which junctions stay
// discontinuous. Last, jerk easing: where a crossing (zero jerk), the start or the goal is met
// with a jerk step, that is a body-rate step (Eq. 33), the stretch next to it becomes the
// minimum-snap septic that matches p, v, a and j at both ends (docs/design.md#jerk-easing).
#include <cstddef>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/optimize/window.hpp"

namespace needle {

struct SmoothOptions {
  bool enabled = true;
  // A junction whose p, v or a differ by more than this (per axis, m, m/s, m/s^2) is
  // discontinuous.
  double junction_tolerance = 1e-6;
  // C2 trajectory taken into a window on either side of its discontinuous junctions, s.
  double window_margin_s = 0.4;
  // Corner rounding first: the quintic windows tried around a discontinuity, s either side
  // (the shortest that passes is taken), and the resolution of their corridor check, s.
  std::vector<double> blend_durations_s = {0.1, 0.15, 0.2, 0.3};
  double blend_check_resolution_s = 0.01;
  // Jerk easing, last: where a crossing (or the start, or the goal) is met with a jerk step
  // above ease_jerk_tolerance_mps3, that is a body-rate step (Eq. 33: omega ~ j_perp / c, 12
  // rad/s for a 30 m/s^3 step at a crossing's 2.5 m/s^2 of thrust) that the vehicle's attitude
  // loop can only follow late, the stretch this long (s; the first that passes) before (after)
  // it becomes the minimum-snap septic that matches p, v, a and j at both ends, certified
  // position-only in the corridor within the limits. Empty: no easing.
  std::vector<double> ease_durations_s = {0.2, 0.15, 0.1};
  double ease_jerk_tolerance_mps3 = 1.0;
  // Share of the body-rate limit the septic's tilt rate may reach: it brings the rate the
  // join ended with down to the crossing's zero in the time the join had, so it peaks higher
  // than the step it removes (14-15 rad/s for the 0.50 m gap's 11.5 rad/s step). The yaw,
  // planned after, adds at most its own limit (3 rad/s) at right angles.
  double ease_tilt_rate_share = 0.85;
  // A guard for the whole stage, ms: the work is bounded by the windows' iteration counts
  // (optimize/window.hpp), so the result does not depend on the machine's speed.
  double time_budget_ms = 1000.0;
  // The re-planning of one window (optimize/window.hpp), with fewer iterations than a passage
  // join: on forest seeds 1..6 the same windows succeed as with 4 x 400, in a seventh of the
  // time (~0.1 s instead of up to 1 s per plan).
  WholeBodyWindowOptions window{.max_penalty_rounds = 2, .max_iterations = 100};

  std::string Validate() const;  // "" or the offending field and constraint
};

struct SmoothResult {
  Status status = Status::kInvalidInput;
  std::string message;
  Trajectory trajectory;
  // For every segment of `trajectory`, the index of the input segment it stands for (a
  // window's pieces: the input segment their seed came from).
  std::vector<std::size_t> source_segment;
  struct Stats {
    std::size_t discontinuous_junctions = 0;  // in the input
    std::size_t junctions_rounded = 0;        // removed by corner rounding
    std::size_t windows = 0;
    std::size_t windows_smoothed = 0;
    std::size_t remaining_discontinuities = 0;  // junctions still discontinuous
    std::size_t iterations = 0;                 // L-BFGS, all windows
    std::size_t jerk_steps_eased = 0;           // junctions made C3 by jerk easing
    double max_acceleration_jump_mps2 = 0.0;    // of the result
    double time_ms = 0.0;
  } stats;
};

// start / goal: the plan's boundary states (their p, v, a bound the first / last window).
// `d_safe_m` is the position-only clearance (Eq. 11) the corridor and the search used.
// Invalid options, a trajectory without corridor indices or states that are not finite give
// kInvalidInput; otherwise kSuccess, with stats.remaining_discontinuities > 0 and the
// message naming them where a window could not be smoothed.
SmoothResult SmoothTrajectory(const Trajectory& trajectory, const Corridor& corridor,
                              const State& start, const State& goal, const BodyShape& body,
                              const VehicleLimits& limits, double d_safe_m,
                              const SmoothOptions& options);

}  // namespace needle
