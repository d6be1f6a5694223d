// MergeVoxels: the boxes cover exactly the voxels' cubes, each voxel once.
#include "needle/scenario/voxel_boxes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace needle {
namespace {

bool InBox(const GroundTruthBox& b, const Eigen::Vector3d& p) {
  return ((p - b.center).cwiseAbs().array() <= b.half_extents.array()).all();
}

// Random voxel sets on a shifted lattice, with duplicates and a few points off the lattice:
// a probe is in some box iff it is in some voxel's cube, and lattice boxes do not overlap.
TEST(MergeVoxels, BoxesCoverExactlyTheCubes) {
  std::mt19937 rng(7);
  const double res = 0.1;
  const Eigen::Vector3d origin(0.0123, -4.56, 0.7);
  std::uniform_int_distribution<int> cell(0, 9);
  std::uniform_real_distribution<double> probe(-0.05, 1.05);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Vector3d> centers;
    std::set<std::tuple<int, int, int>> distinct;
    const int n = 20 + 40 * trial;
    for (int i = 0; i < n; ++i) {
      const int x = cell(rng), y = cell(rng), z = cell(rng) / 3;
      distinct.insert({x, y, z});
      centers.push_back(origin + res * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5));
      if (i % 7 == 0) centers.push_back(centers.back());  // a duplicate
    }
    const std::size_t off_lattice = 3;
    for (std::size_t i = 0; i < off_lattice; ++i) {
      centers.push_back(origin + Eigen::Vector3d(unit(rng), unit(rng), 0.3 * unit(rng)) + Eigen::Vector3d::Constant(0.0371));
    }
    const VoxelBoxes merged = MergeVoxels(centers, res);
    EXPECT_EQ(merged.voxels, distinct.size() + off_lattice);
    EXPECT_LE(merged.boxes.size(), merged.voxels);
    double volume = 0.0;
    for (const GroundTruthBox& b : merged.boxes) volume += 8.0 * b.half_extents.prod();
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = origin + Eigen::Vector3d(probe(rng), probe(rng), 0.4 * probe(rng));
      bool in_cube = false;
      for (const Eigen::Vector3d& c : centers) in_cube = in_cube || ((p - c).cwiseAbs().array() <= 0.5 * res).all();
      bool in_box = false;
      for (const GroundTruthBox& b : merged.boxes) in_box = in_box || InBox(b, p);
      EXPECT_EQ(in_box, in_cube) << p.transpose();
    }
    const double cube = res * res * res;
    // Lattice boxes are disjoint but for the tolerance they are grown by; each point off the
    // lattice is one cube.
    EXPECT_NEAR(volume, static_cast<double>(distinct.size() + off_lattice) * cube, 1e-4 * volume);
  }
}

TEST(MergeVoxels, ASolidSlabIsOneBox) {
  std::vector<Eigen::Vector3d> centers;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 30; ++j)
      for (int k = 0; k < 2; ++k) centers.emplace_back(0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.05 + 0.1 * k);
  const VoxelBoxes merged = MergeVoxels(centers, 0.1);
  ASSERT_EQ(merged.boxes.size(), 1u);
  EXPECT_NEAR(merged.boxes[0].half_extents.x(), 2.0, 1e-6);
  EXPECT_NEAR(merged.boxes[0].half_extents.y(), 1.5, 1e-6);
  EXPECT_NEAR(merged.boxes[0].half_extents.z(), 0.1, 1e-6);
  EXPECT_EQ(merged.duplicates, 0u);
}

TEST(MergeVoxels, RejectsWhatFclAndMujocoCannotHold) {
  EXPECT_THROW(MergeVoxels({Eigen::Vector3d(1.5e9, 0, 0)}, 0.1), std::invalid_argument);
  EXPECT_THROW(MergeVoxels({Eigen::Vector3d(0, NAN, 0)}, 0.1), std::invalid_argument);
  EXPECT_THROW(MergeVoxels({Eigen::Vector3d::Zero()}, 0.0), std::invalid_argument);
  EXPECT_TRUE(MergeVoxels({}, 0.1).boxes.empty());
}

}  // namespace
}  // namespace needle
