#pragma once
// Stage 5: trajectory refinement (paper sec. 3.2.3, Eq. 20-25).
//
// The acceleration-controlled search joins its primitives with jumps in acceleration, hence
// in the commanded attitude. Refinement keeps every attitude-aware segment exactly as searched
// (Eq. 24: bit-identical coefficients; they passed the whole-body check) and re-plans every
// maximal run of position-only segments between the start, the attitude-aware segments and the
// goal as a minimum-jerk problem (Eq. 25): boundary states (p, v, a) matched to the start, the
// goal and the fixed segments (25b-d), C2 continuity inside the run (25e), the searched
// durations (Eq. 20-21), and every piece inside its Pos-SFC with clearance d_safe (25f).
//
// How it is solved (docs/design.md#refinement-solver): quintic Hermite pieces whose free
// variables are the interior junction states, so 25b-e hold by construction and the jerk
// cost has a block-tridiagonal Hessian; Eq. 25f and the per-axis v, a, j limits as sampled
// linear rows, generated lazily (constraint generation); the QP solved by ADMM in the form
// of OSQP (Stellato et al., Math. Prog. Comp. 2020), one banded solve per iteration.
// Hard guarantee, checked after the solve: for every refined piece and every face,
// a^T p(t) - b + d_safe is a quintic whose exact maximum over [0, T] (polynomial_bounds.hpp)
// must be <= 0, and the exact per-axis maxima of |v|, |a|, |j|, the thrust range and the tilt
// must be within the limits (kEnforce); whatever the solver returns, only this certificate
// decides, and no unsafe refined piece is returned. A run that fails is re-solved with twice
// the samples (max_sample_doublings), then retimed, in finer pieces, then split (the options
// below); what still fails keeps its searched segments, counted by cause
// (Stats::fallback_causes: the first failing check, in the order corridor, v, a, j, thrust,
// tilt) and named with its cause per scale in the message. At a fixed run end whose
// acceleration sits at +-a_max the end jerk must point back inside (a QP row), or the
// quintic leaves the limit just after the junction.
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "needle/core/body_shape.hpp"

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"

namespace needle {

// Acceleration imposed at the global start / goal when a run touches them (Eq. 25b).
enum class BoundaryAcceleration {
  kSearched,  // the searched trajectory's own acceleration there (the first/last primitive's)
  kZero,      // hover-like: zero acceleration (gravity excluded)
  // RefineOptions::given_start_acceleration_mps2 / given_goal_acceleration_mps2: the planner
  // sets them to its start and goal states' accelerations (zero at rest, so the same as kZero
  // there; a replan from a moving reference state starts with that state's acceleration).
  kGiven,
};

// Whether the per-axis v, a, j limits bind the refined pieces; the paper's Eq. 25 has none
// (docs/design.md#refinement-limits).
enum class LimitPolicy {
  kEnforce,  // rows in the QP, exact check after; a run that cannot meet them falls back
  kReport,   // not imposed; Stats reports the exact maxima and the pieces beyond the limits
};

struct RefineOptions {
  // Clearance from every Pos-SFC face (Eq. 11, 25f), m; must match the corridor's and the
  // search's. Default: the default body's bounding radius r_s.
  double d_safe_m = std::sqrt(BodyShape::kDefaultHalfLengthX * BodyShape::kDefaultHalfLengthX +
                              BodyShape::kDefaultHalfLengthY * BodyShape::kDefaultHalfLengthY +
                              BodyShape::kDefaultHalfLengthZ * BodyShape::kDefaultHalfLengthZ);
  VehicleLimits limits;  // per-axis v, a, j of the refined pieces (paper sec. 5.2)
  LimitPolicy limit_policy = LimitPolicy::kEnforce;

  // Acceleration at the global start / goal (Eq. 25b): kGiven, the planner's start and goal
  // accelerations (zero at rest) by default (docs/design.md#boundary-acceleration).
  BoundaryAcceleration start_acceleration = BoundaryAcceleration::kGiven;
  BoundaryAcceleration goal_acceleration = BoundaryAcceleration::kGiven;
  Eigen::Vector3d given_start_acceleration_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d given_goal_acceleration_mps2 = Eigen::Vector3d::Zero();

