#pragma once
// Stage 4: passage crossings, between the search and refinement.
//
// The search crosses an Att-SFC with a chain of constant-acceleration primitives whose
// accelerations, hence attitudes, step by up to 2 a_max from one primitive to the next
// (sec. 3.1); refinement keeps such chains as they are (Eq. 24), so no vehicle could fly
// them. This stage replaces each chain by ONE constant-acceleration primitive, a crossing,
// during which the attitude (and the yaw) is constant, and lets the position-only runs on
// either side do all the turning:
//
//   p(t) = p_m + v_m t + a_p t^2 / 2,   t in [-T/2, T/2],   R = R(a_p, psi_p) (sec. 2.1).
//
// - a_p holds the body's thin axis z_b close to the passage's thin axis n (the shortest axis
//   of the Att-SFC's inscribed ellipsoid, stored by the corridor), within the tilt limit,
//   rolled by a few steps about the travel direction d, at a few collective thrusts: at low
//   thrust a large roll is a small acceleration, and the sideways drift a_p T^2 / 8 across
//   the crossing is small.
// - For a given (a_p, psi_p, T) the body is a rigid translating shape, so "every vertex
//   inside the Att-SFC for all t" is, per face f, n_f^T p(t) + h_f <= b_f with h_f the
//   support of the rotated body: quadratic in t and linear in (p_m, v_m). The crossing must
//   also start and end with the centre d_safe inside the neighbouring Pos-SFCs (Eq. 11), so
//   that everything outside it is position-only and free to turn the attitude. With the
//   face rows sampled in t (made rigorous by the parabola's deviation from its chords) this
//   is a small convex QP in (p_m, v_m, s): maximise the room s up to margin_m, keep v_m
//   near the search's crossing velocity (control/dense_qp.hpp solves it). Candidates
//   (a_p, T) are tried in order until one leaves margin_m; then the crossing is certified
//   exactly (the maximum of each face's quadratic).
// - The crossing is joined to the trajectory by LQMT shots (the search's own connection,
//   sec. 3.2.2, Eq. 20-21) from a searched junction before it and to one after it (or the
//   goal), checked position-only in the corridor; refinement then makes those runs C2 and
//   matches the crossing's (p, v, a_p) at both ends (Eq. 25c-d).
// A chain whose crossing or shots cannot be found stays as searched, and the message says so.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/collision/hierarchical_check.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/optimize/whole_body_objective.hpp"
#include "needle/optimize/window.hpp"

namespace needle {

struct PassageOptions {
  bool enabled = true;
  // Room the crossing aims to leave between the body and every Att-SFC face, m; a crossing
  // with less than min_margin_m is refused. The room is what the tracking controller may
  // use inside the passage.
  double margin_m = 0.05;
  double min_margin_m = 0.01;
  // Beyond d_safe at the crossing's ends, m.
  double entry_margin_m = 0.01;
  // Crossing speeds tried (m/s, in this order): T = L / speed with L the length between the
  // neighbouring Pos-SFCs' d_safe regions along the travel direction.
  std::vector<double> speeds_mps = {3.0, 4.0, 2.5, 5.0, 2.0, 6.0};
  // Collective thrusts tried (m/s^2, in this order, clamped into the limits).
  std::vector<double> thrusts_mps2 = {4.0, 3.0, 6.0, 8.0, 2.5, 11.0};
  double roll_step_rad = 0.0873;  // 5 deg
  int roll_steps = 2;             // rolls k roll_step_rad, |k| <= roll_steps, about d
  int face_samples = 8;           // samples of each face row over the crossing
  // Shots into and out of the crossing start at searched junctions at least this long
  // before (after) it, and at most max_shot_candidates of them are tried.
  double min_shot_duration_s = 0.3;
  int max_shot_candidates = 12;
  double shot_duration_step = 0.25;  // as SearchOptions::shot_duration_step
  int max_shot_duration_steps = 12;
  double time_resolution_s = 0.02;   // sampling of the shots' corridor checks
  double limit_margin_fraction = 0.05;  // a_p and the crossing's speed keep this below the limits
  // The joins of the crossings to each other, the start and the goal: whole-body re-planning
  // of the search's LQMT shot between them (optimize/window.hpp).
  WholeBodyWindowOptions connection;
  int max_quintic_candidates = 24;   // crossings (best first) tried with quintic joins
  // Shares of the body-rate limit a quintic join's tilt rate may reach, tried in this order
  // (each over the candidates) before joins are re-planned whole-body: the gentle share first
  // (the 40 deg window flies without contact only with its gentler turn), the steeper where no
  // gentle quintic exists (the 0.50 m gap: 3 ms instead of ~190 ms of re-planned windows).
  std::vector<double> join_tilt_rate_shares = {kTiltRateShare, 0.85};
  int max_optimised_candidates = 3;  // then those that get re-planned joins
  // A guard for the whole stage, ms: the work is bounded by the counts above (so the result
  // does not depend on the machine's speed), this only stops a pathological case.
  double time_budget_ms = 2000.0;

