// VoxelizeCloud and CloudBounds: one centre per occupied voxel inside the bounds, counted.
#include "needle/map/cloud_voxels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <tuple>

#include "needle/map/obstacle_map.hpp"

namespace needle {
namespace {

TEST(VoxelizeCloud, OneCentrePerOccupiedVoxelAndCountsTheRest) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 3, 2));
  const double res = 0.1;
  const VoxelGrid grid(bounds, res);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-1.0, 5.0), y(-1.0, 4.0), z(-0.5, 2.5);
  std::vector<Eigen::Vector3d> points;
  std::set<std::tuple<int, int, int>> occupied;
  std::size_t outside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    points.push_back(p);
    const Eigen::Vector3i v = grid.ToIndex(p);
    if (bounds.contains(p) && grid.InBounds(v)) {
      occupied.insert({v.x(), v.y(), v.z()});
    } else {
      ++outside;
    }
  }
  const CloudVoxels out = VoxelizeCloud(points, bounds, res);
  EXPECT_EQ(out.input_points, points.size());
  EXPECT_EQ(out.outside_bounds, outside);
  EXPECT_EQ(out.centers.size(), occupied.size());
  EXPECT_EQ(out.duplicates, points.size() - outside - occupied.size());
  for (const Eigen::Vector3d& c : out.centers) {
    const Eigen::Vector3i v = grid.ToIndex(c);
    EXPECT_TRUE(occupied.count({v.x(), v.y(), v.z()})) << c.transpose();
    EXPECT_TRUE(c.isApprox(grid.ToCenter(v), 1e-12));
  }
  EXPECT_THROW(VoxelizeCloud({Eigen::Vector3d(NAN, 0, 0)}, bounds, res), std::invalid_argument);
}

// A cloud on a lattice keeps its points at the centres of the voxels of its own bounds, and
// start and goal get a metre of room.
TEST(CloudBounds, KeepsALatticeCloudCentredAndRoomAroundStartAndGoal) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 30; ++i) points.emplace_back(-2.95 + 0.1 * i, 3.95, 0.05 + 0.1 * (i % 20));
  const Eigen::Vector3d start(0, 1, 1.5), goal(0, 7, 1.5);
  const Eigen::AlignedBox3d bounds = CloudBounds(points, {start, goal}, 0.1);
  EXPECT_TRUE(bounds.contains(start) && bounds.contains(goal));
  for (const Eigen::Vector3d& p : {start, goal}) {
    EXPECT_GE((p - bounds.min()).minCoeff(), kCloudBoundsRoomM - 1e-9);
    EXPECT_GE((bounds.max() - p).minCoeff(), kCloudBoundsRoomM - 1e-9);
  }
  const CloudVoxels voxels = VoxelizeCloud(points, bounds, 0.1);
  ASSERT_EQ(voxels.centers.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    bool found = false;
    for (const Eigen::Vector3d& c : voxels.centers) found = found || (c - points[i]).norm() < 1e-9;
    EXPECT_TRUE(found) << points[i].transpose();
  }
  EXPECT_THROW(CloudBounds({}, {}, 0.1), std::invalid_argument);
}

TEST(VoxelCount, MatchesTheGridAndNeverOverflows) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-3, 0, 0), Eigen::Vector3d(3, 8, 3));
  EXPECT_DOUBLE_EQ(VoxelCount(bounds, 0.1), static_cast<double>(VoxelGrid(bounds, 0.1).dims().prod()));
  const Eigen::AlignedBox3d huge(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2e154, 10, 3));
  EXPECT_GT(VoxelCount(huge, 0.1), 1e150);
  EXPECT_TRUE(std::isinf(VoxelCount(bounds, 0.0)));
}

// A radius that reaches the middle of the grid from its faces fills it: at once, not by
// stamping a kernel larger than the grid.
TEST(VoxelGridInflated, RadiusBeyondTheGridFillsIt) {
  const VoxelGrid grid(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(40, 20, 3)), 0.1);
  const VoxelGrid full = grid.Inflated(173.0);
  EXPECT_EQ(full.num_occupied(), static_cast<std::size_t>(grid.dims().prod()));
  // Just below half the height: the middle layers stay free.
  const VoxelGrid band = grid.Inflated(1.4);
  EXPECT_FALSE(band.Occupied(Eigen::Vector3i(200, 100, 14)));
  EXPECT_TRUE(band.Occupied(Eigen::Vector3i(200, 100, 13)));
  EXPECT_FALSE(band.Occupied(Eigen::Vector3i(200, 100, 15)));
}

}  // namespace
}  // namespace needle