  // Sampling of the constraints inside the QP: at least samples_per_piece per piece, and no
  // two samples further apart than max_sample_interval_s (the shot segment is long).
  int samples_per_piece = 8;
  double max_sample_interval_s = 0.05;
  // The sampled constraints are tightened by this much beyond d_safe, so that the excursion
  // between samples and the solver's tolerance stay inside d_safe (checked exactly after).
  double solver_margin_m = 0.005;
  // A run whose QP solution passes at the samples but fails the exact check is re-solved with
  // twice the samples, this many times.
  int max_sample_doublings = 2;
  // The sampled v, a, j rows are tightened to (1 - limit_margin_fraction) times the limits,
  // for the same reason (the exact check holds the pieces to the limits themselves).
  double limit_margin_fraction = 0.01;

  // Constraint generation: the first QP holds the rows within this distance (m, or the same
  // scaled unit for the derivative rows: v T_ref, a T_ref^2, j T_ref^3 with T_ref the shortest
  // piece) of being active at the searched trajectory (docs/design.md#refinement-solver).
  double activation_distance_m = 0.005;
  int max_constraint_rounds = 12;

  // ADMM (OSQP) parameters.
  int admm_max_iterations = 1000;
  double admm_tolerance = 1e-6;  // absolute and relative residual tolerance
  double admm_rho = 0.1;         // initial step, adapted every admm_check_interval iterations
  double admm_sigma = 1e-6;      // proximal regularisation of the x-update
  double admm_alpha = 1.6;       // over-relaxation, in (0, 2)
  int admm_check_interval = 25;

  // Retiming: a failing run is solved again with its durations scaled by 1, g, g^2, ... and
  // finally max_retime_scale (g = retime_scale_growth), at most retime_admm_max_iterations
  // ADMM iterations per attempt; off: the searched durations (docs/design.md#refinement-retiming).
  bool retime_enabled = true;
  double retime_scale_growth = 1.5;  // scales 1, 1.5, 2.25, 3
  double max_retime_scale = 3.0;
  int retime_admm_max_iterations = 300;
  // Stop retiming a span once a larger scale violates the same limit by more, or leaves its
  // corridor above scale 1.
  bool retime_stop_when_worse = true;

  // A run that fails at every scale keeps its failing segment as searched and refines the
  // parts on either side, up to max_run_splits times (docs/design.md#refinement-splitting).
  bool split_failing_runs = true;
  int max_run_splits = 4;

