#pragma once
// A point cloud as the map stores it: one point per occupied voxel, at the voxel's centre,
// inside the map bounds. A scan of a building holds many points per voxel and points far
// outside the region that is planned in; each costs memory and time in every later stage (the
// KD-tree, the sorted tables, one verifier box per point), so a cloud is reduced to its voxels
// once, on load. The voxels are those of VoxelGrid(bounds, resolution_m).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

namespace needle {

struct CloudVoxels {
  // One per occupied voxel, in voxel order (x fastest): its centre, clamped into the bounds
  // (the last layer of bounds that are not a whole number of voxels sticks out of them).
  std::vector<Eigen::Vector3d> centers;
  std::size_t input_points = 0;
  std::size_t outside_bounds = 0;  // dropped: their voxel is not in the grid of the bounds
  std::size_t duplicates = 0;      // dropped: their voxel already holds a point
};

// Throws std::invalid_argument for a non-finite point (naming its index) and for the bounds and
// resolution VoxelGrid rejects.
CloudVoxels VoxelizeCloud(const std::vector<Eigen::Vector3d>& points, const Eigen::AlignedBox3d& bounds,
                          double resolution_m);

// The bounds of a map given only as a cloud: the cloud's voxels (cubes of edge resolution_m
// centred on its points) with one free voxel around them, grown by whole voxels until every
// point of `must_contain` (start, goal) is at least kCloudBoundsRoomM inside (the map faces are
// walls: the default body's 0.5 m bounding sphere must fit there, with the guide's clearance).
// Whole voxels, so that a cloud sampled on a lattice (a scenario export) keeps its points at
// voxel centres. Throws std::invalid_argument for an empty cloud, a non-finite point or a bad
// resolution.
inline constexpr double kCloudBoundsRoomM = 1.0;
Eigen::AlignedBox3d CloudBounds(const std::vector<Eigen::Vector3d>& points,
                                const std::vector<Eigen::Vector3d>& must_contain, double resolution_m);

// The number of voxels of VoxelGrid(bounds, resolution_m), as a double (it may be far beyond
// what can be allocated); +inf for non-finite input.
double VoxelCount(const Eigen::AlignedBox3d& bounds, double resolution_m);

}  // namespace needle
