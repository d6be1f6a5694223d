// Properties of the built-in scenarios: determinism, free start and goal, the cloud is exactly
// the voxelised ground truth, scene-specific geometry (gap slot, window hole, office doors).
#include "needle/scenario/generators.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <queue>
#include <random>
#include <stdexcept>

#include "needle/map/obstacle_map.hpp"

namespace needle {
namespace {

constexpr double kHalfSqrt3 = 0.8660254037844386;

bool SameGroundTruth(const GroundTruth& a, const GroundTruth& b) {
  if (a.boxes.size() != b.boxes.size() || a.cylinders.size() != b.cylinders.size()) return false;
  for (std::size_t i = 0; i < a.boxes.size(); ++i) {
    if (a.boxes[i].center != b.boxes[i].center || a.boxes[i].rotation != b.boxes[i].rotation ||
        a.boxes[i].half_extents != b.boxes[i].half_extents)
      return false;
  }
  for (std::size_t i = 0; i < a.cylinders.size(); ++i) {
    const auto &x = a.cylinders[i], &y = b.cylinders[i];
    if (x.center_xy != y.center_xy || x.radius != y.radius || x.base_z != y.base_z || x.height != y.height)
      return false;
  }
  return true;
}

// A few generated scenes shared by the tests (generation is the slow part).
const std::vector<Scenario>& Scenes() {
  static const std::vector<Scenario> scenes = [] {
    std::vector<Scenario> s;
    for (const std::string& name : ScenarioNames()) s.push_back(GenerateScenario(name));
    ScenarioParameters p;
    p.gap_width_m = 0.5;
    s.push_back(GenerateScenario("gap", p));
    p.window_angle_deg = 35.0;
    p.resolution_m = 0.07;
    s.push_back(GenerateScenario("window", p));
    p.seed = 99;
    p.forest_obstacles = 60;
    p.resolution_m = 0.15;
    s.push_back(GenerateScenario("forest", p));
    return s;
  }();
  return scenes;
}

TEST(Generators, NamesAreTheFiveScenes) {
  EXPECT_EQ(ScenarioNames(), (std::vector<std::string>{"forest", "office", "gap", "window", "aggressive"}));
}

TEST(Generators, SameSeedGivesBitwiseEqualScenario) {
  for (const std::string& name : ScenarioNames()) {
    ScenarioParameters p;
    p.seed = 1234;
    const Scenario a = GenerateScenario(name, p), b = GenerateScenario(name, p);
    EXPECT_EQ(a.name, name);
    EXPECT_FALSE(a.cloud.empty()) << name;
    EXPECT_EQ(a.cloud, b.cloud) << name;
    EXPECT_TRUE(SameGroundTruth(a.ground_truth, b.ground_truth)) << name;
    EXPECT_EQ(a.start, b.start);
    EXPECT_EQ(a.goal, b.goal);
  }
}

TEST(Generators, DifferentSeedsGiveDifferentForests) {
  ScenarioParameters p;
  std::vector<std::vector<Eigen::Vector3d>> clouds;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    p.seed = seed;
    clouds.push_back(GenerateScenario("forest", p).cloud);
  }
  EXPECT_NE(clouds[0], clouds[1]);
  EXPECT_NE(clouds[1], clouds[2]);
  EXPECT_NE(clouds[0], clouds[2]);
  p.seed = 5;
  EXPECT_NE(GenerateScenario("aggressive", p).cloud, Scenes()[4].cloud);
}

TEST(Generators, ForestHasRequestedObstacleMix) {
  const Scenario& s = Scenes()[0];
  // Pillars are the cylinders; every ring adds 8-12 boxes.
  const int pillars = static_cast<int>(s.ground_truth.cylinders.size());
  const int boxes = static_cast<int>(s.ground_truth.boxes.size());
  EXPECT_GT(pillars, 90);
  EXPECT_GT(boxes, 8 * 10);
  // 150 obstacles: pillars plus rings of 8-12 boxes each.
  EXPECT_LE(pillars + boxes / 12, 150);
  EXPECT_GE(pillars + (boxes + 7) / 8, 150);
  for (const auto& c : s.ground_truth.cylinders) {
    EXPECT_GE(c.radius, 0.15);
    EXPECT_LE(c.radius, 0.4);
    EXPECT_EQ(c.base_z, 0.0);
    EXPECT_EQ(c.height, 3.0);
  }
  ScenarioParameters none;
  none.forest_obstacles = 0;
  EXPECT_TRUE(GenerateScenario("forest", none).cloud.empty());
}

TEST(Generators, StartAndGoalAreFree) {
  for (const Scenario& s : Scenes()) {
    EXPECT_TRUE(s.bounds.contains(s.start)) << s.name;
    EXPECT_TRUE(s.bounds.contains(s.goal)) << s.name;
    const double clear = s.name == "forest" ? 1.2 : 0.5;
    EXPECT_GE(DistanceToGroundTruth(s.ground_truth, s.start), clear) << s.name;
    EXPECT_GE(DistanceToGroundTruth(s.ground_truth, s.goal), clear) << s.name;
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    EXPECT_FALSE(map.AnyPointWithin(s.start, 0.5)) << s.name;
    EXPECT_FALSE(map.AnyPointWithin(s.goal, 0.5)) << s.name;
  }
}

TEST(Generators, CloudPointsAreDistinctVoxelCentresTouchingPrimitives) {
  std::mt19937_64 rng(17);
  for (const Scenario& s : Scenes()) {
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    // One point per voxel: the grid holds as many voxels as the cloud has points.
    EXPECT_EQ(map.occupancy().num_occupied(), s.cloud.size()) << s.name;
    std::uniform_int_distribution<std::size_t> pick(0, s.cloud.size() - 1);
    for (int t = 0; t < 3000; ++t) {
      const Eigen::Vector3d& p = s.cloud[pick(rng)];
      // A voxel centre, or for the last layer of bounds that are not a whole number of voxels
      // the centre clamped into the bounds.
      const Eigen::Vector3d centre = map.occupancy().ToCenter(map.occupancy().ToIndex(p));
      EXPECT_EQ(centre.cwiseMax(s.bounds.min()).cwiseMin(s.bounds.max()), p) << s.name;
      if (s.bounds.contains(centre)) {
        const Eigen::Vector3d cell = (p - s.bounds.min()) / s.resolution_m - Eigen::Vector3d::Constant(0.5);
        ASSERT_LT((cell - cell.array().round().matrix()).cwiseAbs().maxCoeff(), 1e-9) << s.name;
      }
      ASSERT_LE(DistanceToGroundTruth(s.ground_truth, p), kHalfSqrt3 * s.resolution_m + 1e-9) << s.name;
    }
  }
}

// Uniform point inside a primitive.
Eigen::Vector3d Inside(const GroundTruthBox& b, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d local(u(rng) * b.half_extents.x(), u(rng) * b.half_extents.y(), u(rng) * b.half_extents.z());
  return b.center + b.rotation * local;
}
Eigen::Vector3d Inside(const GroundTruthCylinder& c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = c.radius * std::sqrt(u(rng)), a = 2.0 * M_PI * u(rng);
  return Eigen::Vector3d(c.center_xy.x() + r * std::cos(a), c.center_xy.y() + r * std::sin(a), c.base_z + c.height * u(rng));
}

TEST(Generators, EveryPrimitiveInteriorIsInTheCloud) {
  std::mt19937_64 rng(23);
  for (const Scenario& s : Scenes()) {
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const VoxelGrid& g = map.occupancy();
    int checked = 0;
    const auto check = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3i idx = g.ToIndex(p);
      if (!g.InBounds(idx)) return;
      ++checked;
      ASSERT_TRUE(g.Occupied(idx)) << s.name << " point " << p.transpose();
    };
    for (const auto& b : s.ground_truth.boxes)
      for (int t = 0; t < 20; ++t) check(Inside(b, rng));
    for (const auto& c : s.ground_truth.cylinders)
      for (int t = 0; t < 20; ++t) check(Inside(c, rng));
    EXPECT_GT(checked, 0) << s.name;
  }
}

