#pragma once
// Whole-body re-planning of a stretch of trajectory between two fixed states, used by the
// passage stage (to join its crossings, passage.hpp) and by smoothing (to remove the steps
// refinement keeps, smooth.hpp):
//
//   min  int ||p'''||^2 dt + rho sum_i T_i + chi sum_i int P_i(t) dt
//
// over MINCO s = 3 pieces (minco.hpp, Wang et al., IEEE T-RO 2022) with the boundary states
// (p, v, a) fixed, so the result is C2 at its ends and C4 inside. P_i is the cubic penalty of
// piece i's own check, the hierarchy of the search (sec. 3.2.2): a piece whose seed passed the
// position-only check keeps its centre d_safe inside its Pos-SFC (Eq. 11); any other keeps
// every body vertex at the flatness attitude inside its polytope (Eq. 14), at the yaw its seed
// carries (a cubic Hermite between the seed's yaw and yaw rate at the piece's ends, stretched
// with the piece); plus per-axis v, a, j, thrust, tilt and the tilt rate |omega_xy| (Eq. 33)
// against limits.max_body_rate_radps. The durations are free (time-weighted), so a stretch
// gets the time its attitude needs to turn within j_max.
//
// Pieces: the seed's segments cut into pieces of at most max_piece_duration_s, each held in
// the first polytope (from the previous piece's, in corridor order) whose check its seed
// passes, centre first for a position-only seed; a piece that fits no single polytope is
// halved, and one that still fits none gets the least violated.
//
// Nothing is returned on trust: the result is certified piece by piece. Position-only pieces
// exactly (polynomial maxima of every face row, refine/polynomial_bounds.hpp); vertex-checked
// pieces by samples with a rigorous bound of the body's motion between them
// (whole_body_certificate.hpp); v, a, j, thrust and tilt exactly; body and yaw rates at the
// samples. The optimiser stops at the first iterate that passes (tested every certify_every
// iterations: only feasibility is asked for, so the jerk and time terms need not converge,
// and the result stays near its seed); a round that ends without one raises the penalty
// weight and optimises again, up to max_penalty_rounds rounds.
#include <chrono>
#include <optional>
#include <string>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"

namespace needle {

struct WholeBodyWindowOptions {
  double max_piece_duration_s = 0.25;  // seed segments are cut into pieces of at most this, s
  // The seed's durations times this are the initial ones (a seed with steps in acceleration
  // needs time to turn them smoothly).
  double initial_duration_scale = 1.0;
  double time_weight = 1024.0;         // rho: cost per second (Fast-Racing's, sec. 5.2)
  double penalty_weight = 1.0e4;       // chi of the first round
  double penalty_growth = 10.0;        // chi's factor per further round
  int max_penalty_rounds = 4;
  int samples_per_piece = 16;           // kappa: penalty samples per piece
  double vertex_margin_m = 0.02;        // the penalty pushes vertices this far inside
  double centre_margin_m = 0.005;       // and the centre this far beyond d_safe
  double limit_margin_fraction = 0.05;  // the penalties use limit * (1 - this)
  int max_iterations = 400;             // L-BFGS iterations per round
  int certify_every = 20;               // L-BFGS iterations between certificate tests
  // Certificate sampling of vertex-checked pieces, s (halved where the bound needs it, down
  // to certificate_min_step_s).
  double certificate_step_s = 0.004;
  double certificate_min_step_s = 1.0e-4;

  std::string Validate() const;  // "" or the offending field and constraint
};

struct WholeBodyWindowResult {
  std::optional<Trajectory> trajectory;  // certified; pieces typed and indexed, vertex pieces with yaw
  std::vector<std::size_t> source_segment;  // per piece: the seed segment it came from
  std::string failure;                   // why not, when nullopt
  std::size_t iterations = 0;            // L-BFGS, all rounds
  bool timed_out = false;
};

// head / tail: the fixed states at the seed's ends. `seed`: segments with corridor indices;
// a vertex-checked (kAttitudeAware) seed segment must carry its yaw; a position-only one may.
// `first_polytope`: the polytope the head state was attributed to.
WholeBodyWindowResult ReplanWindow(const Trajectory& seed, const State& head, const State& tail,
                                   std::size_t first_polytope, const Corridor& corridor, const BodyShape& body,
                                   const VehicleLimits& limits, double d_safe_m,
                                   const WholeBodyWindowOptions& options,
                                   std::chrono::steady_clock::time_point deadline);

}  // namespace needle
