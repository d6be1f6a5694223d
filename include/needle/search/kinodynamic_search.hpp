#pragma once
// Stage 3: whole-body kinodynamic A* (paper sec. 3.1, 3.2.2, Algorithm 1) and the Base-A
// baseline (Liu et al. 2018 RA-L) on one engine. The engine knows a PrimitiveValidator,
// not the world: SearchHierarchical plugs in the corridor's hierarchical checks,
// SearchBaseA the ellipsoid-against-KD-tree checks.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/map/obstacle_map.hpp"
#include "needle/search/primitive_validator.hpp"

namespace needle {

struct SearchOptions {
  // s of Eq. 15: 2 = acceleration control (needle), 3 = jerk control (Base-A).
  int integrator_order = 2;
  // u_max of Eq. 15; unset: limits.max_acceleration_mps2 (s = 2) or max_jerk_mps3 (s = 3).
  std::optional<double> max_input;
  int input_samples_per_side = 2;       // r: (2r + 1)^3 inputs on a lattice of u_max / r
  // Bounded acceleration steps (s = 2; a departure from the paper, whose lattice lets one
  // primitive follow another with any input, steps of up to 2 u_max per axis). In a corridor
  // without attitude-aware polytopes (the forest), a successor's input may differ from the
  // node's acceleration by at most max_acceleration_step_mps2 per axis (the root's
  // acceleration is the start's, 0 at rest). Why: an acceleration step is an attitude step,
  // and the fixed, vertex-checked chains refinement keeps (Eq. 24) carry the steps of up to
  // 28 m/s^2 that a jerk-limited vehicle cannot follow. Measured (`needle fly forest --seed
  // N`, N = 1..20, DF-MPC on the MuJoCo vehicle): with the paper's lattice 20/20 plans verify
  // but 6/20 fly without contact (7/20 with ReferenceOptions::yaw_symmetry_period_rad; two
  // diverge); with steps <= 5 m/s^2 (one lattice spacing, u_max / r) 20/20 verify and 19/20
  // fly without contact (seed 6 falls back, below), te median 6.55 -> 8.28 s (`needle bench
  // flight`); <= 10 m/s^2: 13/20 clean, te 7.32 s. Not with passages: bounded
  // 0.1 s approach primitives land in their parent's velocity cell (gaps and windows find no
  // path); bounded only after the last passage, the office's search ran out of its share of
  // the budget before that passage; and a passage's flight is limited by its own
  // attitude-aware chain, which the bound does not touch.
  bool bound_acceleration_steps = true;
  double max_acceleration_step_mps2 = 5.0;
  // The bounded search gets this share of time_budget_ms; if it finds nothing (the bound
  // prunes states that hybrid-A*'s duplicate cells cannot give back: forest seed 6), the rest
  // goes to the paper's lattice (Stats::acceleration_steps_bounded false). 1: bounded or nothing.
  double acceleration_step_budget_fraction = 0.25;
  // tau of the paper (0.2 s), away from attitude-aware polytopes; see approach_*.
  double primitive_duration_s = 0.2;
  // tau on the approach to an attitude-aware polytope: 0.1 s where the centre is within
  // approach_distance_m of the seed of the next Att-SFC (PrimitiveValidator::
  // DistanceToAttitudeAware). Departure from the paper (0.2 s everywhere). Why: the 0.2 s
  // lattice places the approach to a narrow gap 0.1 m apart at the entrance speed and the
  // search does not find the few-cm window of centre positions a rolled body needs (gap
  // 0.50 m: ~7000 expansions at 0.2 s, 23 at 0.1 s; at 0.2 s the 0.50 m gap and the 35 /
  // 55 deg windows time out). Why not 0.1 s everywhere (session 3): in the forest, with no
  // Att-SFC, it doubles the depth of the search (forest seeds 1..10: ~2300 expansions and
  // ~75 ms search median at 0.1 s, see bench/search_bench). Off: approach_distance_m 0.
  double approach_primitive_duration_s = 0.1;
  double approach_distance_m = 3.0;
  std::optional<double> time_penalty;   // rho of Eq. 19; unset: 4 u_max^2 (sec. 5.2)
  double time_resolution_s = 0.02;      // res: collision-check sampling (0.02 / 0.05 s)
  // f = g + w h. w = 1 keeps the LQMT heuristic admissible (optimal w.r.t. the lattice);
  // w > 1 trades optimality for fewer expansions. Departure from the paper (which does
  // not state a weight): 2. Why: the LQMT heuristic ignores the obstacles and the need to
  // roll, so with w = 1 the search fills the whole lattice ahead of a narrow passage
  // (gap 0.65 m: no path within 1 s at w = 1; ~10 expansions at w = 2). 5, not 2: over the
  // forest's 40 m the w = 2 search spent its 1 s (~5000 expansions) before 1/2 of the
  // corridor (forest seeds 2, 3: max region 12 / 9 of 24 / 28; w = 5 with the cells below:
  // both planned in 0.3 / 0.7 s). 10, not 5, with route_heuristic_lqmt: that term already
  // charges the turns ahead, and w = 10 halves the expansions where w = 5 still piled up
  // (forest seeds 1..20, all verified: median 3332 -> 2651, max 16350 -> 5819, te median
  // 6.35 -> 6.34 s; gap 0.65: 99 -> 64; window 45: 86 -> 47). BaseAOptions() keeps w = 1.
  double heuristic_weight = 10.0;
  // Route term of the heuristic: h = max(LQMT to the goal, rho L / v_max), L the length of
  // the corridor route still to go (PrimitiveValidator::RemainingRouteLength). Departure
  // from the paper (LQMT alone): the LQMT heuristic pulls straight at the goal, so where the
  // route turns away (the office's doorways) the weighted search piles up nodes against the
  // wall nearest the goal. rho L / v_max is the time penalty of flying the route at v_max;
  // it is no lower bound when the corridor allows shortcuts (the weighted search is not
  // optimal anyway). Off: LQMT only.
  bool route_heuristic = true;
  // The route term with the dynamics (s = 2, needs route_heuristic): the L above measured
  // from the next route anchors e_j (PrimitiveValidator::RouteAnchorsAhead), and the way
  // to an anchor costed as the LQMT optimum to that point with the velocity there left free
  // (SolveLqmtFreeVelocity), at least rho |e_j - p| / v_max:
  //   h_route = min_j max(J_free(x -> e_j), rho |e_j - p| / v_max) + rho L_j / v_max.
  // Why: the length-only term rewards speed alone (each 0.1 s at v_max lowers w h by w rho
  // v_max tau / v_max = 5 x 40, g rises by 40), so the weighted search reaches every bend
  // of the corridor at v_max, overshoots it, and then expands the whole basin of fast
  // states that cannot turn (forest seed 1: ~1100 expansions behind one bend; office:
  // 11000 at one doorway). J_free is the effort of turning the velocity towards the
  // anchor, which a state heading past it pays in its heuristic before it is expanded.
  // Off: the length-only term.
  bool route_heuristic_lqmt = true;
  // Duplicate detection: nodes are the same when region, position cell, velocity cell
  // (and acceleration cell for s = 3) agree. These cells apply outside attitude-critical
  // nodes (Pos-SFCs, where d_safe already leaves room). Coarser than Liu et al.'s
  // implementation, which compares lattice states rounded to 0.01 m and 0.1 m/s (see
  // BaseAOptions). 0.1 m x 0.5 m/s made a 40 m route a state space the budget
  // cannot cover (see heuristic_weight). 0.75, not 0.5, with the dynamic route term and
  // w = 10 (forest seeds 1..20, all verified: median expansions 2651 -> 1778, max 5819 ->
  // 4632, te median 6.34 -> 6.36 s; held-out seeds 21..30: median 1420 -> 1106, max 13070
  // -> 10565; gap and window scenes unchanged within +-1 expansion). A velocity cell wider
  // than one primitive's largest velocity change (u_max tau = 1 m/s) makes the successors
  // of a node duplicates of their closed parent: velocity_cell_mps 1.5 leaves the forest
  // with "no path" after 27 expansions.
  double position_cell_m = 0.75;
  double velocity_cell_mps = 1.0;
  double acceleration_cell_mps2 = 1.0;
  double time_budget_ms = 1000.0;
  std::size_t max_nodes = 200000;       // node budget: nodes created (memory bound)
  // d_safe (Eq. 11) in Pos-SFCs; unset: the body's bounding radius r_s, which makes a
  // position-only check a whole-body guarantee.
  std::optional<double> pos_safe_distance_m;
  // HierarchicalCheckOptions::pos_vertex_fallback (a departure from the paper, see there).
  bool pos_vertex_fallback = true;
  // Base-A: obstacle points as balls of this radius; unset: the map's voxel
  // half-diagonal (conservative for voxels). 0 is the paper's point test.
  std::optional<double> obstacle_point_radius_m;
  double min_heading_speed_mps = 0.1;   // yaw follows the heading above this speed
  // Corridor order (sec. 3.2.2: a primitive stays in its polytope or enters the next).
  // Departure: a sample that fits neither may belong to a polytope up to this many ahead,
  // so a primitive may pass a polytope too thin to hold the centre with d_safe (short seeds
  // between close guide vertices give such slivers). 1: the paper's rule.
  std::size_t region_lookahead = 3;
  // SearchHierarchical: before searching, CheckCorridorPassage (necessary condition: every
  // junction the search must cross holds the ball every body pose covers); a corridor that
  // fails it gives kNoPath at once, naming the last polytope the body can reach. Why: the
  // office's corridor has a doorway (Att-SFCs 35/36) whose two polytopes overlap in a
  // 0.13 m sliver, which no pose of the 0.15 m thick body fits; the search spent its whole
  // budget before it. Off: search regardless.
  bool check_corridor_passage = true;
  // The shot: the LQMT optimum t_opt ignores the limits and, with rho = 4 u_max^2, is
  // mostly too aggressive for them. The shot therefore tries T = t_opt (1 + k step),
  // k = 0..max_shot_duration_steps, and keeps the first T whose minimum-effort polynomial
  // meets the limits; only that one is collision-checked. 0 steps: t_opt only.
  double shot_duration_step = 0.25;
  int max_shot_duration_steps = 8;

