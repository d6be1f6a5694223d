#pragma once
// Can any trajectory join two fixed states within the per-axis limits (and, second test,
// inside the corridor)? Sound tests of impossibility, used to tell which acceleration jumps
// refinement leaves are forced by the fixed segments (Eq. 24), the limits and the corridor,
// and which are its own shortfall.
//
// Refinement (refine.hpp) keeps a position-only span's boundary states (p, v, a) fixed: they
// are the attitude-aware segments' (Eq. 25b-d). A C2 span between them (25e) exists within
// the limits only if, on every axis, some jerk profile j(t) with |j| <= j_max takes
// (p0, v0, a0) to (p1, v1, a1) in the span's duration T with |a| <= a_max (a_z >= the floor
// below) and |v| <= v_max on the way.
//
// The vertical floor. Refinement's exact certificate holds the collective thrust
// |a + g e3| >= min_thrust, a_z + g > 0 and the tilt (|a_xy| <= tan(max_tilt) (a_z + g));
// together they imply a_z + g >= max(0, min_thrust cos(max_tilt)), and with |a_z| <= a_max the
// floor is max(-a_max, max(0, min_thrust cos(max_tilt)) - g) (VerticalAccelerationFloor).
// min_thrust - g, the row refinement's QP holds at its samples, is not implied: a certified
// piece may go below it while it tilts (|a_xy| then carries the thrust).
//
// 1. Limits only (CheckBridgeFeasibility). The corridor (Eq. 25f) is left out, which only
// enlarges the set, so "impossible" here means impossible for refinement too, whatever its
// solver and its time allocation inside the duration.
//
// Method: a linear programme per axis in the jerk's integrals over N equal cells,
// c_k = int_cell j dt, |c_k| <= j_max h (h = T / N). The acceleration at the cell ends is
// exact in c; the end velocity and position, and the velocity at the cell ends, are linear in
// c up to a remainder bounded by j_max times a moment of the cell (at most j_max h^2 / 4 per
// cell for v), and each such constraint is widened by its bound. The limits are imposed at
// the cell ends only. Every constraint of the LP is therefore implied by those of the
// continuous problem: if the LP is infeasible (ALGLIB's dual simplex), so is the continuous
// problem. Constraints are widened by a further tolerance so that the LP solver's own
// rounding cannot turn a feasible case into an "impossible" one. The converse does not hold:
// a feasible LP does not prove a bridge exists (the test is one-sided).
//
// 2. Limits and corridor (CheckCorridorBridgeFeasibility). The three axes' jerk cells together
// (3N variables, the same N cells), with the rows of test 1 on every axis, and at every interior
// cell end t_i = i h, for every window [t0, t1] of the given list that holds t_i, the rows of
// the window's polytope shrunk by the margin d_safe (Eq. 25f),
//   A_z p(t_i) <= b_z - d_safe,
// where p(t_i) = p0 + v0 t_i + a0 t_i^2 / 2 + sum_{k < i} c_k (t_i - m_k)^2 / 2 + R_i (m_k the
// cell's midpoint) per axis, |R_i| <= j_max sum_{k < i} ((t_i - m_k) h^2 / 4 + h^3 / 24) (the
// end position's remainder of test 1, with the lever to t_i): each row is widened by
// sum_axis |A_z,axis| |R_i| bound. A window holds t_i if t0 - s <= t_i <= t1 + s
// (s = window_time_slack_s, so that the rounding of window ends and cell ends cannot drop a
// row that is implied or add one that is not); such a row is widened further by
// |A_z|_1 v_max s, the distance a trajectory within v_max per axis covers in s, and by the
// tolerance. Every row is thus implied by "a C2 trajectory between the fixed states
// (Eq. 25b-e), |j| <= j_max everywhere, within the limits at all times, inside each window's
// polytope shrunk by d_safe throughout the window"; an infeasible LP (ALGLIB's dual simplex,
// sparse input) proves that no such trajectory exists. Fixed end positions outside a polytope
// required there are reported as such (boundary_outside_zone) without an LP.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/core/hpolytope.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/refine/refine.hpp"

