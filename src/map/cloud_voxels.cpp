// Clouds reduced to their voxels (needle/map/cloud_voxels.hpp).
#include "needle/map/cloud_voxels.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "needle/map/obstacle_map.hpp"

namespace needle {

CloudVoxels VoxelizeCloud(const std::vector<Eigen::Vector3d>& points, const Eigen::AlignedBox3d& bounds,
                          double resolution_m) {
  VoxelGrid grid(bounds, resolution_m);
  CloudVoxels out;
  out.input_points = points.size();
  const Eigen::Vector3i& dims = grid.dims();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!p.allFinite()) throw std::invalid_argument("VoxelizeCloud: point " + std::to_string(i) + " is not finite");
    const Eigen::Vector3i v = grid.ToIndex(p);
    if (!bounds.contains(p) || !grid.InBounds(v)) {
      ++out.outside_bounds;
    } else if (grid.Occupied(v)) {
      ++out.duplicates;
    } else {
      grid.SetOccupied(v);
    }
  }
  // One pass over the cells gives the centres in voxel order.
  out.centers.reserve(points.size() - out.outside_bounds - out.duplicates);
  const std::uint8_t* cells = grid.cells();
  std::size_t k = 0;
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x, ++k) {
        // Clamped into the bounds: the last layer of bounds that are not a whole number of
        // voxels sticks out, and ObstacleMap keeps a point outside its bounds off its grid.
        if (cells[k]) out.centers.push_back(grid.ToCenter({x, y, z}).cwiseMax(bounds.min()).cwiseMin(bounds.max()));
      }
  return out;
}

Eigen::AlignedBox3d CloudBounds(const std::vector<Eigen::Vector3d>& points,
                                const std::vector<Eigen::Vector3d>& must_contain, double resolution_m) {
  if (!std::isfinite(resolution_m) || resolution_m <= 0.0) {
    throw std::invalid_argument("CloudBounds: resolution_m must be finite and > 0");
  }
  if (points.empty()) throw std::invalid_argument("CloudBounds: the cloud is empty");
  Eigen::AlignedBox3d cloud;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument("CloudBounds: point " + std::to_string(i) + " is not finite");
    }
    cloud.extend(points[i]);
  }
  // The voxels' faces, then one free voxel.
  Eigen::Vector3d lo = cloud.min().array() - 1.5 * resolution_m;
  Eigen::Vector3d hi = cloud.max().array() + 1.5 * resolution_m;
  for (const Eigen::Vector3d& q : must_contain) {
    if (!q.allFinite()) throw std::invalid_argument("CloudBounds: a point to contain is not finite");
    for (int a = 0; a < 3; ++a) {
      const double need_lo = q(a) - kCloudBoundsRoomM, need_hi = q(a) + kCloudBoundsRoomM;
      if (need_lo < lo(a)) lo(a) -= std::ceil((lo(a) - need_lo) / resolution_m) * resolution_m;
      if (need_hi > hi(a)) hi(a) += std::ceil((need_hi - hi(a)) / resolution_m) * resolution_m;
    }
  }
  return {lo, hi};
}

}  // namespace needle
