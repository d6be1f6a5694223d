#include "needle/guide/guide_path.hpp"

#include <gtest/gtest.h>

#include <random>

#include "guide/test_maps.hpp"

namespace needle {
namespace {

using test::kResolution;

// Every voxel the closed segment touches is free: dense samples, each nudged by +-eps on
// every axis so that points on voxel faces, edges and corners test all adjacent voxels.
bool SegmentFree(const VoxelGrid& grid, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  constexpr double kNudge = 1e-7;
  const int samples = 2 + static_cast<int>(100.0 * (b - a).norm() / grid.resolution());
  for (int s = 0; s <= samples; ++s) {
    const Eigen::Vector3d q = a + (b - a) * (static_cast<double>(s) / samples);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d nudge((corner & 1) ? kNudge : -kNudge, (corner & 2) ? kNudge : -kNudge,
                                  (corner & 4) ? kNudge : -kNudge);
      if (grid.Occupied(grid.ToIndex(q + nudge))) return false;
    }
  }
  return true;
}

double PolylineLength(const std::vector<Eigen::Vector3d>& path, std::size_t first,
                      std::size_t last) {
  double length = 0.0;
  for (std::size_t i = first; i < last; ++i) length += (path[i + 1] - path[i]).norm();
  return length;
}

void ExpectValidPath(const VoxelGrid& grid, const GuideResult& r, const Eigen::Vector3d& start,
                     const Eigen::Vector3d& goal) {
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_EQ(r.path.front(), start);
  EXPECT_EQ(r.path.back(), goal);
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    EXPECT_TRUE(SegmentFree(grid, r.path[i], r.path[i + 1])) << "segment " << i;
  }
  // Between the start and goal voxel centres the polyline is the grid path: same length.
  const std::size_t first = (grid.ToCenter(grid.ToIndex(start)) - start).norm() < 1e-12 ? 0 : 1;
  const std::size_t last = (grid.ToCenter(grid.ToIndex(goal)) - goal).norm() < 1e-12 ? r.path.size() - 1
                                                                      : r.path.size() - 2;
  EXPECT_NEAR(PolylineLength(r.path, first, last), r.cost_m, 1e-9);
}

GuideOptions WithAlgorithm(GuideAlgorithm algorithm,
                           GuideHeuristic heuristic = GuideHeuristic::kColumnProjection) {
  GuideOptions options;
  options.algorithm = algorithm;
  options.heuristic = heuristic;
  options.time_budget_ms = std::numeric_limits<double>::infinity();
  return options;
}

// A random voxel grid of `size`, start and goal at opposite corners (cleared).
VoxelGrid RandomVoxelGrid(std::mt19937_64* rng, const Eigen::Vector3d& size, double density) {
  VoxelGrid grid(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), size), kResolution);
  std::bernoulli_distribution occupied(density);
  for (int i = 0; i < grid.dims().x(); ++i)
    for (int j = 0; j < grid.dims().y(); ++j)
      for (int k = 0; k < grid.dims().z(); ++k)
        if (occupied(*rng)) grid.SetOccupied({i, j, k});
  grid.SetOccupied({0, 0, 0}, false);
  grid.SetOccupied(grid.dims() - Eigen::Vector3i::Ones(), false);
  return grid;
}

// Random voxel noise exercises every forced-neighbour configuration of the 3x3x3 block.
TEST(GuidePath, JpsCostEqualsAStarOnRandomVoxelGrids) {
  std::mt19937_64 rng(2024);
  int solved = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const Eigen::Vector3d size(2.0 + 0.1 * (trial % 7), 1.6, 0.4 + 0.1 * (trial % 5));
    VoxelGrid grid(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), size), kResolution);
    std::bernoulli_distribution occupied(0.15 + 0.2 * (trial % 4) / 3.0);
    for (int i = 0; i < grid.dims().x(); ++i)
      for (int j = 0; j < grid.dims().y(); ++j)
        for (int k = 0; k < grid.dims().z(); ++k)
          if (occupied(rng)) grid.SetOccupied({i, j, k});
    const Eigen::Vector3d start = grid.ToCenter({0, 0, 0});
    const Eigen::Vector3d goal = grid.ToCenter(grid.dims() - Eigen::Vector3i::Ones());
    grid.SetOccupied(grid.ToIndex(start), false);
    grid.SetOccupied(grid.ToIndex(goal), false);
    const GuideResult jps = PlanGuidePathOnGrid(grid, start, goal,
                                                WithAlgorithm(GuideAlgorithm::kJumpPointSearch));
    // The reference: plain A* with the octile heuristic.
    const GuideResult astar = PlanGuidePathOnGrid(
        grid, start, goal, WithAlgorithm(GuideAlgorithm::kAStar, GuideHeuristic::kOctile));
    ASSERT_EQ(jps.status, astar.status) << "trial " << trial;
    if (astar.status != Status::kSuccess) {
      EXPECT_EQ(astar.status, Status::kNoPath);
      continue;
    }
    ++solved;
    EXPECT_NEAR(jps.cost_m, astar.cost_m, 1e-9) << "trial " << trial;
    ExpectValidPath(grid, jps, start, goal);
    ExpectValidPath(grid, astar, start, goal);
  }
  EXPECT_GT(solved, 60);  // the mix of densities gives both solvable and blocked grids
}

