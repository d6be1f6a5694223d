#include "needle/guide/guide_grid.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "guide/grid_search.hpp"

namespace needle {

GuideGrid::GuideGrid(VoxelGrid inflated_grid) : grid_(std::move(inflated_grid)) {
  const Eigen::Vector3i& dims = grid_.dims();
  padded_dims_ = dims + Eigen::Vector3i::Constant(2);
  const std::uint64_t size = static_cast<std::uint64_t>(padded_dims_.x()) *
                             static_cast<std::uint64_t>(padded_dims_.y()) *
                             static_cast<std::uint64_t>(padded_dims_.z());
  // Record and cell indices are 32-bit.
  if (size >= std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("GuideGrid: the padded grid must have fewer than 2^32 voxels");
  }
  stride_y_ = padded_dims_.x();
  stride_z_ = static_cast<std::int64_t>(padded_dims_.x()) * padded_dims_.y();
  blocked_.assign(static_cast<std::size_t>(size), 1);
  column_blocked_.assign(static_cast<std::size_t>(stride_z_), 1);
  // Row by row (x fastest in both layouts): a column stays blocked while every voxel is.
  const std::uint8_t* cells = grid_.cells();
  lowest_free_z_ = dims.z();
  highest_free_z_ = -1;
  for (int k = 0; k < dims.z(); ++k) {
    bool layer_free = false;
    for (int j = 0; j < dims.y(); ++j) {
      const std::uint8_t* row =
          cells + static_cast<std::size_t>(dims.x()) *
                      (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims.y()) * k);
      const std::uint32_t first = PaddedIndex({0, j, k});
      std::uint8_t* padded = blocked_.data() + first;
      std::uint8_t* column = column_blocked_.data() + first % stride_z_;
      for (int i = 0; i < dims.x(); ++i) {
        const std::uint8_t occupied = row[i] != 0 ? 1 : 0;
        padded[i] = occupied;
        column[i] &= occupied;
        layer_free = layer_free || occupied == 0;
      }
    }
    if (layer_free) {
      lowest_free_z_ = std::min(lowest_free_z_, k);
      highest_free_z_ = k;
    }
  }
}

GuideWorkspace::GuideWorkspace() : impl_(std::make_unique<guide_internal::Workspace>()) {}
GuideWorkspace::~GuideWorkspace() = default;
GuideWorkspace::GuideWorkspace(GuideWorkspace&&) noexcept = default;
GuideWorkspace& GuideWorkspace::operator=(GuideWorkspace&&) noexcept = default;

}  // namespace needle
