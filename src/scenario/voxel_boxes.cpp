// Occupied voxels merged into boxes (format in needle/scenario/voxel_boxes.hpp).
#include "needle/scenario/voxel_boxes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace needle {
namespace {

// Lattice indices beyond this are not exact in a double: such points stay one cube each.
constexpr double kMaxExactIndex = 4503599627370496.0;  // 2^52

// A voxel's lattice index, ordered z, then y, then x (so a run along x is contiguous).
struct Site {
  std::int64_t z, y, x;
  auto operator<=>(const Site&) const = default;
};

}  // namespace

VoxelBoxes MergeVoxels(const std::vector<Eigen::Vector3d>& centers, double resolution_m) {
  if (!std::isfinite(resolution_m) || resolution_m <= 0.0) {
    throw std::invalid_argument("MergeVoxels: resolution_m must be finite and > 0");
  }
  for (std::size_t i = 0; i < centers.size(); ++i) {
    if (!centers[i].allFinite() || (centers[i].array().abs() > kMaxVoxelCoordinateM).any()) {
      throw std::invalid_argument("MergeVoxels: point " + std::to_string(i) +
                                  " is not finite or beyond +-1e9 m");
    }
  }
  VoxelBoxes out;
  if (centers.empty()) return out;
  const Eigen::Vector3d anchor = centers.front();
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * resolution_m);
  std::vector<Site> sites;
  sites.reserve(centers.size());
  for (const Eigen::Vector3d& p : centers) {
    const Eigen::Vector3d f = (p - anchor) / resolution_m;
    const Eigen::Vector3d r = f.array().round();
    if ((r.array().abs() > kMaxExactIndex).any() ||
        ((f - r).array().abs() > VoxelBoxes::kLatticeTolerance).any()) {
      out.boxes.push_back({p, Eigen::Matrix3d::Identity(), half});  // off the lattice
      continue;
    }
    sites.push_back({static_cast<std::int64_t>(r.z()), static_cast<std::int64_t>(r.y()),
                     static_cast<std::int64_t>(r.x())});
  }
  std::sort(sites.begin(), sites.end());
  const std::size_t distinct =
      static_cast<std::size_t>(std::unique(sites.begin(), sites.end()) - sites.begin());
  out.duplicates = sites.size() - distinct;
  sites.resize(distinct);
  out.voxels = out.boxes.size() + sites.size();

  std::vector<std::uint8_t> used(sites.size(), 0);
  // Index of `s` in `sites`, or sites.size() when it is not occupied.
  const auto find = [&](const Site& s) {
    const auto it = std::lower_bound(sites.begin(), sites.end(), s);
    return it != sites.end() && *it == s ? static_cast<std::size_t>(it - sites.begin()) : sites.size();
  };
  // Are the voxels x0..x1 of row (z, y) all occupied and still unused? Consecutive sites of
  // one row are consecutive in `sites`.
  const auto row_free = [&](std::int64_t z, std::int64_t y, std::int64_t x0, std::int64_t x1) {
    const std::size_t first = find({z, y, x0});
    const auto length = static_cast<std::size_t>(x1 - x0 + 1);
    if (first == sites.size() || first + length > sites.size()) return false;
    for (std::size_t k = 0; k < length; ++k) {
      const Site& s = sites[first + k];
      if (used[first + k] || s.z != z || s.y != y || s.x != x0 + static_cast<std::int64_t>(k)) return false;
    }
    return true;
  };
  const auto mark_row = [&](std::int64_t z, std::int64_t y, std::int64_t x0, std::int64_t x1) {
    const std::size_t first = find({z, y, x0});
    for (std::int64_t x = x0; x <= x1; ++x) used[first + static_cast<std::size_t>(x - x0)] = 1;
  };
  const double grow = VoxelBoxes::kLatticeTolerance * resolution_m;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    if (used[i]) continue;
    const Site s = sites[i];
    std::int64_t x1 = s.x;
    while (i + static_cast<std::size_t>(x1 - s.x) + 1 < sites.size()) {
      const std::size_t next = i + static_cast<std::size_t>(x1 - s.x) + 1;
      const Site& n = sites[next];
      if (used[next] || n.z != s.z || n.y != s.y || n.x != x1 + 1) break;
      ++x1;
    }
    std::int64_t y1 = s.y;
    while (row_free(s.z, y1 + 1, s.x, x1)) ++y1;
    std::int64_t z1 = s.z;
    const auto layer_free = [&](std::int64_t z) {
      for (std::int64_t y = s.y; y <= y1; ++y) {
        if (!row_free(z, y, s.x, x1)) return false;
      }
      return true;
    };
    while (layer_free(z1 + 1)) ++z1;
    for (std::int64_t z = s.z; z <= z1; ++z)
      for (std::int64_t y = s.y; y <= y1; ++y) mark_row(z, y, s.x, x1);
    const Eigen::Vector3d lo(static_cast<double>(s.x), static_cast<double>(s.y), static_cast<double>(s.z));
    const Eigen::Vector3d hi(static_cast<double>(x1), static_cast<double>(y1), static_cast<double>(z1));
    GroundTruthBox box;
    box.center = anchor + 0.5 * (lo + hi) * resolution_m;
    box.half_extents = (0.5 * (hi - lo) * resolution_m + half).array() + grow;
    out.boxes.push_back(box);
  }
  return out;
}

}  // namespace needle
