#pragma once
// The prepared map and the reusable per-query memory of the guide search.
//
// GuideGrid ("model"): built once per inflated grid. Holds the grid and a padded copy of
// its occupancy, one byte per voxel with a 1-voxel occupied border, so that the hot loops
// index neighbours by a constant linear offset without bounds checks (the map edge is a
// wall, as VoxelGrid::Occupied says), and the column projection used by the
// kColumnProjection heuristic.
//
// GuideWorkspace ("data"): the node table (a hash table from padded voxel to node, sized to
// the nodes a search creates and invalidated by a generation counter instead of being
// cleared), open list, forced-neighbour memo and heuristic arrays. Reusing one across queries makes a query allocate nothing once the
// workspace has grown to the map; a workspace may serve grids of different sizes (it
// regrows). Not thread-safe: one workspace per thread.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "needle/map/obstacle_map.hpp"

namespace needle {

class GuideGrid {
 public:
  GuideGrid() = default;
  // Throws std::invalid_argument when the padded grid has 2^32 voxels or more.
  explicit GuideGrid(VoxelGrid inflated_grid);

  const VoxelGrid& inflated() const { return grid_; }
  const Eigen::Vector3i& dims() const { return grid_.dims(); }
  double resolution() const { return grid_.resolution(); }

  // Padded layout: voxel (i, j, k) of the grid is padded cell (i+1, j+1, k+1).
  const Eigen::Vector3i& padded_dims() const { return padded_dims_; }
  std::int64_t stride_y() const { return stride_y_; }
  std::int64_t stride_z() const { return stride_z_; }
  std::size_t padded_size() const { return blocked_.size(); }
  // 1 for an occupied (or border) padded cell, 0 for a free one.
  const std::uint8_t* blocked() const { return blocked_.data(); }
  // Padded 2-D (x, y) projection: 0 when some voxel of the column is free, else 1.
  const std::uint8_t* column_blocked() const { return column_blocked_.data(); }
  // Lowest and highest voxel z holding a free voxel (lowest > highest when none is free).
  int lowest_free_z() const { return lowest_free_z_; }
  int highest_free_z() const { return highest_free_z_; }

  std::uint32_t PaddedIndex(const Eigen::Vector3i& voxel) const {
    return static_cast<std::uint32_t>((voxel.x() + 1) + stride_y_ * (voxel.y() + 1) +
                                      stride_z_ * (voxel.z() + 1));
  }
  Eigen::Vector3i VoxelOf(std::uint32_t padded_index) const {
    const std::int64_t i = padded_index;
    return Eigen::Vector3i(static_cast<int>(i % stride_y_) - 1,
                           static_cast<int>((i % stride_z_) / stride_y_) - 1,
                           static_cast<int>(i / stride_z_) - 1);
  }

 private:
  VoxelGrid grid_;
  Eigen::Vector3i padded_dims_ = Eigen::Vector3i::Zero();
  std::int64_t stride_y_ = 0;
  std::int64_t stride_z_ = 0;
  std::vector<std::uint8_t> blocked_;
  std::vector<std::uint8_t> column_blocked_;
  int lowest_free_z_ = 0;
  int highest_free_z_ = -1;
};

namespace guide_internal {
struct Workspace;
}

class GuideWorkspace {
 public:
  GuideWorkspace();
  ~GuideWorkspace();
  GuideWorkspace(GuideWorkspace&&) noexcept;
  GuideWorkspace& operator=(GuideWorkspace&&) noexcept;
  GuideWorkspace(const GuideWorkspace&) = delete;
  GuideWorkspace& operator=(const GuideWorkspace&) = delete;

  guide_internal::Workspace& impl() { return *impl_; }

 private:
  std::unique_ptr<guide_internal::Workspace> impl_;
};

}  // namespace needle
