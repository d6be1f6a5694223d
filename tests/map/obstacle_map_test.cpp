// KD-tree queries against brute force, grid inflation against brute force, input checks.
#include "needle/map/obstacle_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace needle {
namespace {

std::vector<Eigen::Vector3d> RandomCloud(std::mt19937_64& rng, int n, const Eigen::AlignedBox3d& box) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p(a) = box.min()(a) + u(rng) * box.sizes()(a);
    pts.push_back(p);
  }
  return pts;
}

bool LexLess(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}

TEST(ObstacleMap, QueriesMatchBruteForceOnRandomClouds) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-2, -1, 0), Eigen::Vector3d(3, 4, 2));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(0.0, 1.5);
  // Queries reach beyond the bounds: the tree must answer there too.
  const Eigen::AlignedBox3d query_box(Eigen::Vector3d(-3, -2, -1), Eigen::Vector3d(4, 5, 3));
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial * 37;
    std::vector<Eigen::Vector3d> pts = RandomCloud(rng, n, bounds);
    const std::vector<Eigen::Vector3d> copy = pts;
    const ObstacleMap map(std::move(pts), bounds, 0.1);
    ASSERT_EQ(map.points().size(), copy.size());
    std::vector<Eigen::Vector3d> got;
    for (int q = 0; q < 50; ++q) {
      const Eigen::Vector3d x = RandomCloud(rng, 1, query_box)[0];
      const double r = radius(rng);
      double best = std::numeric_limits<double>::infinity();
      std::vector<Eigen::Vector3d> within, in_box;
      const Eigen::AlignedBox3d box(x - Eigen::Vector3d(r, 0.5 * r, 0.3), x + Eigen::Vector3d(0.2, r, r));
      for (const auto& p : copy) {
        best = std::min(best, (p - x).norm());
        if ((p - x).squaredNorm() <= r * r) within.push_back(p);
        if (box.contains(p)) in_box.push_back(p);
      }
      EXPECT_DOUBLE_EQ(map.DistanceToNearestPoint(x), best);
      EXPECT_DOUBLE_EQ(map.VoxelClearance(x), best - std::sqrt(3.0) / 2.0 * 0.1);
      EXPECT_EQ(map.AnyPointWithin(x, r), !within.empty());
      map.PointsWithin(x, r, &got);
      std::sort(got.begin(), got.end(), LexLess);
      std::sort(within.begin(), within.end(), LexLess);
      EXPECT_EQ(got, within);
      map.PointsInBox(box, &got);
      std::sort(got.begin(), got.end(), LexLess);
      std::sort(in_box.begin(), in_box.end(), LexLess);
      EXPECT_EQ(got, in_box);
    }
  }
}

TEST(ObstacleMap, RadiusIsInclusiveAndExactPointsAreFound) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(2.0));
  const ObstacleMap map({Eigen::Vector3d(1.0, 1.0, 1.0)}, bounds, 0.1);
  EXPECT_TRUE(map.AnyPointWithin(Eigen::Vector3d(1.5, 1.0, 1.0), 0.5));
  EXPECT_FALSE(map.AnyPointWithin(Eigen::Vector3d(1.5, 1.0, 1.0), 0.49));
  std::vector<Eigen::Vector3d> out{Eigen::Vector3d::Zero()};  // cleared first
  map.PointsWithin(Eigen::Vector3d(1.5, 1.0, 1.0), 0.5, &out);
  ASSERT_EQ(out.size(), 1u);
  map.PointsInBox(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Constant(1.5)), &out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(map.DistanceToNearestPoint(Eigen::Vector3d(1.0, 1.0, 1.0)), 0.0);
}

TEST(ObstacleMap, MoveKeepsTreeValid) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(4.0));
  std::mt19937_64 rng(3);
  std::vector<Eigen::Vector3d> pts = RandomCloud(rng, 500, bounds);
  const std::vector<Eigen::Vector3d> copy = pts;
  ObstacleMap a(std::move(pts), bounds, 0.1);
  ObstacleMap b(std::move(a));
  ObstacleMap c({}, bounds, 0.2);
  c = std::move(b);
  const Eigen::Vector3d q(1.3, 2.1, 0.7);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : copy) best = std::min(best, (p - q).norm());
  EXPECT_DOUBLE_EQ(c.DistanceToNearestPoint(q), best);
  EXPECT_EQ(c.points(), copy);
  EXPECT_DOUBLE_EQ(c.resolution(), 0.1);
}