  std::string Validate() const;  // "" or the offending field and constraint
};

struct PassageResult {
  Status status = Status::kInvalidInput;
  std::string message;
  // The searched trajectory with every designed crossing in place: position-only shots, the
  // crossing (kAttitudeAware, its Att-SFC's index, its constant yaw set), position-only shots.
  Trajectory trajectory;
  struct Stats {
    std::size_t passages = 0;   // Att-SFCs the searched trajectory crosses
    std::size_t crossings = 0;  // replaced by a crossing
    std::size_t candidates_tried = 0;
    double min_margin_m = 0.0;  // least room of a crossing to its Att-SFC
    double time_ms = 0.0;
  } stats;
};

// The minimum-jerk quintic from `from` to `to`, matching p, v and a at both ends over
// duration_s (one piece per axis; the unconstrained optimum of Eq. 25's cost between them).
PolynomialSegment MinimumJerkQuintic(const State& from, const State& to, double duration_s);

// The minimum-snap septic from `from` to `to`, matching p, v, a and j at both ends over
// duration_s: where a join meets a crossing with the crossing's zero jerk, the body rate
// (Eq. 33: omega ~ j_perp / c) runs down to the crossing's zero instead of stepping to it.
PolynomialSegment MinimumSnapSeptic(const State& from, const State& to, double duration_s);

// The largest tilt rate |omega_xy| = |(I - z_b z_b^T) j| / c (Eq. 33) of a segment, sampled
// every 5 ms: the body rate its positions ask for, before the yaw adds its own.
double SampledTiltRate(const PolynomialSegment& segment);

// A C2 join of two states that needs no refinement: the shortest MinimumJerkQuintic, from
// min_duration_s growing by 12 % up to max_duration_s, within the limits shrunk by `keep`
// (thrust and tilt included) and the tilt rate within kTiltRateShare of the body-rate limit,
// inside the corridor from polytope `first` to `last` by the search's hierarchical check
// (`check`: the centre with d_safe, or the vertices where the centre lacks it); typed by that
// check and indexed by the polytope it ends in. nullopt when no duration passes.
std::optional<PolynomialSegment> QuinticJoin(const State& from, const State& to, double min_duration_s,
                                             double max_duration_s, std::size_t first, std::size_t last,
                                             const Corridor& corridor, const BodyShape& body,
                                             const VehicleLimits& limits, double keep,
                                             const HierarchicalCheckOptions& check,
                                             double tilt_rate_share = kTiltRateShare);

// `join` within the limits shrunk by `keep` (thrust and tilt included), its tilt rate within
// tilt_rate_share of the body-rate limit, and inside the corridor from polytope `first` to
// `last` by the search's hierarchical check at `yaw` where vertices are checked; typed by that
// check and indexed by the polytope it ends in. nullopt when any of these fails.
std::optional<PolynomialSegment> CertifyJoin(const PolynomialSegment& join, double yaw, std::size_t first,
                                             std::size_t last, const Corridor& corridor, const BodyShape& body,
                                             const VehicleLimits& limits, double keep,
                                             const HierarchicalCheckOptions& check,
                                             double tilt_rate_share = kTiltRateShare);

// `searched`: the search's trajectory (every segment with its corridor index); d_safe_m: the
// corridor's position-only clearance; start.yaw: the yaw fallback of the search's checks;
// rho: the search's time penalty (Eq. 19), for the shots.
PassageResult PlanPassages(const Trajectory& searched, const Corridor& corridor, const State& start,
                           const State& goal, const BodyShape& body, const VehicleLimits& limits,
                           double d_safe_m, double rho, const PassageOptions& options);

}  // namespace needle