TEST(GuidePath, JpsCostEqualsAStarOnRandomObstacleMaps) {
  int solved = 0, jps_fewer = 0;
  std::size_t jps_expansions = 0, astar_expansions = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const test::TestWorld world = test::RandomWorld(seed, Eigen::Vector3d(8.0, 5.0, 2.0), 40);
    const ObstacleMap map = world.Map();
    const GuideResult jps = PlanGuidePath(map, world.start, world.goal,
                                          WithAlgorithm(GuideAlgorithm::kJumpPointSearch));
    const GuideResult astar = PlanGuidePath(map, world.start, world.goal,
                                            WithAlgorithm(GuideAlgorithm::kAStar));
    ASSERT_EQ(jps.status, astar.status) << "seed " << seed << ": " << jps.message;
    if (astar.status != Status::kSuccess) continue;
    EXPECT_NEAR(jps.cost_m, astar.cost_m, 1e-9) << "seed " << seed;
    ++solved;
    jps_expansions += jps.expansions;
    astar_expansions += astar.expansions;
    jps_fewer += jps.expansions < astar.expansions;
    const VoxelGrid inflated =
        map.occupancy().Inflated(GuideInflationRadius(GuideOptions{}, map.resolution()));
    ExpectValidPath(inflated, jps, world.start, world.goal);
    // Centre clearance: every voxel centre on the path keeps centre_clearance_m from every
    // obstacle voxel's surface (the voxel circumradius bounds the centre-to-surface gap).
    for (std::size_t i = 1; i + 1 < jps.path.size(); ++i) {
      EXPECT_GE(map.DistanceToNearestPoint(jps.path[i]) - 0.5 * std::sqrt(3.0) * kResolution,
                GuideOptions{}.centre_clearance_m);
    }
  }
  // The point of pruning, over the worlds: with the column heuristic's climb term A* can
  // walk almost straight to the goal on a world where the bound is nearly exact, and then
  // expands fewer nodes than JPS (which expands the tied jump points around it), so the
  // claim is made for the total and most worlds, not for every one.
  ASSERT_GT(solved, 20);
  EXPECT_LT(2 * jps_expansions, astar_expansions);
  EXPECT_GE(10 * jps_fewer, 9 * solved);
}