TEST(ObstacleMap, EmptyCloudIsFreeSpace) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0));
  const ObstacleMap map({}, bounds, 0.1);
  EXPECT_TRUE(std::isinf(map.DistanceToNearestPoint(Eigen::Vector3d(0.5, 0.5, 0.5))));
  EXPECT_FALSE(map.AnyPointWithin(Eigen::Vector3d(0.5, 0.5, 0.5), 10.0));
  std::vector<Eigen::Vector3d> out;
  map.PointsWithin(Eigen::Vector3d(0.5, 0.5, 0.5), 10.0, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(map.occupancy().num_occupied(), 0u);
}

TEST(ObstacleMap, GridHoldsPointsInsideBoundsOnly) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.0, 2.0, 0.5));
  const Eigen::Vector3d inside(0.45, 1.25, 0.35), outside(1.5, 1.0, 0.2);
  const ObstacleMap map({inside, outside}, bounds, 0.1);
  EXPECT_EQ(map.occupancy().dims(), Eigen::Vector3i(10, 20, 5));
  EXPECT_EQ(map.occupancy().num_occupied(), 1u);
  EXPECT_TRUE(map.occupancy().Occupied(map.occupancy().ToIndex(inside)));
  EXPECT_EQ(map.occupancy().ToIndex(inside), Eigen::Vector3i(4, 12, 3));
  EXPECT_DOUBLE_EQ(map.DistanceToNearestPoint(outside), 0.0);  // kept for distances
}

// PointsInBox walks the grid voxels of the box and tests the points outside the grid
// separately: lattice points (voxel centres), points on the voxel faces and on the bounds'
// max faces (whose voxel index is past the grid), and points outside the bounds must all be
// found exactly as brute force finds them, in the order the header states.
TEST(ObstacleMap, PointsInBoxMatchesBruteForceOnAndOffTheGrid) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(2, 1.5, 1));
  const double res = 0.1;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> ix(-3, 32), iy(-3, 17), iz(-3, 12);
  std::uniform_int_distribution<int> kind(0, 3);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d p = bounds.min() + res * Eigen::Vector3d(ix(rng), iy(rng), iz(rng));
    if (kind(rng) != 0) p.array() += 0.5 * res;  // a voxel centre, else a voxel corner
    pts.push_back(p);
  }
  pts.push_back(bounds.max());
  pts.push_back(Eigen::Vector3d(2.0, 0.75, 0.55));  // on the x max face
  const std::vector<Eigen::Vector3d> copy = pts;
  const ObstacleMap map(std::move(pts), bounds, res);
  const Eigen::AlignedBox3d query_box(Eigen::Vector3d(-1.5, -0.5, -0.5), Eigen::Vector3d(2.5, 2, 1.5));
  std::vector<Eigen::Vector3d> got;
  std::size_t found = 0;
  for (int q = 0; q < 300; ++q) {
    Eigen::Vector3d lo = RandomCloud(rng, 1, query_box)[0], hi = RandomCloud(rng, 1, query_box)[0];
    if (q % 3 == 0) {  // corners on the lattice: points exactly on the box faces
      lo = bounds.min() + res * ((lo - bounds.min()) / res).array().round().matrix();
      hi = bounds.min() + res * ((hi - bounds.min()) / res).array().round().matrix();
    }
    const Eigen::AlignedBox3d box(lo.cwiseMin(hi), lo.cwiseMax(hi));
    std::vector<Eigen::Vector3d> in_box;
    for (const auto& p : copy) {
      if (box.contains(p)) in_box.push_back(p);
    }
    map.PointsInBox(box, &got);
    // Grid points come in voxel order: their voxel indices never decrease.
    const VoxelGrid& grid = map.occupancy();
    auto key = [&](const Eigen::Vector3d& p) -> long {
      const Eigen::Vector3i v = grid.ToIndex(p);
      if (!bounds.contains(p) || !grid.InBounds(v)) return -1;
      return v.x() + grid.dims().x() * (v.y() + static_cast<long>(grid.dims().y()) * v.z());
    };
    long last = -1;
    bool off_grid_seen = false, ordered = true;
    for (const auto& p : got) {
      const long k = key(p);
      if (k < 0) {
        off_grid_seen = true;
        continue;
      }
      ordered = ordered && !off_grid_seen && k >= last;
      last = k;
    }
    EXPECT_TRUE(ordered);
    std::sort(got.begin(), got.end(), LexLess);
    std::sort(in_box.begin(), in_box.end(), LexLess);
    EXPECT_EQ(got, in_box);
    found += in_box.size();
  }
  EXPECT_GT(found, 1000u);  // the boxes are not all empty
}

