#pragma once
// The thin facade that composes the pipeline (paper Fig. 1, sec. 3):
//   map -> guide (JPS) -> corridor (spatial-scale SFCs) -> search (hierarchical
//   kinodynamic A*) -> refine (min-jerk over position-only runs),
// and, for comparison on identical inputs, Base-A (jerk-controlled whole-body search
// over the raw obstacle points, Liu et al. 2018) and Base-B (whole-body trajectory
// optimisation in the same corridor, as Fast-Racing, Han et al. 2021). The stages know nothing of each other;
// this file is the only place that wires them together.
#include <cstdint>
#include <memory>
#include <vector>
#include <optional>
#include <string>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_grid.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/map/obstacle_map.hpp"
#include "needle/optimize/whole_body_optimizer.hpp"
#include "needle/passage/passage.hpp"
#include "needle/refine/refine.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "needle/smooth/smooth.hpp"
#include "needle/yaw/plan_yaw.hpp"

namespace needle {

enum class PlannerMethod {
  kNeedle,  // the paper's hierarchical planner
  kBaseA,   // Liu et al. 2018, as configured in the paper's sec. 5.2
  kBaseB,   // guide + corridor, then OptimizeWholeBody (Fast-Racing style, sec. 5.2)
};
std::string_view ToString(PlannerMethod method);
// "needle", "base-a" or "base-b"; nullopt otherwise.
std::optional<PlannerMethod> ParsePlannerMethod(std::string_view name);

struct PlannerOptions {
  PlannerMethod method = PlannerMethod::kNeedle;
  GuideOptions guide;
  CorridorOptions corridor;
  SearchOptions search;  // for kBaseA, start from BaseAOptions()
  PassageOptions passage;  // needle only: between search and refinement (passage.enabled)
  // The planner sets what the stages share: the search's pos_safe_distance_m and
  // refinement's d_safe_m are the corridor's d_safe (CorridorResult::d_safe_m), refinement's
  // limits and given boundary accelerations are PlanTrajectory's limits, start and goal. For
  // the needle method these fields must keep their defaults (Validate() names the one that
  // does not), so that no value given here is silently replaced.
  RefineOptions refine;
  SmoothOptions smooth;  // needle only: after refinement (smooth.enabled)
  YawOptions yaw;        // every method: the yaw flown (plan_yaw.hpp)
  WholeBodyOptimizerOptions optimizer;  // kBaseB
  bool refine_enabled = true;  // needle only: false returns the searched trajectory
  // Try a guide that keeps the body's bounding sphere clear first, then the centre-only
  // guide of sec. 3.2.1 (docs/design.md#guide-clearance).
  bool guide_prefers_body_clearance = true;
  // Time for the whole plan; each stage gets what is left of it (0 = stages' own budgets).
  double time_budget_ms = 0.0;
  // With time_budget_ms 0, the search's budget grows by this (ms) per Att-SFC of the
  // corridor; 0: search.time_budget_ms as given (docs/design.md#search-budget).
  double search_budget_per_passage_ms = 1000.0;

  // Smallest search.time_resolution_s Validate accepts (the paper uses 0.02 and 0.05 s).
  static constexpr double kMinTimeResolutionS = 1e-4;

