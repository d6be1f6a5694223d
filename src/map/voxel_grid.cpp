// Dense occupancy grid over the map bounds; x is the fastest-varying index so that a run of
// voxels along x is contiguous in memory (used by Inflated to stamp whole rows).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "needle/map/cloud_voxels.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {
namespace {

// Upper bound on the number of voxels (1 GiB of uint8 cells): a grid larger than this is a
// caller's mistake (resolution far too fine for the bounds), not a map to allocate.
constexpr double kMaxVoxels = static_cast<double>(1u << 30);
// Tolerance when rounding an extent to a whole number of voxels, in voxels: 40 m / 0.1 m
// evaluates to 400.00000000000006 and must give 400 voxels, not 401.
constexpr double kVoxelCountTolerance = 1e-9;
// Tolerance on squared radii in voxel units, so that a radius of exactly k voxels includes the
// voxel k away despite rounding in radius / resolution.
constexpr double kRadiusTolerance = 1e-9;
// Indices are clamped to this magnitude before the float-to-int conversion so that far-away
// or non-finite points give a valid out-of-bounds index instead of undefined behaviour.
constexpr double kMaxIndexMagnitude = static_cast<double>(1 << 30);

}  // namespace

double VoxelCount(const Eigen::AlignedBox3d& bounds, double resolution_m) {
  if (!std::isfinite(resolution_m) || resolution_m <= 0.0 || !bounds.min().allFinite() ||
      !bounds.max().allFinite()) {
    return std::numeric_limits<double>::infinity();
  }
  const Eigen::Vector3d counts = (bounds.sizes() / resolution_m).array() - kVoxelCountTolerance;
  double total = 1.0;
  for (int a = 0; a < 3; ++a) total *= std::max(1.0, std::ceil(counts(a)));
  return total;
}

VoxelGrid::VoxelGrid(const Eigen::AlignedBox3d& bounds, double resolution_m) {
  if (!std::isfinite(resolution_m) || resolution_m <= 0.0) {
    throw std::invalid_argument("VoxelGrid: resolution_m must be finite and > 0, got " +
                                std::to_string(resolution_m));
  }
  if (!bounds.min().allFinite() || !bounds.max().allFinite()) {
    throw std::invalid_argument("VoxelGrid: bounds must be finite");
  }
  if ((bounds.max().array() <= bounds.min().array()).any()) {
    throw std::invalid_argument("VoxelGrid: bounds must have positive extent on every axis");
  }
  const Eigen::Vector3d counts = (bounds.sizes() / resolution_m).array() - kVoxelCountTolerance;
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double n = std::max(1.0, std::ceil(counts(a)));
    total *= n;
    if (total > kMaxVoxels) {
      throw std::invalid_argument("VoxelGrid: bounds / resolution_m give more than 2^30 voxels");
    }
    dims_(a) = static_cast<int>(n);
  }
  origin_ = bounds.min();
  resolution_ = resolution_m;
  cells_.assign(static_cast<std::size_t>(total), 0);
}

bool VoxelGrid::InBounds(const Eigen::Vector3i& index) const {
  return (index.array() >= 0).all() && (index.array() < dims_.array()).all();
}

Eigen::Vector3i VoxelGrid::ToIndex(const Eigen::Vector3d& point) const {
  Eigen::Vector3i index;
  for (int a = 0; a < 3; ++a) {
    double f = std::floor((point(a) - origin_(a)) / resolution_);
    if (std::isnan(f)) f = -1.0;  // a NaN point is nowhere: report it out of bounds
    f = std::clamp(f, -kMaxIndexMagnitude, kMaxIndexMagnitude);
    index(a) = static_cast<int>(f);
  }
  return index;
}

Eigen::Vector3d VoxelGrid::ToCenter(const Eigen::Vector3i& index) const {
  return origin_ + (index.cast<double>().array() + 0.5).matrix() * resolution_;
}

std::size_t VoxelGrid::Linear(const Eigen::Vector3i& index) const {
  return static_cast<std::size_t>(index.x()) +
         static_cast<std::size_t>(dims_.x()) *
             (static_cast<std::size_t>(index.y()) +
              static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(index.z()));
}

bool VoxelGrid::Occupied(const Eigen::Vector3i& index) const {
  if (!InBounds(index)) return true;
  return cells_[Linear(index)] != 0;
}

void VoxelGrid::SetOccupied(const Eigen::Vector3i& index, bool occupied) {
  if (!InBounds(index)) return;
  cells_[Linear(index)] = occupied ? 1 : 0;
}

std::size_t VoxelGrid::num_occupied() const {
  return static_cast<std::size_t>(std::count_if(cells_.begin(), cells_.end(),
                                                [](std::uint8_t c) { return c != 0; }));
}