// SurfacePointsInBox = PointsInBox without the points at a voxel centre whose six face
// neighbours (inside the grid) all hold a centred point, on solid blocks (which have
// interior voxels), a few off-lattice points and points outside the grid.
TEST(ObstacleMap, SurfacePointsInBoxDropsExactlyTheInteriorVoxels) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 1.5, 1));
  const double res = 0.1;
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> corner_x(-2, 18), corner_y(-2, 13), corner_z(-2, 8), size(1, 6);
  std::vector<Eigen::Vector3d> pts;
  for (int block = 0; block < 12; ++block) {
    // One draw per statement: the order of a call's arguments is unspecified (GCC draws z
    // first, clang x), and the blocks must be the same whichever compiler built the test.
    Eigen::Vector3i c, n;
    c.z() = corner_z(rng);
    c.y() = corner_y(rng);
    c.x() = corner_x(rng);
    n.z() = size(rng);
    n.y() = size(rng);
    n.x() = size(rng);
    for (int i = 0; i < n.x(); ++i) {
      for (int j = 0; j < n.y(); ++j) {
        for (int k = 0; k < n.z(); ++k) {
          pts.push_back(res * (Eigen::Vector3d(c.x() + i, c.y() + j, c.z() + k).array() + 0.5).matrix());
        }
      }
    }
  }
  const std::size_t lattice_count = pts.size();
  for (const Eigen::Vector3d& off : RandomCloud(rng, 40, bounds)) pts.push_back(off);
  pts.push_back(Eigen::Vector3d(2.5, 0.5, 0.5));  // outside the bounds
  const std::vector<Eigen::Vector3d> copy = pts;
  const ObstacleMap map(std::move(pts), bounds, res);
  const VoxelGrid& grid = map.occupancy();
  auto centred = [&](const Eigen::Vector3i& v) {
    if (!grid.InBounds(v)) return false;
    const Eigen::Vector3d c = grid.ToCenter(v);
    for (const auto& p : copy) {
      if ((p - c).cwiseAbs().maxCoeff() <= 1e-9) return true;
    }
    return false;
  };
  std::size_t interior = 0;
  std::vector<Eigen::Vector3d> expected;
  for (std::size_t i = 0; i < copy.size(); ++i) {
    const Eigen::Vector3d& p = copy[i];
    const Eigen::Vector3i v = grid.ToIndex(p);
    bool is_interior = bounds.contains(p) && grid.InBounds(v) && centred(v) &&
                       (p - grid.ToCenter(v)).cwiseAbs().maxCoeff() <= 1e-9;
    for (int axis = 0; axis < 3 && is_interior; ++axis) {
      for (int sign : {-1, 1}) {
        Eigen::Vector3i u = v;
        u(axis) += sign;
        is_interior = is_interior && centred(u);
      }
    }
    if (is_interior) {
      EXPECT_LT(i, lattice_count);
      ++interior;
    } else {
      expected.push_back(p);
    }
  }
  EXPECT_GT(interior, 20u);  // the blocks do have interiors
  std::vector<Eigen::Vector3d> got;
  map.SurfacePointsInBox(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3)), &got);
  std::sort(got.begin(), got.end(), LexLess);
  std::sort(expected.begin(), expected.end(), LexLess);
  EXPECT_EQ(got, expected);
  // A smaller box: the same set restricted to the box.
  const Eigen::AlignedBox3d box(Eigen::Vector3d(0.35, 0.2, 0.15), Eigen::Vector3d(1.3, 1.05, 0.6));
  std::vector<Eigen::Vector3d> in_box;
  for (const auto& p : expected) {
    if (box.contains(p)) in_box.push_back(p);
  }
  map.SurfacePointsInBox(box, &got);
  std::sort(got.begin(), got.end(), LexLess);
  std::sort(in_box.begin(), in_box.end(), LexLess);
  EXPECT_EQ(got, in_box);
}

