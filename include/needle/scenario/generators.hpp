#pragma once
// Seeded, deterministic scenario generators (same name + parameters => same scenario).
//
// Every generator keeps its ground-truth primitives (GroundTruthBox / GroundTruthCylinder)
// and the obstacle cloud sampled from them by SampleGroundTruth: one point per occupied voxel
// of the grid with origin bounds.min() and edge resolution_m, at the voxel centre. A voxel is
// occupied when a primitive intersects it (its centre inside the primitive is a special case),
// so walls of any thickness give a gap-free point wall, and the cloud is conservative: a
// doorway of width w shows as a gap between point rows of width w rounded down to voxels.
//
// No floor or ceiling points are generated: the map bounds act as walls in the occupancy grid
// (ObstacleMap's VoxelGrid treats out-of-bounds voxels as occupied), and the verifier can test
// the bounds directly. The scenes:
//   forest     40 x 20 x 3 m; `forest_obstacles` pillars (vertical cylinders, radius
//              0.15-0.4 m, full height) and rings (vertical polygonal loops of 8-12 thin boxes
//              around a hole of diameter 0.8-1.2 m at mid-height), about 80 % / 20 %. Start
//              (1, 10, 1.5), goal (39, 10, 1.5), no primitive within 1.2 m of either.
//   office     60 x 45 x 3 m floor: outer walls, two corridors along x joined by a corridor
//              along y, rooms off them; doorways 2.1 m tall, ordinary ones 0.9-1.2 m wide and
//              some 0.55-0.65 m (narrower than a 0.70 m span, never below 0.45 m); desks,
//              cabinets and shelves along the room walls and desk islands inside. Start
//              (3, 3, 1.2) and goal (57, 42, 1.2) in rooms at opposite corners, joined by a
//              route of ordinary doorways. Only the size is the paper's (sec. 5.2, "60 m x
//              45 m x 3 m indoor map"); the layout is ours and its route longer than the
//              paper's te 5.91 s allows (about 49 m at 10 m/s; ours: 82.7 m, seven doorways).
//   gap        x in [-3, 3], y in [0, 8], z in [0, 3]; a 0.2 m wall centred on y = 4 with one
//              full-height vertical slot of width `gap_width_m` centred on x = 0.
//              Start (0, 1, 1.5), goal (0, 7, 1.5).
//   window     same bounds, start, goal and wall; one 1.2 m x 0.5 m rectangular window
//              centred on (0, 4, 1.5), its long side horizontal at angle 0 and turned by
//              `window_angle_deg` right-handedly about +y (the flight axis). The wall is four
//              rotated boxes framing the hole; their union is exactly the wall minus the window.
//   aggressive 20 x 70 x 5 m (x in [-10, 10], y in [-2, 68], z in [0, 5]) of paper sec. 5.3,
//              start (0, 0, 1), goal (0, 66, 1); sparse pillars and boxes, none within 1.5 m of
//              the polyline start, (-3, 17, 1), (5, 30, 2), (-5, 42, 1), (1.5, 55, 1), goal.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "needle/scenario/scenario.hpp"

namespace needle {

struct ScenarioParameters {
  std::uint64_t seed = 1;
  double resolution_m = 0.1;       // obstacle cloud sampling, one point per voxel
  int forest_obstacles = 150;      // forest: number of pillars and rings
  double gap_width_m = 0.65;       // gap: width of the vertical slot
  double window_angle_deg = 45.0;  // window: rotation of the window about the flight axis

  // Ranges accepted by Validate().
  static constexpr double kMinResolutionM = 0.05;
  static constexpr double kMaxResolutionM = 0.25;
  static constexpr int kMaxForestObstacles = 1000;
  static constexpr double kMinGapWidthM = 0.3;
  static constexpr double kMaxGapWidthM = 4.0;
  static constexpr double kMaxWindowAngleDeg = 180.0;  // |angle| <= this

  std::string Validate() const;  // empty when valid
};

// "forest", "office", "gap", "window", "aggressive".
std::vector<std::string> ScenarioNames();

// Throws std::invalid_argument for an unknown name or invalid parameters.
Scenario GenerateScenario(const std::string& name, const ScenarioParameters& parameters = {});

// Exact Euclidean distance from p to the solid primitive (0 inside or on it).
double DistanceToBox(const GroundTruthBox& box, const Eigen::Vector3d& p);
double DistanceToCylinder(const GroundTruthCylinder& cylinder, const Eigen::Vector3d& p);
// Minimum over all primitives; +inf for an empty ground truth.
double DistanceToGroundTruth(const GroundTruth& ground_truth, const Eigen::Vector3d& p);

// Does the primitive intersect the axis-aligned voxel (closed sets, penetration deeper than a
// nanometre, so a primitive merely touching a voxel face does not occupy it)?
bool IntersectsVoxel(const GroundTruthBox& box, const Eigen::AlignedBox3d& voxel);
bool IntersectsVoxel(const GroundTruthCylinder& cylinder, const Eigen::AlignedBox3d& voxel);

// The obstacle cloud of a ground truth: the centres of the voxels (grid origin bounds.min(),
// edge resolution_m, as in VoxelGrid) that some primitive intersects, in grid order (x fastest,
// then y, then z). A voxel of the last layer of bounds that are not a whole number of voxels
// sticks out of them: its point is its centre clamped into the bounds. Throws
// std::invalid_argument for bad bounds or resolution (as VoxelGrid does).
std::vector<Eigen::Vector3d> SampleGroundTruth(const GroundTruth& ground_truth,
                                               const Eigen::AlignedBox3d& bounds,
                                               double resolution_m);

}  // namespace needle
