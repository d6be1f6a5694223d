#include "needle/guide/guide_grid.hpp"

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
  for (int k = 0; k < dims.z(); ++k) {
    for (int j = 0; j < dims.y(); ++j) {
      for (int i = 0; i < dims.x(); ++i) {
        if (grid_.Occupied({i, j, k})) continue;
        const std::uint32_t index = PaddedIndex({i, j, k});
        blocked_[index] = 0;
        column_blocked_[index % stride_z_] = 0;
      }
    }
  }
}

GuideWorkspace::GuideWorkspace() : impl_(std::make_unique<guide_internal::Workspace>()) {}
GuideWorkspace::~GuideWorkspace() = default;
GuideWorkspace::GuideWorkspace(GuideWorkspace&&) noexcept = default;
GuideWorkspace& GuideWorkspace::operator=(GuideWorkspace&&) noexcept = default;

}  // namespace needle