  // Defaults of the paper for the method (Base-A: jerk control, u_max = 60 m/s^3).
  static PlannerOptions ForMethod(PlannerMethod method);
  std::string Validate() const;
};

// The map as the planner uses it: the obstacle map plus what is derived from it once
// (the guide's inflated grid), so that replanning on the same map repeats no work.
class PlanningMap {
 public:
  // `body` sets the clearance of the preferred (sphere-clear) guide grid, the guide options'
  // clearances those of the other grids; PlanTrajectory refuses another body or other
  // clearances than these (kInvalidInput).
  PlanningMap(ObstacleMap map, const GuideOptions& guide_options, const BodyShape& body = BodyShape());
  const ObstacleMap& map() const { return map_; }
  const BodyShape& body() const { return body_; }
  const GuideOptions& guide_options() const { return guide_options_; }
  // Inflated for the vehicle centre (GuideOptions::centre_clearance_m).
  const GuideGrid& guide_grid() const { return guide_grid_; }
  // Inflated so that the body's bounding sphere stays clear of every voxel.
  const GuideGrid& body_clear_guide_grid() const { return body_clear_guide_grid_; }
  // Inflated for GuideOptions::retry_clearance_m; null when there is no retry.
  const GuideGrid* retry_guide_grid() const { return retry_guide_grid_ ? &*retry_guide_grid_ : nullptr; }
  // True when a and b lie in one free, 6-connected region of the body-clear grid, i.e.
  // when the guide search on it can succeed (every grid move of the search, diagonal ones
  // included, needs the voxels it crosses free, so its reachable set is exactly the
  // 6-connected one). Lets the planner skip a search that would only prove "no path".
  bool BodyClearConnected(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  double build_ms() const { return build_ms_; }

 private:
  ObstacleMap map_;
  BodyShape body_;
  GuideOptions guide_options_;
  GuideGrid guide_grid_;
  GuideGrid body_clear_guide_grid_;
  std::optional<GuideGrid> retry_guide_grid_;
  std::vector<std::uint32_t> body_clear_region_;  // per padded voxel; 0 = blocked
  double build_ms_ = 0.0;
};

struct PlanResult {
  Status status = Status::kInvalidInput;
  std::string message;
  PlannerMethod method = PlannerMethod::kNeedle;
  Trajectory trajectory;  // the final trajectory (refined when enabled)
  Trajectory searched;    // the search's output
  // `searched` with its passages crossed at constant attitude (passage.hpp): the input of
  // refinement; equal to `searched` without passages or with passage.enabled false.
  Trajectory crossed;
  // For every segment of `trajectory`, the index of the segment of `crossed` it stands for
  // (refinement may split a segment into finer pieces; otherwise 0, 1, 2, ...).
  std::vector<std::size_t> source_segment;
  double start_yaw_rad = 0.0;  // yaw the trajectory starts with
  double max_yaw_rate_radps = 0.0;  // of the planned yaw, exact

  GuideResult guide;                       // needle only
  CorridorResult corridor;                 // needle only
  SearchResult::Stats search;
  std::optional<PassageResult::Stats> passage;  // when the passage stage ran
  std::optional<RefineResult::Stats> refine;  // when refinement ran
  std::optional<SmoothResult::Stats> smooth;  // when smoothing ran
  std::optional<WholeBodyOptimizerResult::Stats> optimizer;  // kBaseB

  struct Timing {
    double guide_ms = 0.0;
    double corridor_ms = 0.0;
    double search_ms = 0.0;
    double passage_ms = 0.0;
    double refine_ms = 0.0;
    double smooth_ms = 0.0;
    double total_ms = 0.0;
  } timing;
};

// What replanning reuses between queries (open lists, node pools): one per thread.
struct PlannerWorkspace {
  GuideWorkspace guide;
  SearchWorkspace search;
};

// Stage 1 as the planner runs it: the sphere-clear guide when preferred and found, else the
// centre-only guide. The budget is options.guide.time_budget_ms for each attempt.
GuideResult PlanGuide(const PlanningMap& map, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                      const PlannerOptions& options, PlannerWorkspace* workspace = nullptr);

// Plans from start to goal (both at rest unless their velocity is set). Invalid options,
// states outside the map, and a body or guide clearances other than the map was built for
// give kInvalidInput; other failures the stage's own status.
PlanResult PlanTrajectory(const PlanningMap& map, const State& start, const State& goal,
                          const BodyShape& body, const VehicleLimits& limits,
                          const PlannerOptions& options, PlannerWorkspace* workspace = nullptr);

}  // namespace needle
