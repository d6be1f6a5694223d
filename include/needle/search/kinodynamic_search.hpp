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
  // s = 2, in a corridor without Att-SFCs: a successor's input differs from the node's
  // acceleration by at most max_acceleration_step_mps2 per axis (5 = one lattice spacing);
  // false = the paper's lattice (docs/design.md#bounded-acceleration-steps).
  bool bound_acceleration_steps = true;
  double max_acceleration_step_mps2 = 5.0;
  // Expansions the bounded search may make; if it finds nothing within them (or its open
  // list empties) the paper's lattice searches on the rest of time_budget_ms
  // (Stats::acceleration_steps_bounded false). A count, not a share of the time, so that the
  // hand-over, hence whether a plan has the paper's larger steps, does not depend on the
  // machine's speed: a slower machine gets the same plan later, or a timeout. 0: bounded or
  // nothing (docs/design.md#bounded-acceleration-steps).
  std::size_t acceleration_step_max_expansions = 10000;
  // tau (s) away from attitude-aware polytopes; the paper's 0.2 s.
  double primitive_duration_s = 0.2;
  // tau (s) where the centre is within approach_distance_m (m) of the next Att-SFC's seed;
  // approach_distance_m 0 = off (docs/design.md#approach-primitives).
  double approach_primitive_duration_s = 0.1;
  double approach_distance_m = 3.0;
  std::optional<double> time_penalty;   // rho of Eq. 19; unset: 4 u_max^2 (sec. 5.2)
  double time_resolution_s = 0.02;      // res: collision-check sampling (0.02 / 0.05 s)
  // w of f = g + w h; 1 keeps the LQMT heuristic admissible, BaseAOptions() keeps 1
  // (docs/design.md#heuristic-weight).
  double heuristic_weight = 10.0;
  // h = max(LQMT to the goal, the time penalty of the corridor route still to go); false:
  // LQMT alone, as the paper (docs/design.md#route-heuristic).
  bool route_heuristic = true;
  // The route term costs each stretch to the next route anchor as the free-end-velocity LQMT
  // optimum (needs route_heuristic; s = 2); false: length only.
  bool route_heuristic_lqmt = true;
  // Duplicate detection cells outside attitude-critical nodes: nodes are the same when
  // region and these cells agree (m, m/s, m/s^2 for s = 3); a velocity cell wider than
  // u_max tau is invalid (docs/design.md#duplicate-cells).
  double position_cell_m = 0.75;
  double velocity_cell_mps = 1.0;
  double acceleration_cell_mps2 = 1.0;
  double time_budget_ms = 1000.0;
  std::size_t max_nodes = 200000;       // node budget: nodes created (memory bound)
  std::size_t max_expansions = 0;       // expansion budget (kTimeout when spent); 0: none
  // d_safe (Eq. 11) in Pos-SFCs, m; unset: the body's bounding radius r_s, which makes a
  // position-only check a whole-body guarantee.
  std::optional<double> pos_safe_distance_m;
  // HierarchicalCheckOptions::pos_vertex_fallback (docs/design.md#pos-vertex-fallback).
  bool pos_vertex_fallback = true;
  // Base-A: obstacle points as balls of this radius, m; unset: the map's voxel
  // half-diagonal (conservative for voxels). 0 is the paper's point test.
  std::optional<double> obstacle_point_radius_m;
  double min_heading_speed_mps = 0.1;   // yaw follows the heading above this speed
  // A sample that fits neither its polytope nor the next may belong to one up to this many
  // ahead; 1 = the paper's rule (docs/design.md#corridor-order).
  std::size_t region_lookahead = 3;
  // Before searching, CheckCorridorPassage: a corridor no body pose can cross gives kNoPath
  // at once, naming the polytope (docs/design.md#corridor-passage-check).
  bool check_corridor_passage = true;
  // The shot tries T = t_opt (1 + k shot_duration_step), k = 0..max_shot_duration_steps, and
  // keeps the first that meets the limits (docs/design.md#lqmt-shot); 0 steps: t_opt only.
  double shot_duration_step = 0.25;
  int max_shot_duration_steps = 8;

  // In attitude-critical nodes (in an Att-SFC, or with the centre inside the next one): a
  // finer lattice, shorter primitives, finer cells; false = the paper's single lattice
  // (docs/design.md#attitude-lattice).
  bool att_lattice_enabled = true;
  int att_input_samples_per_side = 4;  // r in attitude-critical nodes (u_max / 4 = 2.5 m/s^2)
  // Passage inputs in attitude-critical nodes: a = c R_d(k step) z_p - g e3 + m (u_max / r) d,
  // rolls k step (|k| <= att_passage_roll_steps, step in rad), thrust levels c over
  // [c_min, c_max], along-track steps m; false: the lattice only (docs/design.md#passage-inputs).
  bool att_passage_inputs = true;
  double att_passage_roll_step_rad = 0.0436;  // 2.5 deg
  int att_passage_roll_steps = 2;
  int att_passage_thrust_levels = 10;
  int att_passage_travel_steps = 1;
  double att_primitive_duration_s = 0.1;  // tau in attitude-critical nodes
  double att_position_cell_m = 0.05;
  double att_velocity_cell_mps = 0.25;
  // Attitude-aware primitives as jerk-limited ramps to the lattice input (s = 2 only); off:
  // the paper's constant-acceleration primitives (docs/design.md#acceleration-ramps).
  bool att_acceleration_ramps = false;
  // Share of time_budget_ms for the ramp search; constant-acceleration primitives get the
  // rest if it finds nothing (Stats::att_ramps false). 1: ramps or nothing.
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