TEST(ObstacleMap, BadInputThrows) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ObstacleMap({Eigen::Vector3d(nan, 0, 0)}, bounds, 0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleMap({Eigen::Vector3d(0, inf, 0)}, bounds, 0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleMap({}, bounds, 0.0), std::invalid_argument);
  EXPECT_THROW(ObstacleMap({}, bounds, -0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleMap({}, bounds, nan), std::invalid_argument);
  EXPECT_THROW(ObstacleMap({}, Eigen::AlignedBox3d(), 0.1), std::invalid_argument);  // empty
  EXPECT_THROW(ObstacleMap({}, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1)), 0.1),
               std::invalid_argument);
  EXPECT_THROW(ObstacleMap({}, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(inf, 1, 1)), 0.1),
               std::invalid_argument);
  EXPECT_THROW(VoxelGrid(bounds, 1e-4), std::invalid_argument);  // 10^12 voxels
  const ObstacleMap map({}, bounds, 0.1);
  EXPECT_THROW(map.AnyPointWithin(Eigen::Vector3d::Zero(), -1.0), std::invalid_argument);
  EXPECT_THROW(map.PointsWithin(Eigen::Vector3d::Zero(), 1.0, nullptr), std::invalid_argument);
  EXPECT_THROW(map.PointsInBox(bounds, nullptr), std::invalid_argument);
  EXPECT_THROW(map.SurfacePointsInBox(bounds, nullptr), std::invalid_argument);
  EXPECT_THROW(map.occupancy().Inflated(-0.1), std::invalid_argument);
  EXPECT_THROW(map.occupancy().Inflated(nan), std::invalid_argument);
}

TEST(VoxelGrid, IndexingAndOutOfBoundsIsOccupied) {
  VoxelGrid grid(Eigen::AlignedBox3d(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(3, 2, 3)), 0.1);
  EXPECT_EQ(grid.dims(), Eigen::Vector3i(40, 20, 30));
  EXPECT_EQ(grid.num_occupied(), 0u);
  for (const Eigen::Vector3i& idx : {Eigen::Vector3i(-1, 0, 0), Eigen::Vector3i(0, 20, 0),
                                    Eigen::Vector3i(0, 0, 30), Eigen::Vector3i(40, 5, 5)}) {
    EXPECT_FALSE(grid.InBounds(idx));
    EXPECT_TRUE(grid.Occupied(idx));
    grid.SetOccupied(idx, false);  // ignored
    EXPECT_TRUE(grid.Occupied(idx));
  }
  EXPECT_FALSE(grid.Occupied(Eigen::Vector3i(0, 0, 0)));
  EXPECT_TRUE(grid.Occupied(grid.ToIndex(Eigen::Vector3d(1e300, 0, 0))));
  EXPECT_TRUE(grid.Occupied(grid.ToIndex(Eigen::Vector3d(std::nan(""), 1, 1))));
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> ix(0, 39), iy(0, 19), iz(0, 29);
  for (int t = 0; t < 1000; ++t) {
    const Eigen::Vector3i idx(ix(rng), iy(rng), iz(rng));
    EXPECT_EQ(grid.ToIndex(grid.ToCenter(idx)), idx);
  }
  grid.SetOccupied(Eigen::Vector3i(3, 4, 5));
  EXPECT_TRUE(grid.Occupied(Eigen::Vector3i(3, 4, 5)));
  EXPECT_EQ(grid.num_occupied(), 1u);
  grid.SetOccupied(Eigen::Vector3i(3, 4, 5), false);
  EXPECT_EQ(grid.num_occupied(), 0u);
}

