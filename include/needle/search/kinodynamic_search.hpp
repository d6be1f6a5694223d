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
  double primitive_duration_s = 0.2;    // tau
  std::optional<double> time_penalty;   // rho of Eq. 19; unset: 4 u_max^2 (sec. 5.2)
  double time_resolution_s = 0.02;      // res: collision-check sampling (0.02 / 0.05 s)
  // f = g + w h. w = 1 keeps the LQMT heuristic admissible (optimal w.r.t. the lattice);
  // w > 1 trades optimality for fewer expansions.
  double heuristic_weight = 1.0;
  // Duplicate detection: nodes are the same when region, position cell, velocity cell
  // (and acceleration cell for s = 3) agree.
  double position_cell_m = 0.1;
  double velocity_cell_mps = 0.5;
  double acceleration_cell_mps2 = 1.0;
  double time_budget_ms = 1000.0;
  std::size_t max_nodes = 200000;       // node budget: nodes created (memory bound)
  // d_safe (Eq. 11) in Pos-SFCs; unset: the body's bounding radius r_s, which makes a
  // position-only check a whole-body guarantee.
  std::optional<double> pos_safe_distance_m;
  // Base-A: obstacle points as balls of this radius; unset: the map's voxel
  // half-diagonal (conservative for voxels). 0 is the paper's point test.
  std::optional<double> obstacle_point_radius_m;
  double min_heading_speed_mps = 0.1;   // yaw follows the heading above this speed
  // The shot: the LQMT optimum t_opt ignores the limits and, with rho = 4 u_max^2, is
  // mostly too aggressive for them. The shot therefore tries T = t_opt (1 + k step),
  // k = 0..max_shot_duration_steps, and keeps the first T whose minimum-effort polynomial
  // meets the limits; only that one is collision-checked. 0 steps: t_opt only.
  double shot_duration_step = 0.25;
  int max_shot_duration_steps = 8;

  std::string Validate() const;  // "" or the offending field and constraint
};

// The paper's Base-A configuration (sec. 5.2): jerk control, u_max = j_max, r = 2, tau =
// 0.2 s, rho = 4 u_max^2.
SearchOptions BaseAOptions();

struct SearchResult {
  Status status = Status::kInvalidInput;
  std::string message;
  // Primitives of duration tau then the LQMT shot of duration t_opt (Eq. 20-21). Each
  // segment carries the type it was checked with (att if any sample was attributed to an
  // Att-SFC) and, for the corridor search, the polytope its end point was attributed to.
  // Base-A segments are typed kAttitudeAware (whole body checked everywhere), no index.
  // Yaw is not stored: it follows the heading, from the start yaw where speed is low.
  Trajectory trajectory;
  double cost = 0.0;  // sum of (||u||^2 + rho) tau plus the shot's J(t_opt)
  struct Stats {
    std::size_t nodes_expanded = 0;
    std::size_t nodes_generated = 0;     // nodes created or improved
    std::size_t primitives_checked = 0;  // candidates that reached the collision check
    std::size_t shots_attempted = 0;
    std::size_t samples_checked = 0;     // collision samples over all segments
    double time_ms = 0.0;
    double shot_time_ms = 0.0;           // part of time_ms spent on shots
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
// s = 3, acceleration) is the shot's terminal state; yaw of start is the initial yaw.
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