TEST(Geometry, VoxelIntersectionAgreesWithSampling) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.1, 0.9);
  int hits = 0, misses = 0;
  for (int t = 0; t < 300; ++t) {
    GroundTruthBox b;
    b.center = Eigen::Vector3d::Constant(0.0) + 0.4 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    b.rotation = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    b.half_extents = Eigen::Vector3d(pos(rng), pos(rng), 0.05 + 0.1 * pos(rng)) * 0.5;
    GroundTruthCylinder c;
    c.center_xy = 0.4 * Eigen::Vector2d(u(rng), u(rng));
    c.radius = 0.3 * pos(rng);
    c.base_z = 0.3 * u(rng);
    c.height = pos(rng);
    const Eigen::Vector3d vc = 0.5 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::AlignedBox3d voxel(vc - Eigen::Vector3d::Constant(0.05), vc + Eigen::Vector3d::Constant(0.05));
    // Necessary: an intersecting voxel's centre is within its circumradius of the solid.
    // Sufficient: a sample point of the voxel inside the solid.
    bool box_sample = false, cyl_sample = false;
    for (int i = 0; i <= 8; ++i)
      for (int j = 0; j <= 8; ++j)
        for (int k = 0; k <= 8; ++k) {
          const Eigen::Vector3d q = voxel.min() + Eigen::Vector3d(i, j, k) * (0.1 / 8.0);
          box_sample |= DistanceToBox(b, q) == 0.0 && i % 8 && j % 8 && k % 8;
          cyl_sample |= DistanceToCylinder(c, q) == 0.0 && i % 8 && j % 8 && k % 8;
        }
    const bool box_hit = IntersectsVoxel(b, voxel), cyl_hit = IntersectsVoxel(c, voxel);
    if (box_sample) { EXPECT_TRUE(box_hit); }
    if (cyl_sample) { EXPECT_TRUE(cyl_hit); }
    if (box_hit) { EXPECT_LE(DistanceToBox(b, vc), kHalfSqrt3 * 0.1 + 1e-12); }
    if (cyl_hit) { EXPECT_LE(DistanceToCylinder(c, vc), kHalfSqrt3 * 0.1 + 1e-12); }
    // The circumradius bound is tight only at corners; a centre far inside must hit.
    hits += box_hit + cyl_hit;
    misses += !box_hit + !cyl_hit;
  }
  EXPECT_GT(hits, 30);
  EXPECT_GT(misses, 30);
  // A face lying on a voxel face does not occupy the neighbour.
  GroundTruthBox wall;
  wall.center = Eigen::Vector3d(0.5, 0.05, 0.5);
  wall.half_extents = Eigen::Vector3d(0.5, 0.05, 0.5);
  EXPECT_TRUE(IntersectsVoxel(wall, Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, 0.1, 0.1))));
  EXPECT_FALSE(IntersectsVoxel(wall, Eigen::AlignedBox3d(Eigen::Vector3d(0, 0.1, 0), Eigen::Vector3d(0.1, 0.2, 0.1))));
}

