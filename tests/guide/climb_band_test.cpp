// The climb band of the kColumnProjection heuristic (src/guide/grid_search.hpp): on slabs
// crossed by walls that leave only their top or bottom layers free (the body-clear grid's
// view of an inflated ring), the heuristic stays a consistent lower bound of the exact
// cost-to-go, both searches stay optimal, and it sees the climb the plain projection misses.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <queue>
#include <random>
#include <utility>
#include <vector>

// The heuristic is internal to the guide stage: its header is not part of the public API.
#include "../../src/guide/grid_search.hpp"  // private to the stage
#include "guide/test_maps.hpp"
#include "needle/guide/guide_path.hpp"

namespace needle {
namespace {

using test::kResolution;
constexpr double kTolerance = 1e-9;
constexpr double kSlabLengthM = 3.0, kSlabWidthM = 1.2, kSlabHeightM = 1.5;
constexpr int kFloorLayers = 2;  // occupied layers at the bottom and at the top

// A slab (floor and ceiling layers occupied) with walls across the flight axis x; each wall
// spans a random y range and a z range that leaves 0..2 free layers at the slab's top and
// bottom, plus a little voxel noise. Start and goal at x = 0 and the last x, at height z.
VoxelGrid SlabWithPartialWalls(std::mt19937_64* rng, int walls, bool full_width, int z) {
  VoxelGrid grid(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(),
                                     Eigen::Vector3d(kSlabLengthM, kSlabWidthM, kSlabHeightM)),
                 kResolution);
  const Eigen::Vector3i n = grid.dims();
  const int low = kFloorLayers, high = n.z() - 1 - kFloorLayers;  // free slab layers
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k)
        if (k < low || k > high) grid.SetOccupied({i, j, k});
  std::uniform_int_distribution<int> x_of(2, n.x() - 3), y_of(0, n.y() - 1), gap(0, 2);
  for (int w = 0; w < walls; ++w) {
    const int x = x_of(*rng);
    int y0 = full_width ? 0 : y_of(*rng), y1 = full_width ? n.y() - 1 : y_of(*rng);
    if (y0 > y1) std::swap(y0, y1);
    const int z0 = low + gap(*rng), z1 = high - gap(*rng);
    for (int j = y0; j <= y1; ++j)
      for (int k = z0; k <= z1; ++k) grid.SetOccupied({x, j, k});
  }
  std::bernoulli_distribution noise(0.03);
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = low; k <= high; ++k)
        if (noise(*rng)) grid.SetOccupied({i, j, k});
  grid.SetOccupied({0, n.y() / 2, z}, false);
  grid.SetOccupied({n.x() - 1, n.y() / 2, z}, false);
  return grid;
}

// Moves allowed by the guide's model: every voxel x + d' (d' a non-zero sub-direction of d)
// free, so the mirrored move is allowed too and the graph is undirected.
bool MoveAllowed(const VoxelGrid& grid, const Eigen::Vector3i& from, const Eigen::Vector3i& d) {
  for (int mask = 1; mask < 8; ++mask) {
    Eigen::Vector3i sub = Eigen::Vector3i::Zero();
    bool valid = true;
    for (int a = 0; a < 3; ++a) {
      if ((mask >> a) & 1) {
        valid = valid && d(a) != 0;
        sub(a) = d(a);
      }
    }
    if (valid && grid.Occupied(from + sub)) return false;
  }
  return true;
}

template <typename Visit>
void ForEachMove(const VoxelGrid& grid, const Eigen::Vector3i& from, Visit&& visit) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const Eigen::Vector3i d(dx, dy, dz);
        if (d == Eigen::Vector3i::Zero() || !MoveAllowed(grid, from, d)) continue;
        visit(Eigen::Vector3i(from + d), std::sqrt(static_cast<double>(d.cwiseAbs().sum())));
      }
}

// Exact cost-to-go (voxels) of every voxel: Dijkstra from the goal.
std::vector<double> CostToGo(const VoxelGrid& grid, const Eigen::Vector3i& goal) {
  const Eigen::Vector3i n = grid.dims();
  const auto index = [&](const Eigen::Vector3i& v) {
    return v.x() + n.x() * (v.y() + n.y() * v.z());
  };
  std::vector<double> dist(static_cast<std::size_t>(n.prod()), guide_internal::kInfinity);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  dist[index(goal)] = 0.0;
  open.push({0.0, index(goal)});
  while (!open.empty()) {
    const double d = open.top().first;  // not a structured binding: the lambda below uses d
    const int i = open.top().second;
    open.pop();
    if (d > dist[i]) continue;
    const Eigen::Vector3i v(i % n.x(), (i / n.x()) % n.y(), i / (n.x() * n.y()));
    ForEachMove(grid, v, [&](const Eigen::Vector3i& w, double length) {
      if (d + length < dist[index(w)]) {
        dist[index(w)] = d + length;
        open.push({d + length, index(w)});
      }
    });
  }
  return dist;
}

GuideOptions Options(GuideAlgorithm algorithm, GuideHeuristic heuristic) {
  GuideOptions options;
  options.algorithm = algorithm;
  options.heuristic = heuristic;
  options.time_budget_ms = std::numeric_limits<double>::infinity();
  return options;
}

// The query the slab tests make: from the slab's -x end to its +x end at height z, in the
// middle of its width, with the column heuristic.
guide_internal::SearchProblem AcrossTheSlab(const GuideGrid& grid, int z) {
  const Eigen::Vector3i n = grid.inflated().dims();
  guide_internal::SearchProblem problem;
  problem.grid = &grid;
  problem.heuristic = GuideHeuristic::kColumnProjection;
  problem.goal = Eigen::Vector3i(n.x() - 1, n.y() / 2, z);
  problem.start = Eigen::Vector3i(0, n.y() / 2, z);
  return problem;
}