// The forced-neighbour memo stores one mirror image per block (directions with no negative
// component): the four diagonals of the box, both ways, send the search along directions of
// every sign, and a wrong reflection would prune a neighbour some optimal path needs.
TEST(GuidePath, JpsCostEqualsAStarBetweenEveryPairOfOppositeCorners) {
  std::mt19937_64 rng(31337);
  GuideWorkspace workspace;
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector3d size(1.4 + 0.2 * (trial % 3), 1.0 + 0.1 * (trial % 4),
                               0.4 + 0.1 * (trial % 3));
    VoxelGrid voxels = RandomVoxelGrid(&rng, size, 0.15 + 0.2 * (trial % 4) / 3.0);
    const Eigen::Vector3i last = voxels.dims() - Eigen::Vector3i::Ones();
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3i from((corner & 1) ? last.x() : 0, (corner & 2) ? last.y() : 0,
                                 (corner & 4) ? last.z() : 0);
      voxels.SetOccupied(from, false);
    }
    const GuideGrid grid(voxels);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3i from((corner & 1) ? last.x() : 0, (corner & 2) ? last.y() : 0,
                                 (corner & 4) ? last.z() : 0);
      const Eigen::Vector3d start = voxels.ToCenter(from);
      const Eigen::Vector3d goal = voxels.ToCenter(last - from);
      const GuideResult reference = PlanGuidePathOnGrid(
          grid, start, goal, WithAlgorithm(GuideAlgorithm::kAStar, GuideHeuristic::kOctile),
          nullptr);
      const GuideResult jps = PlanGuidePathOnGrid(
          grid, start, goal, WithAlgorithm(GuideAlgorithm::kJumpPointSearch), &workspace);
      ASSERT_EQ(jps.status, reference.status) << "trial " << trial << " corner " << corner;
      if (reference.status != Status::kSuccess) continue;
      ++solved;
      EXPECT_NEAR(jps.cost_m, reference.cost_m, 1e-9) << "trial " << trial << " corner " << corner;
      ExpectValidPath(voxels, jps, start, goal);
    }
  }
  EXPECT_GT(solved, 100);
}

// A straight run along a flat wall (here the map's floor) has no forced neighbours: the
// cell a jump came from is not one (it is reached by the empty path), so the jump along the
// floor stops only every kMaxJumpSteps (8) cells, not at every cell next to the wall.
TEST(GuidePath, JumpAlongAFlatWallDoesNotStopAtEveryCell) {
  const VoxelGrid voxels(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(4.0, 1.0, 1.0)),
                         kResolution);
  const Eigen::Vector3d start = voxels.ToCenter({0, 5, 0});
  const Eigen::Vector3d goal = voxels.ToCenter({voxels.dims().x() - 1, 5, 0});
  const GuideResult r =
      PlanGuidePathOnGrid(voxels, start, goal, WithAlgorithm(GuideAlgorithm::kJumpPointSearch));
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_NEAR(r.cost_m, (voxels.dims().x() - 1) * kResolution, 1e-9);
  const int run_cells = voxels.dims().x() - 1;
  EXPECT_LT(r.expansions, static_cast<std::size_t>(run_cells / 2));
  ExpectValidPath(voxels, r, start, goal);
}

// Tall random grids with the start and goal at different heights: the climb term of the
// column heuristic (alpha * D + beta * |dz|) is what bounds the cost there, so an
// overestimating beta shows up as a longer path than the octile A* reference.
TEST(GuidePath, ColumnHeuristicWithClimbStaysOptimalOnTallGrids) {
  std::mt19937_64 rng(4242);
  GuideWorkspace workspace;
  int solved = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const Eigen::Vector3d size(0.8 + 0.2 * (trial % 4), 0.6 + 0.1 * (trial % 3),
                               1.0 + 0.2 * (trial % 3));
    const GuideGrid grid(RandomVoxelGrid(&rng, size, 0.1 + 0.2 * (trial % 4) / 3.0));
    const VoxelGrid& voxels = grid.inflated();
    const Eigen::Vector3d start = voxels.ToCenter({0, 0, 0});
    const Eigen::Vector3d goal = voxels.ToCenter(voxels.dims() - Eigen::Vector3i::Ones());
    const GuideResult reference = PlanGuidePathOnGrid(
        grid, start, goal, WithAlgorithm(GuideAlgorithm::kAStar, GuideHeuristic::kOctile),
        nullptr);
    if (reference.status != Status::kSuccess) continue;
    ++solved;
    for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
      const GuideResult r = PlanGuidePathOnGrid(
          grid, start, goal, WithAlgorithm(algorithm, GuideHeuristic::kColumnProjection),
          &workspace);
      ASSERT_EQ(r.status, Status::kSuccess) << "trial " << trial;
      EXPECT_NEAR(r.cost_m, reference.cost_m, 1e-9) << "trial " << trial;
      ExpectValidPath(voxels, r, start, goal);
    }
  }
  EXPECT_GT(solved, 30);
}