TEST(Geometry, DistancesAreExact) {
  GroundTruthBox b;
  b.center = Eigen::Vector3d(1, 2, 3);
  b.half_extents = Eigen::Vector3d(1, 0.5, 0.25);
  b.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // x -> y
  EXPECT_NEAR(DistanceToBox(b, Eigen::Vector3d(1, 4, 3)), 1.0, 1e-12);
  EXPECT_NEAR(DistanceToBox(b, Eigen::Vector3d(2.5, 2, 3)), 1.0, 1e-12);
  EXPECT_NEAR(DistanceToBox(b, Eigen::Vector3d(1.5 + 3, 3 + 4, 3)), 5.0, 1e-12);
  EXPECT_EQ(DistanceToBox(b, b.center), 0.0);
  GroundTruthCylinder c;
  c.center_xy = Eigen::Vector2d(0, 0);
  c.radius = 1;
  c.base_z = 1;
  c.height = 2;
  EXPECT_NEAR(DistanceToCylinder(c, Eigen::Vector3d(4, 0, 7)), 5.0, 1e-12);
  EXPECT_NEAR(DistanceToCylinder(c, Eigen::Vector3d(0, 0, 0.5)), 0.5, 1e-12);
  EXPECT_EQ(DistanceToCylinder(c, Eigen::Vector3d(0.5, 0.5, 2)), 0.0);
  EXPECT_TRUE(std::isinf(DistanceToGroundTruth(GroundTruth{}, Eigen::Vector3d::Zero())));
}

TEST(Generators, GapWallIsGapFreeExceptTheSlot) {
  for (const double width : {0.5, 0.65, 0.8, 1.37}) {
    ScenarioParameters p;
    p.gap_width_m = width;
    const Scenario s = GenerateScenario("gap", p);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const VoxelGrid& g = map.occupancy();
    // Every (x, z) column through the wall is blocked unless its voxel lies wholly in the slot.
    for (int k = 0; k < g.dims().z(); ++k) {
      for (int i = 0; i < g.dims().x(); ++i) {
        bool blocked = false;
        for (int j = 0; j < g.dims().y(); ++j) blocked |= g.Occupied(Eigen::Vector3i(i, j, k));
        const double x0 = g.origin().x() + i * g.resolution(), x1 = x0 + g.resolution();
        const bool in_slot = x0 >= -0.5 * width - 1e-9 && x1 <= 0.5 * width + 1e-9;
        ASSERT_EQ(blocked, !in_slot) << "width " << width << " column " << i << "," << k;
      }
    }
    EXPECT_EQ(DistanceToGroundTruth(s.ground_truth, Eigen::Vector3d(0.5 * width + 0.01, 4, 0.1)), 0.0);
    EXPECT_NEAR(DistanceToGroundTruth(s.ground_truth, Eigen::Vector3d(0, 4, 1.5)), 0.5 * width, 1e-12);
  }
}

