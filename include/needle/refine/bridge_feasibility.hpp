#pragma once
// Can any trajectory join two fixed states within the per-axis limits? A sound test of
// impossibility, used to tell which acceleration jumps refinement leaves are forced by the
// fixed segments (Eq. 24) and the limits, and which are its own shortfall.
//
// Refinement (refine.hpp) keeps a position-only span's boundary states (p, v, a) fixed: they
// are the attitude-aware segments' (Eq. 25b-d). A C2 span between them exists within the
// limits only if, on every axis, some jerk profile j(t) with |j| <= j_max takes (p0, v0, a0)
// to (p1, v1, a1) in the span's duration T with |a| <= a_max (a_z >= the floor below) and
// |v| <= v_max on the way. The corridor (Eq. 25f) is left out, which only enlarges the set, so
// "impossible" here means impossible for refinement too, whatever its solver.
//
// The vertical floor. Refinement's exact certificate holds the collective thrust
// |a + g e3| >= min_thrust, a_z + g > 0 and the tilt (|a_xy| <= tan(max_tilt) (a_z + g));
// together they imply a_z + g >= max(0, min_thrust cos(max_tilt)), and with |a_z| <= a_max the
// floor is max(-a_max, max(0, min_thrust cos(max_tilt)) - g) (VerticalAccelerationFloor).
// min_thrust - g, the row refinement's QP holds at its samples, is not implied: a certified
// piece may go below it while it tilts (|a_xy| then carries the thrust).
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
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/refine/refine.hpp"

namespace needle {

struct BridgeFeasibilityOptions {
  int cells = 200;            // N: the jerk's cells over the duration (>= 2)
  double tolerance = 1e-6;    // absolute widening of every constraint (SI units)
  std::string Validate() const;
};

struct BridgeFeasibilityResult {
  Status status = Status::kInvalidInput;  // kSuccess, or invalid options/duration/states
  bool impossible = false;  // proven: no trajectory within the limits joins the states
  int axis = -1;            // the first axis proven impossible (0 x, 1 y, 2 z)
  std::string message;
};

// The lowest vertical acceleration refinement's certificate allows (above), m/s^2.
double VerticalAccelerationFloor(const VehicleLimits& limits);

// `from` and `to` are (p, v, a) per axis: column 0 position, 1 velocity, 2 acceleration.
BridgeFeasibilityResult CheckBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                               double duration_s, const VehicleLimits& limits,
                                               const BridgeFeasibilityOptions& options = {});

// Of the position-only runs of `searched` (maximal) that `refined` leaves with an acceleration
// jump (above kContinuousAccelerationJump at a junction touching the run), how many are
// forced: no trajectory within options.limits joins the run's fixed boundary states (the
// attitude-aware segments' or the start's / goal's, as refinement takes them) at any retiming
// scale from 1 to options.max_retime_scale in steps of kForcedJumpScaleStep, proven by the
// LP above on 200 cells, then on 1000 for what that cannot exclude. `source` maps the
// segments of `refined` to those of `searched` (RefineResult::source_segment).
inline constexpr double kContinuousAccelerationJump = 1e-6;  // m/s^2: solver precision
inline constexpr double kForcedJumpScaleStep = 0.1;
struct ForcedJumpCount {
  std::size_t discontinuous_runs = 0;
  std::size_t forced_runs = 0;
};
ForcedJumpCount CountForcedJumps(const Trajectory& searched, const Trajectory& refined,
                                 const std::vector<std::size_t>& source, const RefineOptions& options);

}  // namespace needle