// Every (algorithm, heuristic) pair against plain A* with the octile heuristic, the
// reference, on random voxel noise; one workspace serves every query and every grid size
// (its slot table regrows, its generations invalidate old records).
TEST(GuidePath, EveryAlgorithmAndHeuristicMatchesOctileAStar) {
  std::mt19937_64 rng(77);
  GuideWorkspace workspace;
  int solved = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Eigen::Vector3d size(1.2 + 0.2 * (trial % 6), 1.0 + 0.1 * (trial % 5),
                               0.3 + 0.1 * (trial % 4));
    const VoxelGrid voxels = RandomVoxelGrid(&rng, size, 0.1 + 0.25 * (trial % 5) / 4.0);
    const GuideGrid grid(voxels);
    const Eigen::Vector3d start = voxels.ToCenter({0, 0, 0});
    const Eigen::Vector3d goal = voxels.ToCenter(voxels.dims() - Eigen::Vector3i::Ones());
    const GuideResult reference = PlanGuidePathOnGrid(
        grid, start, goal, WithAlgorithm(GuideAlgorithm::kAStar, GuideHeuristic::kOctile),
        nullptr);
    solved += reference.status == Status::kSuccess;
    for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
      for (auto heuristic : {GuideHeuristic::kOctile, GuideHeuristic::kColumnProjection}) {
        const GuideResult r = PlanGuidePathOnGrid(grid, start, goal,
                                                  WithAlgorithm(algorithm, heuristic), &workspace);
        ASSERT_EQ(r.status, reference.status) << "trial " << trial;
        if (r.status != Status::kSuccess) continue;
        EXPECT_NEAR(r.cost_m, reference.cost_m, 1e-9) << "trial " << trial;
        ExpectValidPath(voxels, r, start, goal);
      }
    }
  }
  EXPECT_GT(solved, 40);
}

// The prepared-grid overload with a reused workspace returns what the VoxelGrid overload
// returns (same path, not only the same cost), query after query.
TEST(GuidePath, PreparedGridAndReusedWorkspaceGiveTheSameResult) {
  GuideWorkspace workspace;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const test::TestWorld world = test::RandomWorld(seed, Eigen::Vector3d(6.0, 4.0, 1.5), 30);
    const ObstacleMap map = world.Map();
    const VoxelGrid inflated =
        map.occupancy().Inflated(GuideInflationRadius(GuideOptions{}, map.resolution()));
    const GuideGrid grid(inflated);
    EXPECT_EQ(grid.dims(), inflated.dims());
    for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
      const GuideOptions options = WithAlgorithm(algorithm);
      const GuideResult a = PlanGuidePathOnGrid(inflated, world.start, world.goal, options);
      const GuideResult b = PlanGuidePathOnGrid(grid, world.start, world.goal, options, &workspace);
      const GuideResult c = PlanGuidePathOnGrid(grid, world.start, world.goal, options, &workspace);
      ASSERT_EQ(a.status, b.status) << "seed " << seed;
      EXPECT_EQ(a.path, b.path) << "seed " << seed;
      EXPECT_EQ(b.path, c.path) << "seed " << seed;
      EXPECT_EQ(b.expansions, c.expansions) << "seed " << seed;
    }
  }
}

// The column heuristic sees full-height walls: behind a wall with one far door, it saves
// expansions against the octile heuristic (the cost stays the same).
TEST(GuidePath, ColumnHeuristicPrunesBehindFullHeightWalls) {
  test::TestWorld world = test::SlotWorld(0.65, 0.6);
  world.start = Eigen::Vector3d(1.0, 3.0, 1.0);
  world.goal = Eigen::Vector3d(5.0, 3.0, 1.0);
  const ObstacleMap map = world.Map();
  for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
    const GuideResult octile = PlanGuidePath(
        map, world.start, world.goal, WithAlgorithm(algorithm, GuideHeuristic::kOctile));
    const GuideResult column = PlanGuidePath(
        map, world.start, world.goal, WithAlgorithm(algorithm, GuideHeuristic::kColumnProjection));
    ASSERT_EQ(octile.status, Status::kSuccess);
    ASSERT_EQ(column.status, Status::kSuccess);
    EXPECT_NEAR(octile.cost_m, column.cost_m, 1e-9);
    EXPECT_LT(2 * column.expansions, octile.expansions);
  }
}