namespace needle {

struct BridgeFeasibilityOptions {
  int cells = 200;            // N: the jerk's cells over the duration (>= 2)
  double tolerance = 1e-6;    // absolute widening of every constraint (SI units)
  // Corridor test: a window holds a cell end this close to it (s); its rows are widened to
  // match (see above). Covers the rounding of times, nothing more.
  double window_time_slack_s = 1e-9;
  std::string Validate() const;
};

struct BridgeFeasibilityResult {
  Status status = Status::kInvalidInput;  // kSuccess, or invalid options/duration/states
  bool impossible = false;  // proven: no trajectory within the limits joins the states
  int axis = -1;            // limits only: the first axis proven impossible (0 x, 1 y, 2 z)
  bool boundary_outside_zone = false;  // corridor: a fixed end is outside a required polytope
  std::size_t corridor_rows = 0;       // corridor: polytope rows of the LP
  bool solver_failed = false;  // ALGLIB gave up on an LP (degenerate basis): nothing proven by it
  std::string message;
};

// The lowest vertical acceleration refinement's certificate allows (above), m/s^2.
double VerticalAccelerationFloor(const VehicleLimits& limits);

// `from` and `to` are (p, v, a) per axis: column 0 position, 1 velocity, 2 acceleration.
BridgeFeasibilityResult CheckBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                               double duration_s, const VehicleLimits& limits,
                                               const BridgeFeasibilityOptions& options = {});

// A closed window [t_begin_s, t_end_s] of the bridge's time (0 at `from`) throughout which the
// trajectory must lie inside `polytope` shrunk by the margin (Eq. 25f). Not owned.
struct PolytopeWindow {
  double t_begin_s = 0.0;
  double t_end_s = 0.0;
  const HPolytope* polytope = nullptr;
};

// Test 2 of the header: the limits, and the windows' polytopes shrunk by margin_m (d_safe).
// Windows may reach outside [0, duration_s]; only cell ends inside count.
BridgeFeasibilityResult CheckCorridorBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                                       double duration_s, const VehicleLimits& limits,
                                                       const std::vector<PolytopeWindow>& windows,
                                                       double margin_m,
                                                       const BridgeFeasibilityOptions& options = {});

// Of the position-only runs of `searched` (maximal) that `refined` leaves with an acceleration
// jump (above kContinuousAccelerationJump at a junction touching the run), how many are
// forced. `source` maps the segments of `refined` to those of `searched`
// (RefineResult::source_segment); `corridor` and `options` are those refinement ran with.
//
// forced_runs (limits only): no trajectory within options.limits joins the run's fixed
// boundary states (the attitude-aware segments' or the start's / goal's, as refinement takes
// them) at any retiming scale from 1 to options.max_retime_scale in steps of
// kForcedJumpScaleStep, proven by test 1 on 200 cells, then on 1000 for what that cannot
// exclude.
//
// forced_with_corridor_runs: at every scale s of that grid and of refinement's own retiming
// schedule (1, g, g^2, ..., max_retime_scale), test 1 or test 2 proves (test 1 on 200 cells,
// test 2 on 200 and 400, test 1 on 1000) that no trajectory exists that refinement's
// exact certificate could accept for the whole run at s: C2 between the run's fixed boundary
// states (Eq. 24, 25b-e), the run's segments scaled uniformly by s (refinement's retiming,
// which fixes the junction times inside the run), within the limits its certificate holds, and
// inside the polytope of refinement's zone assignment shrunk by d_safe (Eq. 25f) at all times.
// The zone assignment is refinement's (IntervalPolytopes on each searched segment, by fraction
// of the segment's duration, refine_internal) for every sample count it may use at s (each of
// the max_sample_doublings doublings, with one piece per segment and, where refinement tries
// them, finer_pieces_per_segment pieces); a polytope is required at a time only if every one of
// these assignments requires it there (at a junction or a change of zone, both neighbours'),
// so the proof holds whichever of them refinement's attempt used. What is proven is therefore
// specific to refinement's formulation: its uniform-scaling time allocation and its zone
// assignment. Not covered: splitting a failing run (split_failing_runs keeps a segment as
// searched, which need not lie in its zones with d_safe), non-uniform retiming, other zone
// assignments, scales off the grid and the schedule. A run counted in forced_runs is missing
// here only if a schedule scale off the 0.1 grid is not proven.
inline constexpr double kContinuousAccelerationJump = 1e-6;  // m/s^2: solver precision
inline constexpr double kForcedJumpScaleStep = 0.1;
struct ForcedJumpCount {
  std::size_t discontinuous_runs = 0;
  std::size_t forced_runs = 0;                // limits only
  std::size_t forced_with_corridor_runs = 0;  // limits, or limits and corridor, at every scale
  std::size_t boundary_outside_zone_runs = 0; // of those: a fixed end outside its own zone
  std::size_t solver_failures = 0;            // LPs ALGLIB gave up on (each counts as unproven)
};
ForcedJumpCount CountForcedJumps(const Trajectory& searched, const Trajectory& refined,
                                 const std::vector<std::size_t>& source, const Corridor& corridor,
                                 const RefineOptions& options);

}  // namespace needle