  // The attitude-aware lattice. Departure from the paper (one lattice, r = 2, tau = 0.2 s,
  // everywhere): the successors of a node the validator calls attitude-critical (in an
  // Att-SFC, or with the centre already inside the Att-SFC that comes next) use a finer
  // input lattice, shorter primitives and finer duplicate cells; everywhere else the
  // paper's lattice. Why: a gap narrower than the span needs roll phi with
  // tan phi = a_x / (a_z + g) held for the whole traversal (body length + wall thickness);
  // the 0.50 m gap needs ~72 deg, i.e. a_z + g near the minimum thrust, which the r = 2
  // lattice (a_z in {0, -5, ...}) cannot express (a_z = -7.5 needs u_max / 4), and the
  // rolled body accelerates sideways at a_x, so the centre's window (a few cm) is missed by
  // a 0.2 s / 0.1 m lattice. Off: the paper's single lattice.
  bool att_lattice_enabled = true;
  // r in attitude-critical nodes: 4 (a lattice step of u_max / 4 = 2.5 m/s^2). Why not the
  // paper's 2: the 0.50 m gap needs a_z = -7.5 (a_z + g near the minimum thrust) to roll
  // ~72 deg. Why not finer (8, session 3): 17^3 instead of 9^3 inputs per expansion; the
  // rolls the lattice lacks come from the passage inputs below.
  int att_input_samples_per_side = 4;
  // Passage inputs. Departure from the paper (a lattice only): an attitude-critical
  // expansion also tries the accelerations that hold the body's thin axis (body z) along
  // the passage's thin axis z_p (PrimitiveValidator::PassageAxes: the shortest axis of the
  // Att-SFC's maximum-volume inscribed ellipsoid), rolled about the travel direction d by
  // k att_passage_roll_step_rad (|k| <= att_passage_roll_steps), at
  // att_passage_thrust_levels collective thrusts c spread over [c_min, c_max], plus an
  // along-track part of m u_max / r (|m| <= att_passage_travel_steps):
  //   a = c R_d(k step) z_p - g e3 + m (u_max / r) d
  // (the thrust direction of Eq. 3 is then R_d(k step) z_p). Why: a window at 35 or 55 deg
  // must be crossed rolled to its inclination with little sideways acceleration (the
  // Att-SFC leaves the rolled body ~2 cm), i.e. tan(phi) = a_y / (a_z + g) at one exact
  // ratio; the r = 4 lattice has no such input (both windows timed out with 8 s), r = 8
  // has (session 3) at 17^3 inputs per expansion. The passage inputs add at most
  // 5 x 10 x 3 = 150 inputs to the 9^3 and contain the roll the passage's shape asks for:
  // window 35 / 55 deg with r = 4 plus these: 2 / 17 attitude-critical expansions, 2.5k / 13k
  // primitives checked (r = 8: 5 / 13 expansions, 23k / 57k primitives). Off: the lattice only.
  bool att_passage_inputs = true;
  double att_passage_roll_step_rad = 0.0436;  // 2.5 deg
  int att_passage_roll_steps = 2;
  int att_passage_thrust_levels = 10;
  int att_passage_travel_steps = 1;
  double att_primitive_duration_s = 0.1;  // tau in attitude-critical nodes
  double att_position_cell_m = 0.05;
  double att_velocity_cell_mps = 0.25;
  // Attitude-aware primitives as acceleration ramps (s = 2 only). Departure from the paper
  // (constant acceleration everywhere): in an attitude-critical node, and in one reached by an
  // attitude-aware segment (so that two attitude-aware segments never meet with a step), the
  // lattice input u is
  // the acceleration reached at the END of the primitive, approached linearly from the
  // node's acceleration a0 with constant jerk (u - a0) / tau, |u - a0| <= j_max tau per axis;
  // the node's acceleration joins its duplicate key (cells of u_max / r), and its shot is
  // the s = 3 LQMT polynomial from (p, v, a0). Why: the attitude follows the acceleration
  // (sec. 2.1), so constant-acceleration primitives meet with instant attitude flips, and
  // inside the attitude-aware segments, which refinement keeps as searched (Eq. 24), no
  // vehicle can follow them (the MPC flying the 0.65 m gap plan, with steps of up to
  // 17.5 m/s^2 there, touched the wall). Ramps keep the acceleration, hence the attitude,
  // continuous through the passage, with jerk within j_max. Their effort in Eq. 19 is the
  // exact integral of ||a(t)||^2: tau (|a0|^2 + a0.u + |u|^2) / 3, so the s = 2 LQMT heuristic
  // stays a lower bound. Off by default (the paper's constant-acceleration primitives):
  // measured in this tree, ramps plan the 0.65 m gap and the 45 deg window acceleration-
  // continuously, but no ramp solution exists for the 0.50 m gap (it needs ~70 deg held at
  // > 5 m/s, and j_max makes the roll-in too slow), and in the forest the ramp search used
  // its whole share of the budget on 2 of 3 seeds before falling back; and the flown 0.65 m
  // plan still touched the wall, because of the acceleration steps refinement leaves at the
  // single position-only pieces just before the passage.
  bool att_acceleration_ramps = false;
  // SearchHierarchical with ramps: the ramp search gets this share of time_budget_ms; if it
  // finds nothing (a ramp cannot roll in and out within j_max where the passage needs it,
  // e.g. the 0.50 m gap, which needs ~70 deg held at > 5 m/s), the rest goes to a search with
  // constant-acceleration primitives, whose acceleration steps the result then reports
  // (Stats::att_ramps false). 1: ramps or nothing.
  double att_ramp_budget_fraction = 0.5;