TEST(GuidePath, PassesAHalfMetreSlot) {
  for (double width : {0.5, 0.65, 0.8}) {
    const test::TestWorld world = test::SlotWorld(width);
    const ObstacleMap map = world.Map();
    const GuideResult r = PlanGuidePath(map, world.start, world.goal);
    ASSERT_EQ(r.status, Status::kSuccess) << "width " << width << ": " << r.message;
    // The wall spans the whole section: the path must cross it inside the slot.
    int crossings = 0;
    for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
      const Eigen::Vector3d& a = r.path[i];
      const Eigen::Vector3d& b = r.path[i + 1];
      if ((a.x() - 3.0) * (b.x() - 3.0) > 0.0 || a.x() == b.x()) continue;
      const Eigen::Vector3d at_wall = a + (b - a) * ((3.0 - a.x()) / (b.x() - a.x()));
      EXPECT_LT(std::abs(at_wall.y() - 2.0), 0.5 * width);
      ++crossings;
    }
    EXPECT_EQ(crossings, 1);
  }
}

TEST(GuidePath, BlockedMapGivesNoPath) {
  test::TestWorld world = test::SlotWorld(0.65);
  test::AddBox(world.bounds,
               Eigen::AlignedBox3d(Eigen::Vector3d(2.9, 1.5, 0.0), Eigen::Vector3d(3.1, 2.5, 2.0)),
               &world.points);  // plug the slot
  const ObstacleMap map = world.Map();
  for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
    const GuideResult r = PlanGuidePath(map, world.start, world.goal, WithAlgorithm(algorithm));
    EXPECT_EQ(r.status, Status::kNoPath);
    EXPECT_FALSE(r.message.empty());
    EXPECT_TRUE(r.path.empty());
  }
}

TEST(GuidePath, ZeroBudgetTimesOut) {
  const test::TestWorld world = test::SlotWorld(0.65);
  const ObstacleMap map = world.Map();
  GuideOptions options;
  options.time_budget_ms = 0.0;
  for (auto algorithm : {GuideAlgorithm::kJumpPointSearch, GuideAlgorithm::kAStar}) {
    options.algorithm = algorithm;
    EXPECT_EQ(PlanGuidePath(map, world.start, world.goal, options).status, Status::kTimeout);
  }
}

TEST(GuidePath, RejectsBadEndpointsAndOptions) {
  const test::TestWorld world = test::SlotWorld(0.65);
  const ObstacleMap map = world.Map();
  const Eigen::Vector3d in_wall(3.0, 0.5, 1.0);
  const Eigen::Vector3d near_wall(2.85, 0.5, 1.0);  // free, but inside the inflation
  const Eigen::Vector3d outside(-1.0, 1.0, 1.0);
  EXPECT_EQ(PlanGuidePath(map, in_wall, world.goal).status, Status::kStartInCollision);
  EXPECT_EQ(PlanGuidePath(map, near_wall, world.goal).status, Status::kStartInCollision);
  EXPECT_EQ(PlanGuidePath(map, world.start, in_wall).status, Status::kGoalInCollision);
  EXPECT_EQ(PlanGuidePath(map, outside, world.goal).status, Status::kInvalidInput);
  EXPECT_EQ(PlanGuidePath(map, world.start, outside).status, Status::kInvalidInput);
  GuideOptions bad;
  bad.centre_clearance_m = -0.1;
  EXPECT_NE(bad.Validate().find("centre_clearance_m"), std::string::npos);
  EXPECT_EQ(PlanGuidePath(map, world.start, world.goal, bad).status, Status::kInvalidInput);
  bad = GuideOptions{};
  bad.time_budget_ms = -1.0;
  EXPECT_NE(bad.Validate().find("time_budget_ms"), std::string::npos);
  bad = GuideOptions{};
  bad.heuristic = static_cast<GuideHeuristic>(7);
  EXPECT_NE(bad.Validate().find("heuristic"), std::string::npos);
  bad = GuideOptions{};
  bad.algorithm = static_cast<GuideAlgorithm>(7);
  EXPECT_NE(bad.Validate().find("algorithm"), std::string::npos);
}

TEST(GuidePath, StartEqualsGoal) {
  const test::TestWorld world = test::SlotWorld(0.65);
  const ObstacleMap map = world.Map();
  const GuideResult r = PlanGuidePath(map, world.start, world.start);
  ASSERT_EQ(r.status, Status::kSuccess);
  EXPECT_EQ(r.path.front(), world.start);
  EXPECT_EQ(r.path.back(), world.start);
  EXPECT_DOUBLE_EQ(r.cost_m, 0.0);
}

}  // namespace
}  // namespace needle