// Brute force: a voxel is occupied iff some occupied voxel (or, with walls, some
// out-of-bounds voxel) has its centre within r.
VoxelGrid BruteInflate(const VoxelGrid& g, double r, bool walls) {
  VoxelGrid out = g;
  const Eigen::Vector3i d = g.dims();
  const int pad = static_cast<int>(std::ceil(r / g.resolution())) + 1;
  for (int z = 0; z < d.z(); ++z)
    for (int y = 0; y < d.y(); ++y)
      for (int x = 0; x < d.x(); ++x) {
        const Eigen::Vector3i v(x, y, z);
        bool hit = false;
        for (int c = z - pad; c <= z + pad && !hit; ++c)
          for (int b = y - pad; b <= y + pad && !hit; ++b)
            for (int a = x - pad; a <= x + pad && !hit; ++a) {
              const Eigen::Vector3i u(a, b, c);
              if (!g.InBounds(u) && !walls) continue;
              if (!g.Occupied(u)) continue;
              hit = (g.ToCenter(u) - g.ToCenter(v)).norm() <= r + 1e-12;
            }
        if (hit) out.SetOccupied(v);
      }
  return out;
}

TEST(VoxelGrid, InflatedEqualsBruteForce) {
  std::mt19937_64 rng(11);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.3, 1.1, 0.9));
  std::bernoulli_distribution occ(0.03);
  int nonempty = 0;
  for (int trial = 0; trial < 6; ++trial) {
    VoxelGrid g(bounds, 0.1);
    const Eigen::Vector3i d = g.dims();
    // A solid block as well as scattered voxels, so interior (non-surface) voxels exist.
    for (int z = 2; z < 6; ++z)
      for (int y = 3; y < 7; ++y)
        for (int x = 4; x < 9; ++x) g.SetOccupied(Eigen::Vector3i(x, y, z));
    for (int z = 0; z < d.z(); ++z)
      for (int y = 0; y < d.y(); ++y)
        for (int x = 0; x < d.x(); ++x)
          if (occ(rng)) g.SetOccupied(Eigen::Vector3i(x, y, z));
    for (const double r : {0.0, 0.1, 0.15, 0.2, 0.27, 0.35}) {
      for (const bool walls : {false, true}) {
        const VoxelGrid fast = g.Inflated(r, walls);
        const VoxelGrid slow = BruteInflate(g, r, walls);
        int mismatches = 0;
        for (int z = 0; z < d.z(); ++z)
          for (int y = 0; y < d.y(); ++y)
            for (int x = 0; x < d.x(); ++x) {
              const Eigen::Vector3i v(x, y, z);
              mismatches += fast.Occupied(v) != slow.Occupied(v);
            }
        EXPECT_EQ(mismatches, 0) << "r=" << r << " walls=" << walls << " trial=" << trial;
        EXPECT_EQ(fast.num_occupied(), slow.num_occupied());
        if (fast.num_occupied() > g.num_occupied()) ++nonempty;
      }
    }
    // The default treats the map edge as a wall.
    EXPECT_EQ(g.Inflated(0.25).num_occupied(), g.Inflated(0.25, true).num_occupied());
  }
  EXPECT_GT(nonempty, 0);
}

TEST(VoxelGrid, InflatedEmptyGridWithoutWallsStaysEmpty) {
  const VoxelGrid g(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0)), 0.1);
  EXPECT_EQ(g.Inflated(0.3, false).num_occupied(), 0u);
  // With walls: a 10^3 grid keeps the 4^3 core free at r = 0.3 (3 voxels from each face).
  EXPECT_EQ(g.Inflated(0.3, true).num_occupied(), 1000u - 64u);
}

}  // namespace
}  // namespace needle
