#pragma once
// The map model: obstacle points, each standing for an occupied voxel of edge
// `resolution` centred on it, a voxel occupancy grid over the map bounds, a KD-tree
// (nanoflann) over the points for distance and radius queries, and the points sorted by
// their grid voxel for box queries. Immutable after construction; queries are const and
// thread-compatible.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

namespace needle {

// Dense occupancy grid. Voxel (i, j, k) covers origin + [i, i+1) * resolution per axis.
class VoxelGrid {
 public:
  VoxelGrid() = default;
  // Throws std::invalid_argument for empty/non-finite bounds or resolution <= 0.
  VoxelGrid(const Eigen::AlignedBox3d& bounds, double resolution_m);

  const Eigen::Vector3i& dims() const { return dims_; }
  const Eigen::Vector3d& origin() const { return origin_; }
  double resolution() const { return resolution_; }

  bool InBounds(const Eigen::Vector3i& index) const;
  Eigen::Vector3i ToIndex(const Eigen::Vector3d& point) const;  // may be out of bounds
  Eigen::Vector3d ToCenter(const Eigen::Vector3i& index) const;

  // Out-of-bounds voxels count as occupied: the map edge is a wall.
  bool Occupied(const Eigen::Vector3i& index) const;
  void SetOccupied(const Eigen::Vector3i& index, bool occupied = true);  // ignores out of bounds

  // A copy where every voxel within `radius_m` (centre to centre) of an occupied voxel is
  // occupied too. Out-of-bounds voxels are occupied voxels, so the map edge inflates inwards
  // as well (same as Inflated(radius_m, true)). Throws std::invalid_argument for a negative or
  // non-finite radius.
  VoxelGrid Inflated(double radius_m) const;
  // bounds_are_walls = false: inflate only from the occupied voxels inside the grid.
  VoxelGrid Inflated(double radius_m, bool bounds_are_walls) const;

  std::size_t num_occupied() const;
  // The cells, one byte each (0 free, else occupied), voxel (i, j, k) at
  // i + dims.x * (j + dims.y * k): for whole-grid passes that would otherwise pay Occupied's
  // bounds check per voxel.
  const std::uint8_t* cells() const { return cells_.data(); }

 private:
  std::size_t Linear(const Eigen::Vector3i& index) const;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double resolution_ = 0.0;
  std::vector<std::uint8_t> cells_;
};

class ObstacleMap {
 public:
  // Throws std::invalid_argument for a non-finite point, empty or non-finite bounds, or
  // resolution <= 0. Points outside the bounds are kept for distance queries but do not
  // enter the grid. An empty cloud is allowed (free space inside the bounds).
  ObstacleMap(std::vector<Eigen::Vector3d> points, const Eigen::AlignedBox3d& bounds,
              double resolution_m);
  ~ObstacleMap();
  ObstacleMap(ObstacleMap&&) noexcept;
  ObstacleMap& operator=(ObstacleMap&&) noexcept;
  ObstacleMap(const ObstacleMap&) = delete;
  ObstacleMap& operator=(const ObstacleMap&) = delete;

  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  double resolution() const { return resolution_; }
  const std::vector<Eigen::Vector3d>& points() const;
  const VoxelGrid& occupancy() const { return grid_; }

  // Distance from q to the nearest obstacle point (voxel centre); +inf for an empty map.
  double DistanceToNearestPoint(const Eigen::Vector3d& q) const;
  // Is any obstacle point within `radius_m` of q (centre distance <= radius)?
  bool AnyPointWithin(const Eigen::Vector3d& q, double radius_m) const;
  // Appends to `out` the obstacle points within `radius_m` of q (out is cleared first).
  void PointsWithin(const Eigen::Vector3d& q, double radius_m, std::vector<Eigen::Vector3d>* out) const;
  // Appends to `out` the obstacle points inside `box` (out is cleared first), in the order
  // of their grid voxels (x fastest, then y, then z), points off the grid last. Cost: one
  // table look-up per (y, z) row of voxels the box covers plus the points of those rows'
  // x range, so it does not scan the box's circumscribed sphere.
  void PointsInBox(const Eigen::AlignedBox3d& box, std::vector<Eigen::Vector3d>* out) const;
  // PointsInBox without the interior points: a point at a voxel centre whose six face
  // neighbour voxels (all inside the grid) each hold a point at their centre. Any segment
  // from outside the obstacle voxels into such a voxel's interior first enters, through a
  // face, a voxel with a neighbour free of obstacle voxels, i.e. a surface voxel; so a
  // convex set with interior that meets no surface voxel's interior meets no interior voxel's
  // either, and region growing (corridors) needs planes for the surface voxels only.
  void SurfacePointsInBox(const Eigen::AlignedBox3d& box, std::vector<Eigen::Vector3d>* out) const;

  // Conservative clearance of q to the nearest obstacle voxel's surface:
  // DistanceToNearestPoint(q) - sqrt(3)/2 * resolution (a voxel's circumradius).
  double VoxelClearance(const Eigen::Vector3d& q) const;

 private:
  struct Index;  // nanoflann KD-tree over the points
  Eigen::AlignedBox3d bounds_;
  double resolution_;
  VoxelGrid grid_;
  std::unique_ptr<Index> index_;  // owns the points too, so the tree's references stay valid
  // Box queries: the points whose voxel is in the grid, as indices into points() sorted by
  // the voxel's linear index (x fastest), with those indices and, per (y, z) row of voxels,
  // where the row's points begin (one more entry at the end); the other points (outside the
  // grid) are tested one by one. Indices, not copies: building the map writes 8 bytes per
  // point and table, not 28.
  struct SortedPoints {
    std::vector<std::uint32_t> keys;
    std::vector<std::uint32_t> ids;  // into points()
    std::vector<std::uint32_t> row_begin;
    void Finish(std::size_t rows, std::size_t row_length);
  };
  void QueryBox(const SortedPoints& sorted, const Eigen::AlignedBox3d& box,
                std::vector<Eigen::Vector3d>* out, const char* query) const;
  void CollectInBox(const SortedPoints& sorted, const Eigen::AlignedBox3d& box,
                    std::vector<Eigen::Vector3d>* out) const;
  SortedPoints grid_points_;
  SortedPoints surface_points_;  // the same without the interior points
  std::vector<Eigen::Vector3d> off_grid_points_;
};

}  // namespace needle