VoxelGrid VoxelGrid::Inflated(double radius_m) const { return Inflated(radius_m, true); }

VoxelGrid VoxelGrid::Inflated(double radius_m, bool bounds_are_walls) const {
  if (!std::isfinite(radius_m) || radius_m < 0.0) {
    throw std::invalid_argument("VoxelGrid::Inflated: radius_m must be finite and >= 0, got " +
                                std::to_string(radius_m));
  }
  VoxelGrid out = *this;
  if (cells_.empty()) return out;
  const double r_vox = radius_m / resolution_;
  const double r2 = r_vox * r_vox + kRadiusTolerance;
  const int reach = static_cast<int>(std::floor(std::sqrt(r2)));
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  if (bounds_are_walls) {
    // The voxel farthest from every face is (n + 1) / 2 voxels from the outside on each axis
    // (see the walls below): a radius reaching that far from the nearest face fills the grid,
    // and stamping a kernel of that size (a 100 m body) would take minutes.
    int deepest = std::numeric_limits<int>::max();
    for (int a = 0; a < 3; ++a) deepest = std::min(deepest, (dims_(a) + 1) / 2);
    if (static_cast<double>(deepest) * deepest <= r2) {
      std::fill(out.cells_.begin(), out.cells_.end(), std::uint8_t{1});
      return out;
    }
  }

  // The sphere kernel as rows along x: for each (dy, dz) offset the half-length of the run
  // of x offsets inside the sphere. Stamping a row is one contiguous fill. Offsets that leave
  // the grid on y or z whatever the voxel are left out.
  struct Row {
    int dy, dz, half;
  };
  std::vector<Row> kernel;
  const int reach_y = std::min(reach, ny - 1), reach_z = std::min(reach, nz - 1);
  for (int dz = -reach_z; dz <= reach_z; ++dz) {
    for (int dy = -reach_y; dy <= reach_y; ++dy) {
      const double rest = r2 - static_cast<double>(dy * dy + dz * dz);
      if (rest < 0.0) continue;
      kernel.push_back({dy, dz, static_cast<int>(std::floor(std::sqrt(rest)))});
    }
  }

  const auto occupied_in = [&](int x, int y, int z) {
    return cells_[static_cast<std::size_t>(x) +
                  static_cast<std::size_t>(nx) *
                      (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * z)] != 0;
  };
  std::uint8_t* dst = out.cells_.data();
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        if (!occupied_in(x, y, z)) continue;
        // Only surface voxels need stamping: the nearest occupied voxel to any free voxel has
        // a free 6-neighbour (one step towards the free voxel is strictly closer to it).
        const bool surface = (x > 0 && !occupied_in(x - 1, y, z)) ||
                             (x + 1 < nx && !occupied_in(x + 1, y, z)) ||
                             (y > 0 && !occupied_in(x, y - 1, z)) ||
                             (y + 1 < ny && !occupied_in(x, y + 1, z)) ||
                             (z > 0 && !occupied_in(x, y, z - 1)) ||
                             (z + 1 < nz && !occupied_in(x, y, z + 1));
        if (!surface) continue;
        for (const Row& row : kernel) {
          const int yy = y + row.dy, zz = z + row.dz;
          if (yy < 0 || yy >= ny || zz < 0 || zz >= nz) continue;
          const int x0 = std::max(0, x - row.half), x1 = std::min(nx - 1, x + row.half);
          std::uint8_t* base =
              dst + static_cast<std::size_t>(nx) *
                        (static_cast<std::size_t>(yy) + static_cast<std::size_t>(ny) * zz);
          std::fill(base + x0, base + x1 + 1, std::uint8_t{1});
        }
      }
    }
  }

  if (bounds_are_walls) {
    // The nearest out-of-bounds voxel to an in-bounds voxel lies straight across the nearest
    // face: index -1 or dims on one axis, so its centre distance is (i + 1) or (n - i) voxels.
    for (int z = 0; z < nz; ++z) {
      const int dz = std::min(z + 1, nz - z);
      for (int y = 0; y < ny; ++y) {
        const int dyz = std::min(dz, std::min(y + 1, ny - y));
        std::uint8_t* base =
            dst + static_cast<std::size_t>(nx) *
                      (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * z);
        if (static_cast<double>(dyz) * dyz <= r2) {
          std::fill(base, base + nx, std::uint8_t{1});
          continue;
        }
        const int band = std::min(reach, nx);  // x within `reach` of either x face
        for (int x = 0; x < band; ++x) {
          base[x] = 1;
          base[nx - 1 - x] = 1;
        }
      }
    }
  }
  return out;
}

}  // namespace needle