  std::string Validate() const;  // "" or the offending field and constraint
};

// The paper's Base-A configuration (sec. 5.2): jerk control, u_max = j_max, r = 2, tau =
// 0.2 s, rho = 4 u_max^2.
SearchOptions BaseAOptions();

struct SearchResult {
  Status status = Status::kInvalidInput;
  std::string message;
  // Primitives of duration tau (att_primitive_duration_s where the attitude-aware lattice
  // was used) then the LQMT shot of duration t_opt (Eq. 20-21). Each
  // segment carries the type it was checked with (att if any sample was attributed to an
  // Att-SFC) and, for the corridor search, the polytope its end point was attributed to.
  // Base-A segments are typed kAttitudeAware (whole body checked everywhere), no index.
  // Yaw is not stored: it follows the heading, with the start yaw as the fallback where
  // the horizontal speed is low (VerifyOptions::yaw_fallback_rad = start.yaw).
  Trajectory trajectory;
  double cost = 0.0;  // sum of (||u||^2 + rho) tau plus the shot's J(t_opt)
  struct Stats {
    std::size_t nodes_expanded = 0;
    std::size_t nodes_generated = 0;     // nodes created or improved
    std::size_t primitives_checked = 0;  // candidates that reached the collision check
    std::size_t shots_attempted = 0;
    std::size_t samples_checked = 0;     // collision samples over all segments
    std::size_t att_expansions = 0;      // expansions with the attitude-aware lattice
    std::size_t max_region_reached = 0;  // furthest region (corridor polytope) of a node
    double time_ms = 0.0;
    double shot_time_ms = 0.0;           // part of time_ms spent on shots
    // Attitude-aware primitives of the result are acceleration ramps (att_acceleration_ramps
    // and the ramp search succeeded), and the time a failed ramp search took before the
    // constant-acceleration one (included in time_ms).
    bool att_ramps = false;
    double ramp_attempt_ms = 0.0;
    // The result's coarse-lattice steps are bounded (bound_acceleration_steps and the bounded
    // search succeeded), and the time a failed bounded search took before the paper's lattice
    // (included in time_ms).
    bool acceleration_steps_bounded = false;
    double step_attempt_ms = 0.0;
    int att_samples_per_side = 0;  // r of the attitude-critical lattice
  } stats;
};

// Reusable per-query memory (node pool, open list, hash table, scratch buffers). After a
// warm-up query, a query of the same size allocates nothing per expansion.
class SearchWorkspace {
 public:
  SearchWorkspace();
  ~SearchWorkspace();
  SearchWorkspace(SearchWorkspace&&) noexcept;
  SearchWorkspace& operator=(SearchWorkspace&&) noexcept;
  SearchWorkspace(const SearchWorkspace&) = delete;
  SearchWorkspace& operator=(const SearchWorkspace&) = delete;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// The engine: Algorithm 1 with the given validity model. The goal's velocity (and, for
// s = 3, acceleration) is the shot's terminal state; yaw of start is the initial yaw and
// the heading fallback throughout.
SearchResult KinodynamicSearch(PrimitiveValidator& validator, const State& start,
                               const State& goal, const VehicleLimits& limits,
                               const SearchOptions& options, SearchWorkspace* workspace);

// needle: the hierarchical whole-body search restricted to the corridor sequence.
// kStartInCollision / kGoalInCollision when start / goal fail the type check of the first
// / last polytope. `workspace` may be null (a temporary one is used).
SearchResult SearchHierarchical(const Corridor& corridor, const State& start, const State& goal,
                                const BodyShape& body, const VehicleLimits& limits,
                                const SearchOptions& options,
                                SearchWorkspace* workspace = nullptr);

// Base-A: ellipsoid with the body's half-extents as semi-axes against the map's points,
// no corridor; the centre stays inside the map bounds. Use BaseAOptions() for the
// paper's configuration.
SearchResult SearchBaseA(const ObstacleMap& map, const State& start, const State& goal,
                         const BodyShape& body, const VehicleLimits& limits,
                         const SearchOptions& options, SearchWorkspace* workspace = nullptr);

}  // namespace needle
