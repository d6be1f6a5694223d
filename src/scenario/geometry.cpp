// Distances to, and voxel intersection with, the ground-truth primitives; cloud sampling.
#include <algorithm>
#include <cmath>
#include <limits>

#include "needle/map/obstacle_map.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

// A primitive has to reach this far into a voxel to occupy it: a wall face lying exactly on
// a voxel face (common with grid-aligned walls) must not occupy the neighbouring voxel.
constexpr double kTouchToleranceM = 1e-9;
// Cross-product axes shorter than this (squared) come from parallel edges; the face axes
// already cover that case in the separating-axis test.
constexpr double kParallelAxisSquaredNorm = 1e-18;

bool IsIdentity(const Eigen::Matrix3d& r) { return r == Eigen::Matrix3d::Identity(); }

}  // namespace

double DistanceToBox(const GroundTruthBox& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d local = box.rotation.transpose() * (p - box.center);
  const Eigen::Vector3d outside = (local.cwiseAbs() - box.half_extents).cwiseMax(0.0);
  return outside.norm();
}

double DistanceToCylinder(const GroundTruthCylinder& c, const Eigen::Vector3d& p) {
  const double radial = std::max(0.0, (p.head<2>() - c.center_xy).norm() - c.radius);
  const double vertical = std::max({0.0, c.base_z - p.z(), p.z() - (c.base_z + c.height)});
  return std::hypot(radial, vertical);
}

double DistanceToGroundTruth(const GroundTruth& gt, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const GroundTruthBox& b : gt.boxes) best = std::min(best, DistanceToBox(b, p));
  for (const GroundTruthCylinder& c : gt.cylinders) best = std::min(best, DistanceToCylinder(c, p));
  return best;
}

bool IntersectsVoxel(const GroundTruthBox& box, const Eigen::AlignedBox3d& voxel) {
  const Eigen::Vector3d e = 0.5 * voxel.sizes();
  const Eigen::Vector3d d = box.center - voxel.center();
  const Eigen::Matrix3d& r = box.rotation;
  if (IsIdentity(r)) {
    return ((d.cwiseAbs() - box.half_extents - e).array() < -kTouchToleranceM).all();
  }
  // Separating-axis test for two boxes (Gottschalk et al., OBBTree, SIGGRAPH 1996): 3 world
  // axes, 3 box axes and their 9 cross products. Intersection needs overlap on every axis.
  const auto overlaps = [&](const Eigen::Vector3d& axis) {
    const double n2 = axis.squaredNorm();
    if (n2 < kParallelAxisSquaredNorm) return true;
    const double ra = (r.transpose() * axis).cwiseAbs().dot(box.half_extents);
    const double rb = axis.cwiseAbs().dot(e);
    return std::abs(d.dot(axis)) < ra + rb - kTouchToleranceM * std::sqrt(n2);
  };
  for (int i = 0; i < 3; ++i) {
    if (!overlaps(Eigen::Vector3d::Unit(i)) || !overlaps(r.col(i))) return false;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!overlaps(Eigen::Vector3d::Unit(i).cross(r.col(j)))) return false;
    }
  }
  return true;
}

bool IntersectsVoxel(const GroundTruthCylinder& c, const Eigen::AlignedBox3d& voxel) {
  const double z_overlap =
      std::min(voxel.max().z(), c.base_z + c.height) - std::max(voxel.min().z(), c.base_z);
  if (z_overlap <= kTouchToleranceM) return false;
  const Eigen::Vector2d nearest =
      c.center_xy.cwiseMax(voxel.min().head<2>()).cwiseMin(voxel.max().head<2>());
  const double reach = c.radius - kTouchToleranceM;
  return reach > 0.0 && (nearest - c.center_xy).squaredNorm() < reach * reach;
}

namespace {

// Marks every voxel of `grid` that the primitive intersects; only the voxels of the
// primitive's bounding box are tested.
template <class Primitive>
void Rasterise(const Primitive& primitive, const Eigen::AlignedBox3d& aabb, VoxelGrid* grid) {
  const double res = grid->resolution();
  const Eigen::Vector3i lo = grid->ToIndex(aabb.min()).cwiseMax(0);
  const Eigen::Vector3i hi = grid->ToIndex(aabb.max()).cwiseMin(grid->dims() - Eigen::Vector3i::Ones());
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * res);
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Eigen::Vector3i idx(x, y, z);
        const Eigen::Vector3d c = grid->ToCenter(idx);
        if (IntersectsVoxel(primitive, Eigen::AlignedBox3d(c - half, c + half))) {
          grid->SetOccupied(idx);
        }
      }
    }
  }
}

Eigen::AlignedBox3d Aabb(const GroundTruthBox& b) {
  const Eigen::Vector3d reach = b.rotation.cwiseAbs() * b.half_extents;
  return Eigen::AlignedBox3d(b.center - reach, b.center + reach);
}

Eigen::AlignedBox3d Aabb(const GroundTruthCylinder& c) {
  return Eigen::AlignedBox3d(Eigen::Vector3d(c.center_xy.x() - c.radius, c.center_xy.y() - c.radius, c.base_z),
                             Eigen::Vector3d(c.center_xy.x() + c.radius, c.center_xy.y() + c.radius,
                                             c.base_z + c.height));
}

}  // namespace

std::vector<Eigen::Vector3d> SampleGroundTruth(const GroundTruth& gt,
                                               const Eigen::AlignedBox3d& bounds,
                                               double resolution_m) {
  VoxelGrid grid(bounds, resolution_m);
  for (const GroundTruthBox& b : gt.boxes) Rasterise(b, Aabb(b), &grid);
  for (const GroundTruthCylinder& c : gt.cylinders) Rasterise(c, Aabb(c), &grid);
  std::vector<Eigen::Vector3d> cloud;
  cloud.reserve(grid.num_occupied());
  const Eigen::Vector3i& n = grid.dims();
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i idx(x, y, z);
        if (!grid.Occupied(idx)) continue;
        // The last voxel layer sticks out of bounds that are not a whole number of voxels, and
        // ObstacleMap keeps out of its grid a point outside its bounds: such a voxel's point is
        // its centre clamped into the bounds, which still lies in the voxel (dropping it left
        // the part of the obstacle inside the bounds out of the map).
        cloud.push_back(grid.ToCenter(idx).cwiseMax(bounds.min()).cwiseMin(bounds.max()));
      }
    }
  }
  return cloud;
}

}  // namespace needle
