#pragma once
// Stage 1: a centre-feasible guide path on the voxel grid (paper sec. 3.2.1, "front-end
// path searching"): 3-D Jump Point Search, with plain A* on the same grid as reference.
//
// Graph: the free voxels of the inflated grid, 26-connected. A move by d in {-1,0,1}^3 is
// allowed only if every voxel of the 2x2x2 (or 2x2, or 1) block it crosses is free, i.e.
// x + d' is free for every non-zero d' with d'_i in {0, d_i} ("no corner cutting"), so the
// straight segment between two consecutive path voxels never touches an occupied voxel.
// Cost of a move: |d|_2 * resolution (1, sqrt 2, sqrt 3 voxels); the heuristic is the
// matching 3-D octile distance, so both searches are optimal and return equal costs.
//
// Jump Point Search: Harabor & Grastien, "Online graph pruning for pathfinding on grid
// maps", AAAI 2011 (pruning of symmetric paths, jump points at forced neighbours),
// generalised to 3-D as in Liu et al., "Planning dynamically feasible trajectories for
// quadrotors using safe flight corridors in 3-D complex environments", RA-L 2017 (JPS3D:
// the natural successors of a move are its sub-directions; diagonal jumps recurse into
// their lower-dimensional components). Here the forced neighbours are not tabulated: they
// are derived from the pruning definition itself, on the 3x3x3 block around the node
// (see src/guide/jump_point_search.cpp).
//
// Speed: both searches run on a GuideGrid (padded byte grid, guide_grid.hpp) with a reusable
// GuideWorkspace; the default heuristic (kColumnProjection) is exact on the (x, y) projection,
// which is what makes a building-sized map fast: with the octile heuristic the office
// (600 x 450 x 30 voxels) floods most of its free volume before reaching the goal.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/guide/guide_grid.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

enum class GuideAlgorithm { kJumpPointSearch, kAStar };

// Both heuristics are consistent lower bounds of the grid cost, so both searches stay
// optimal with either; they differ in how many nodes the search has to look at.
enum class GuideHeuristic {
  // 3-D octile distance to the goal voxel: free to evaluate, blind to walls.
  kOctile,
  // max(octile, D(column)), D the exact 8-connected (no corner cutting) distance to the
  // goal column on the (x, y) projection of the grid where a column is free when any of its
  // voxels is. Every 3-D move projects onto an allowed 2-D move that is no longer (a z
  // component only adds length), so D is a lower bound; it is computed per query by a
  // bucket-queue Dijkstra over the columns. Sees walls that span the full height (building
  // walls, pillars), which the octile distance does not. The climb Z = |z - z_goal| adds to
  // it: max over (alpha, beta) of alpha * D + beta * Z, the LP lower bound of covering D
  // horizontally and Z vertically with the moves (e.g. D + (sqrt 3 - sqrt 2) Z: a 3-D
  // diagonal is the cheapest way to climb while advancing), so a search on a thin slab (the
  // body-clear grid) does not flood the heights above and below the path. A JPS query still
  // open after 1024 expansions adds a climb band (src/guide/grid_search.hpp): the projection
  // of the layers near the goal's height only, which sees the columns that are free only at
  // the top or bottom of the grid (an inflated ring on the body-clear slab) and prices the
  // climb a path through them needs.
  kColumnProjection,
};

struct GuideOptions {
  GuideAlgorithm algorithm = GuideAlgorithm::kJumpPointSearch;
  GuideHeuristic heuristic = GuideHeuristic::kColumnProjection;
  // Minimum distance, m, from every voxel centre of the path to the surface of every
  // obstacle voxel: feasibility for the vehicle centre only (not the body), so that a guide
  // path exists through a slot narrower than the span (a 0.5 m slot keeps >= 2 free voxels
  // at 0.1 m resolution). The occupancy grid is inflated by GuideInflationRadius(), which
  // adds the voxel circumradius sqrt(3)/2 * resolution to this clearance, because an
  // obstacle point stands for a whole voxel.
  double centre_clearance_m = 0.1;
  // Clearance (m) of the guide PlanTrajectory retries along when nothing is found along the
  // centre-only one: 0.3, the default body's half width rolled by 45 deg; 0 (or <=
  // centre_clearance_m) = no retry (docs/design.md#guide-clearance).
  double retry_clearance_m = 0.3;
  double time_budget_ms = 1000.0;  // wall-clock limit of the search; 0 times out at once
  std::string Validate() const;
};

struct GuideResult {
  Status status = Status::kInvalidInput;
  std::string message;
  // World points: start, the start voxel centre, the turning voxel centres, the goal voxel
  // centre, goal (coincident points dropped). Consecutive points are joined by straight
  // segments made of identical grid moves, so each segment is collision-free on the
  // inflated grid (the first and last ones stay inside the start and goal voxels).
  std::vector<Eigen::Vector3d> path;
  double cost_m = 0.0;          // optimal grid cost, from the start to the goal voxel centre
  std::size_t expansions = 0;   // nodes taken from the open list
  std::size_t cells_visited = 0;  // cells stepped over by jumps (JPS) or generated (A*)
  double inflate_ms = 0.0;      // building the inflated grid (PlanGuidePath only)
  double heuristic_ms = 0.0;    // preparing the heuristic (part of time_ms)
  double time_ms = 0.0;         // the search itself
};

// The radius handed to VoxelGrid::Inflated: centre_clearance_m + sqrt(3)/2 * resolution_m.
double GuideInflationRadius(const GuideOptions& options, double resolution_m);

// Entry point: inflates map.occupancy() by GuideInflationRadius() and searches it.
GuideResult PlanGuidePath(const ObstacleMap& map, const Eigen::Vector3d& start,
                          const Eigen::Vector3d& goal, const GuideOptions& options = {});

// The search alone on an already inflated grid (for replanning on one map, and benchmarks).
// Builds a GuideGrid and a workspace per call; replanning should use the overload below.
GuideResult PlanGuidePathOnGrid(const VoxelGrid& inflated_grid, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& goal, const GuideOptions& options = {});

// The search on a prepared grid (build it once per map: GuideGrid(inflated_grid)), with a
// reusable workspace (nullptr: a temporary one). Same result as the overload above.
GuideResult PlanGuidePathOnGrid(const GuideGrid& grid, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& goal, const GuideOptions& options,
                                GuideWorkspace* workspace);

}  // namespace needle
