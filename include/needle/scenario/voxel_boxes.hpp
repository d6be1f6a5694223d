#pragma once
// Occupied voxels as few boxes: the ground truth of a map that is only a point cloud.
//
// Each point stands for a solid cube of edge resolution_m centred on it. Points on a common
// lattice (spacing resolution_m, anchored on the first point; within kLatticeTolerance of a
// lattice site per axis, in voxels) are deduplicated and merged greedily into axis-aligned
// boxes: a run along x, grown along y while every voxel of the next row is occupied, then
// along z while every voxel of the next layer is. The union of the boxes is exactly the union
// of the cubes (each box is grown by the lattice tolerance, so it still covers points that sit
// that close to their site); points off the lattice stay one cube each. A room scanned at
// 0.1 m (18 501 voxels) becomes a few hundred boxes, which is what makes FCL (the verifier)
// and MuJoCo (the simulator) fast on cloud maps.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "needle/scenario/scenario.hpp"

namespace needle {

struct VoxelBoxes {
  static constexpr double kLatticeTolerance = 1e-6;  // in voxels
  std::vector<GroundTruthBox> boxes;  // axis-aligned (identity rotation)
  std::size_t voxels = 0;             // distinct occupied voxels (lattice) plus off-lattice points
  std::size_t duplicates = 0;         // points on a voxel already counted
};

// Throws std::invalid_argument for a non-positive or non-finite resolution, or a point with a
// non-finite coordinate or one beyond +-kMaxVoxelCoordinateM (FCL's squared distances and
// MuJoCo's bounding volumes overflow long before the doubles do).
inline constexpr double kMaxVoxelCoordinateM = 1e9;
VoxelBoxes MergeVoxels(const std::vector<Eigen::Vector3d>& centers, double resolution_m);

}  // namespace needle