// h <= exact cost-to-go at every free voxel and h(x) <= |move| + h(y) for every move.
TEST(GuideClimbBand, HeuristicIsAConsistentLowerBoundOnPartialWallSlabs) {
  std::mt19937_64 rng(515);
  int checked = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int z = kFloorLayers + 1 + trial % 9;  // goal heights across the slab
    const GuideGrid grid(SlabWithPartialWalls(&rng, 2 + trial % 5, trial % 3 == 0, z));
    const VoxelGrid& voxels = grid.inflated();
    const Eigen::Vector3i n = voxels.dims();
    const guide_internal::SearchProblem problem = AcrossTheSlab(grid, z);
    guide_internal::Workspace workspace;
    workspace.Begin(grid);
    const guide_internal::Heuristic heuristic(problem, &workspace, /*with_band=*/true);
    const std::vector<double> exact = CostToGo(voxels, problem.goal);
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const Eigen::Vector3i v(i, j, k);
          if (voxels.Occupied(v)) continue;
          const double h = heuristic(v);
          const double d = exact[static_cast<std::size_t>(i + n.x() * (j + n.y() * k))];
          ASSERT_LE(h, d + kTolerance) << "trial " << trial << " voxel " << v.transpose();
          ForEachMove(voxels, v, [&](const Eigen::Vector3i& w, double length) {
            ASSERT_LE(h, length + heuristic(w) + kTolerance)
                << "trial " << trial << " move " << v.transpose() << " -> " << w.transpose();
          });
          ++checked;
        }
  }
  EXPECT_GT(checked, 10000);
}

// Walls across the full width that leave only the top or bottom layers free: every path
// climbs at least t = (the goal's distance to the nearer free extreme layer) and back, which
// the band prices: h(start) >= D + (sqrt 3 - sqrt 2) * 2 t with D >= the straight distance,
// where the projection alone gives the straight distance.
TEST(GuideClimbBand, SeesTheClimbOverAFullWidthPartialWall) {
  std::mt19937_64 rng(9);
  int walled = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int z = kFloorLayers + 4 + trial % 3;
    const GuideGrid grid(SlabWithPartialWalls(&rng, 1, true, z));
    const VoxelGrid& voxels = grid.inflated();
    const Eigen::Vector3i n = voxels.dims();
    const guide_internal::SearchProblem problem = AcrossTheSlab(grid, z);
    const int t = std::min(grid.highest_free_z() - z, z - grid.lowest_free_z());
    const std::vector<double> exact = CostToGo(voxels, problem.goal);
    const double straight = n.x() - 1;
    guide_internal::Workspace workspace;
    workspace.Begin(grid);
    const guide_internal::Heuristic heuristic(problem, &workspace, /*with_band=*/true);
    const double h = heuristic(problem.start);
    const double d = exact[static_cast<std::size_t>(n.x() * (n.y() / 2 + n.y() * z))];
    EXPECT_LE(h, d + kTolerance) << "trial " << trial;
    if (!std::isfinite(d)) continue;
    // Is every wall voxel layer within the band blocked? Then every path leaves the band.
    bool band_cut = false;
    for (int i = 1; i + 1 < n.x() && !band_cut; ++i) {
      bool all = true;
      for (int j = 0; j < n.y() && all; ++j)
        for (int k = z - t + 1; k <= z + t - 1 && all; ++k) all = voxels.Occupied({i, j, k});
      band_cut = all;
    }
    if (!band_cut) continue;
    ++walled;
    EXPECT_GE(h, straight + (guide_internal::kSqrt3 - guide_internal::kSqrt2) * 2 * t - kTolerance)
        << "trial " << trial;
    for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
      const GuideResult r = PlanGuidePathOnGrid(
          grid, voxels.ToCenter(problem.start), voxels.ToCenter(problem.goal),
          Options(algorithm, GuideHeuristic::kColumnProjection), nullptr);
      ASSERT_EQ(r.status, Status::kSuccess);
      EXPECT_NEAR(r.cost_m, d * kResolution, kTolerance) << "trial " << trial;
    }
  }
  EXPECT_GE(walled, 3);
}

// Both searches with the column heuristic return the cost of octile A* on random
// partial-wall slabs with the goal at every height of the slab.
TEST(GuideClimbBand, JpsAndAStarStayOptimalOnPartialWallSlabs) {
  std::mt19937_64 rng(2026);
  GuideWorkspace workspace;
  int solved = 0;
  for (int trial = 0; trial < 90; ++trial) {
    const int z = kFloorLayers + trial % 11;
    const GuideGrid grid(SlabWithPartialWalls(&rng, 1 + trial % 6, trial % 4 == 0, z));
    const VoxelGrid& voxels = grid.inflated();
    const Eigen::Vector3i n = voxels.dims();
    const Eigen::Vector3d start = voxels.ToCenter({0, n.y() / 2, z});
    const Eigen::Vector3d goal = voxels.ToCenter({n.x() - 1, n.y() / 2, z});
    const GuideResult reference = PlanGuidePathOnGrid(
        grid, start, goal, Options(GuideAlgorithm::kAStar, GuideHeuristic::kOctile), nullptr);
    solved += reference.status == Status::kSuccess;
    for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
      const GuideResult r = PlanGuidePathOnGrid(
          grid, start, goal, Options(algorithm, GuideHeuristic::kColumnProjection), &workspace);
      ASSERT_EQ(r.status, reference.status) << "trial " << trial;
      if (r.status != Status::kSuccess) continue;
      EXPECT_NEAR(r.cost_m, reference.cost_m, kTolerance) << "trial " << trial;
    }
  }
  EXPECT_GT(solved, 60);
}

}  // namespace
}  // namespace needle