  // A span whose quintics need more than j_max is solved once more with each segment split
  // into this many equal pieces; 1 = off (docs/design.md#refinement-finer-pieces).
  int finer_pieces_per_segment = 2;
  std::string Validate() const;
};

// The first check a refined attempt failed (the exact certificate's order).
enum class RefineFailure {
  kNone,
  kCorridor,      // a piece leaves its Pos-SFC shrunk by d_safe (Eq. 25f)
  kVelocity,      // per-axis |v| > v_max
  kAcceleration,  // per-axis |a| > a_max
  kJerk,          // per-axis |j| > j_max
  kThrust,        // |a + g e3| outside [min, max] thrust
  kTilt,          // tilt above max_tilt (or a_z + g <= 0)
  kDiverged,      // the solver returned non-finite junction states
  // No acceleration profile within a_max and j_max between the span's end accelerations
  // reaches its velocity change at that duration (screened before the QP: a necessary
  // condition, so the certificate could not have passed either).
  kUnreachable,
};
std::string_view ToString(RefineFailure failure);

// The largest velocity change over duration_s (one axis) of an acceleration profile a(t) with
// a(0) = a0, a(T) = a1, |a| <= max_acceleration and |da/dt| <= max_jerk: it ramps up from a0
// and down to a1 at max_jerk, capped at max_acceleration (a trapezoid, or a triangle when T
// is short); -infinity when no such profile exists (|a1 - a0| > max_jerk T). The smallest is
// -MaxVelocityChange(-a0, -a1, ...). RefineTrajectory screens every attempt with it before
// the QP: a span whose v1 - v0 lies outside that range has no trajectory within the limits
// at that duration (RefineFailure::kUnreachable). Preconditions: |a0|, |a1| <= max_acceleration.
double MaxVelocityChange(double a0, double a1, double duration_s, double max_acceleration_mps2,
                         double max_jerk_mps3);

struct FailureCounts {
  std::size_t corridor = 0;
  std::size_t velocity = 0;
  std::size_t acceleration = 0;
  std::size_t jerk = 0;
  std::size_t thrust = 0;
  std::size_t tilt = 0;
  std::size_t diverged = 0;
  std::size_t unreachable = 0;
  void Add(RefineFailure failure);
  std::size_t total() const {
    return corridor + velocity + acceleration + jerk + thrust + tilt + diverged + unreachable;
  }
};

struct RefineResult {
  Status status = Status::kInvalidInput;
  std::string message;
  // The searched segments in order, each either itself or its refined piece(s): one piece per
  // segment, or finer_pieces_per_segment equal ones, with the segment's type and corridor
  // index; the same durations except in retimed runs.
  Trajectory trajectory;
  // For every segment of `trajectory`, the index of the searched segment it stands for.
  std::vector<std::size_t> source_segment;
  struct Stats {
    std::size_t runs = 0;           // maximal runs of position-only segments
    std::size_t runs_refined = 0;   // wholly replaced by min-jerk quintics
    std::size_t runs_split = 0;     // refined in part, the failing segments kept as searched
    std::size_t runs_fallback = 0;  // wholly kept as searched (corridor or limits unsatisfiable)
    std::size_t spans_refined = 0;  // min-jerk problems certified (whole runs or parts)
    std::size_t segments_kept = 0;  // position-only segments kept as searched
    std::size_t runs_retimed = 0;   // refined with durations scaled by more than 1
    std::size_t spans_in_finer_pieces = 0;  // refined with finer_pieces_per_segment pieces
    double max_retime_scale = 1.0;  // largest scale of a refined run
    double duration_before_s = 0.0; // searched trajectory
    double duration_after_s = 0.0;  // returned trajectory (grows with the retiming)
    std::size_t pieces = 0;         // refined quintic pieces
    double time_ms = 0.0;
    // Largest jumps over the junctions that touch a refined piece (solver precision).
    double max_position_jump = 0.0;
    double max_velocity_jump = 0.0;
    double max_acceleration_jump = 0.0;
    // Jerk cost (Eq. 25a summed over all segments). "before" is the C2 trajectory through the
    // searched junction states (junction acceleration = mean of the two sides), i.e. the
    // solver's starting point, for the refined runs (at the returned durations, the junction
    // velocities and accelerations divided by the scale and its square), plus every other
    // segment as searched;
    // "after" is the returned trajectory's. jerk_cost_searched is the searched trajectory's
    // piecewise integral, which ignores the Dirac impulses of its acceleration jumps.
    double jerk_cost_before = 0.0;
    double jerk_cost_after = 0.0;
    double jerk_cost_searched = 0.0;
    // Exact per-axis maxima over the refined pieces, and how many exceed the limits (always 0
    // under LimitPolicy::kEnforce).
    double max_velocity_mps = 0.0;
    double max_acceleration_mps2 = 0.0;
    double max_jerk_mps3 = 0.0;
    std::size_t pieces_over_limits = 0;
    std::size_t qp_iterations = 0;  // ADMM iterations over all runs and rounds
    std::size_t qp_rows = 0;        // largest working set of sampled rows in any run
    // Where the time goes (summed over runs and attempts; time_ms is the total).
    double zones_ms = 0.0;    // which Pos-SFC holds each stretch of the searched segments
    double solve_ms = 0.0;    // the QP: banded solve, ADMM, row generation
    double certify_ms = 0.0;  // the exact post-solve certificate
    std::size_t attempts = 0;               // QP solves (retiming scales x sample doublings)
    std::size_t attempts_unconstrained = 0; // ... settled by the banded solve alone (no ADMM)
    std::size_t attempts_screened = 0;  // scales rejected before the QP (kUnreachable)
    // Why the spans kept as searched failed: the first check the last attempt (largest
    // scale) failed, once per kept span (a whole run, or one segment split off a run).
    FailureCounts fallback_causes;
  } stats;
};

// Refines `searched` against `corridor`. A position-only segment's corridor_index is the Pos-SFC
// its end point was attributed to; as the search attributes samples in corridor order, the
// segment may start in the polytope the previous segment ended in. A refined piece is therefore
// held (Eq. 25f) in its own polytope if the searched segment lies wholly in it, and otherwise,
// stretch by stretch of its sample grid, in the Pos-SFC of that range holding the searched
// segment there; the exact check is made per stretch. Returns kInvalidInput (with the reason) for invalid options, an empty trajectory, a
// position-only segment without a valid corridor index, or a segment above degree
// kMaxPolynomialDegree; otherwise kSuccess, possibly with fallback runs (see Stats).
RefineResult RefineTrajectory(const Trajectory& searched, const Corridor& corridor,
                              const RefineOptions& options = {});

}  // namespace needle