TEST(Generators, WindowWallIsExactlyTheWallMinusTheRotatedWindow) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> ux(-3, 3), uy(3.9, 4.1), uz(0, 3), uu(-0.8, 0.8), uv(-0.4, 0.4);
  for (const double angle : {0.0, 35.0, 45.0, 55.0, -70.0, 90.0}) {
    ScenarioParameters p;
    p.window_angle_deg = angle;
    const Scenario s = GenerateScenario("window", p);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d c(0, 4, 1.5);
    int in_hole = 0;
    for (int t = 0; t < 4000; ++t) {
      // Half the samples near the window, where the boundary is.
      const Eigen::Vector3d q = t % 2 ? Eigen::Vector3d(ux(rng), uy(rng), uz(rng))
                                      : Eigen::Vector3d(c + r * Eigen::Vector3d(uu(rng), 0, uv(rng)) +
                                                        Eigen::Vector3d(0, uy(rng) - 4.0, 0));
      if (!s.bounds.contains(q)) continue;
      const Eigen::Vector3d l = r.transpose() * (q - c);
      const bool hole = std::abs(l.x()) < 0.6 && std::abs(l.z()) < 0.25;
      const double margin = std::min(std::abs(std::abs(l.x()) - 0.6), std::abs(std::abs(l.z()) - 0.25));
      if (margin < 1e-9) continue;
      in_hole += hole;
      ASSERT_EQ(DistanceToGroundTruth(s.ground_truth, q) > 0.0, hole) << angle << " at " << q.transpose();
    }
    EXPECT_GT(in_hole, 500);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    EXPECT_FALSE(map.AnyPointWithin(c, 0.15)) << angle;  // the window centre is open
    EXPECT_TRUE(map.AnyPointWithin(c + r * Eigen::Vector3d(0, 0, 0.4), 0.1)) << angle;
  }
}

// Free intervals (doorways) along a straight line, measured on the ground truth.
std::vector<double> OpeningsAlong(const GroundTruth& gt, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  constexpr double kStep = 0.005;
  const int n = static_cast<int>((b - a).norm() / kStep);
  std::vector<double> widths;
  int run = 0;
  for (int i = 0; i <= n; ++i) {
    const bool free = DistanceToGroundTruth(gt, a + (b - a) * (static_cast<double>(i) / n)) > 0.0;
    if (free) ++run;
    if ((!free || i == n) && run > 0) {
      widths.push_back(run * kStep);
      run = 0;
    }
  }
  return widths;
}

TEST(Generators, OfficeHasNarrowAndOrdinaryDoorways) {
  for (std::uint64_t seed : {1u, 2u}) {
    ScenarioParameters p;
    p.seed = seed;
    const Scenario s = seed == 1 ? Scenes()[1] : GenerateScenario("office", p);
    std::vector<double> widths;
    const double z = 1.0;
    for (const double y : {14.0, 31.0}) {
      const auto w = OpeningsAlong(s.ground_truth, {0.3, y, z}, {59.7, y, z});
      widths.insert(widths.end(), w.begin(), w.end());
    }
    for (int k = 1; k < 8; ++k) {
      for (const auto& [y0, y1] : {std::pair{0.3, 13.9}, std::pair{31.1, 44.7}}) {
        const auto w = OpeningsAlong(s.ground_truth, {7.5 * k, y0 + 0.0, z}, {7.5 * k, y1, z});
        widths.insert(widths.end(), w.begin(), w.end());
      }
    }
    ASSERT_GE(widths.size(), 16u + 14u);
    double narrowest = 1e9, widest = 0;
    int narrow = 0;
    for (double w : widths) {
      narrowest = std::min(narrowest, w);
      widest = std::max(widest, w);
      narrow += w < 0.70;
    }
    EXPECT_GE(narrowest, 0.45 - 0.01) << seed;
    EXPECT_GT(narrow, 0) << seed;
    EXPECT_GE(widest, 0.9) << seed;
    EXPECT_LE(widest, 1.2 + 0.01) << seed;
    // Doorways are 2.1 m tall: a lintel above every opening.
    EXPECT_TRUE(OpeningsAlong(s.ground_truth, {0.3, 14.0, 2.5}, {59.7, 14.0, 2.5}).empty());
  }
}

// 6-connected search over free voxels of `g` from a to b.
bool Connected(const VoxelGrid& g, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3i s = g.ToIndex(a), t = g.ToIndex(b);
  if (g.Occupied(s) || g.Occupied(t)) return false;
  const Eigen::Vector3i n = g.dims();
  const auto lin = [&](const Eigen::Vector3i& v) { return v.x() + n.x() * (v.y() + std::size_t(n.y()) * v.z()); };
  std::vector<bool> seen(std::size_t(n.x()) * n.y() * n.z(), false);
  std::queue<Eigen::Vector3i> open;
  open.push(s);
  seen[lin(s)] = true;
  while (!open.empty()) {
    const Eigen::Vector3i v = open.front();
    open.pop();
    if (v == t) return true;
    for (int a = 0; a < 3; ++a)
      for (int d : {-1, 1}) {
        Eigen::Vector3i w = v;
        w(a) += d;
        if (g.Occupied(w) || seen[lin(w)]) continue;
        seen[lin(w)] = true;
        open.push(w);
      }
  }
  return false;
}

TEST(Generators, RoutesExistForTheVehicleCentre) {
  // The 0.70 m span's half-width as clearance: the route needs ordinary (>= 0.9 m) doorways.
  for (const Scenario& s : Scenes()) {
    if (s.name == "gap" || s.name == "window") continue;  // those need attitude, not a route
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    EXPECT_TRUE(Connected(map.occupancy().Inflated(0.35), s.start, s.goal)) << s.name;
  }
  // The gap is open for a point but shut at the vehicle's half-span when narrower than it.
  const ObstacleMap gap(Scenes()[5].cloud, Scenes()[5].bounds, 0.1);  // 0.5 m gap
  EXPECT_TRUE(Connected(gap.occupancy(), Scenes()[5].start, Scenes()[5].goal));
  EXPECT_FALSE(Connected(gap.occupancy().Inflated(0.35), Scenes()[5].start, Scenes()[5].goal));
}

TEST(Generators, AggressiveCorridorIsClear) {
  const Scenario& s = Scenes()[4];
  EXPECT_EQ(s.start, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(s.goal, Eigen::Vector3d(0, 66, 1));
  EXPECT_GE(s.ground_truth.boxes.size() + s.ground_truth.cylinders.size(), 20u);
  const std::vector<Eigen::Vector3d> line = {s.start, {-3, 17, 1}, {5, 30, 2}, {-5, 42, 1}, {1.5, 55, 1}, s.goal};
  double nearest = 1e9;
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    for (int k = 0; k <= 2000; ++k)
      nearest = std::min(nearest, DistanceToGroundTruth(s.ground_truth, line[i] + (line[i + 1] - line[i]) * (k / 2000.0)));
  EXPECT_GE(nearest, 1.5);
  EXPECT_LT(nearest, 3.0);  // obstacles do come close: the corridor is not the whole scene
}

TEST(Generators, BadInputThrowsWithAMessage) {
  try {
    GenerateScenario("jungle");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("jungle"), std::string::npos);
  }
  const auto expect_field = [](ScenarioParameters p, const std::string& field) {
    EXPECT_NE(p.Validate().find(field), std::string::npos) << field;
    try {
      GenerateScenario("gap", p);
      ADD_FAILURE() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos);
    }
  };
  ScenarioParameters p;
  EXPECT_EQ(p.Validate(), "");
  p.resolution_m = 0.0;
  expect_field(p, "resolution_m");
  p.resolution_m = std::nan("");
  expect_field(p, "resolution_m");
  p = {};
  p.forest_obstacles = -1;
  expect_field(p, "forest_obstacles");
  p = {};
  p.gap_width_m = 0.1;
  expect_field(p, "gap_width_m");
  p = {};
  p.window_angle_deg = std::numeric_limits<double>::infinity();
  expect_field(p, "window_angle_deg");
  EXPECT_THROW(SampleGroundTruth({}, Eigen::AlignedBox3d(), 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace needle
