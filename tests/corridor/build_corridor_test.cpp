#include "needle/corridor/build_corridor.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "guide/test_maps.hpp"
#include "needle/core/hpolytope_geometry.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

constexpr double kTol = 1e-9;

// Every property the header promises, checked independently of the construction.
void ExpectSafeCorridor(const ObstacleMap& map, const CorridorResult& r, const std::string& what) {
  ASSERT_EQ(r.status, Status::kSuccess) << what << ": " << r.message;
  ASSERT_FALSE(r.corridor.polytopes.empty()) << what;
  const double h = 0.5 * map.resolution();
  std::vector<Eigen::Vector3d> near;
  for (std::size_t i = 0; i < r.corridor.polytopes.size(); ++i) {
    const CorridorPolytope& cp = r.corridor.polytopes[i];
    const HPolytope& P = cp.polytope;
    EXPECT_TRUE(P.Contains(cp.seed_begin, -kTol)) << what << " polytope " << i;
    EXPECT_TRUE(P.Contains(cp.seed_end, -kTol)) << what << " polytope " << i;
    EXPECT_TRUE(P.Contains(0.5 * (cp.seed_begin + cp.seed_end), -kTol)) << what;
    // No obstacle voxel meets the polytope's interior: no corner strictly inside, and (the
    // exact test) the cube and the polytope have no common ball of radius 1e-6.
    const auto vertices = PolytopeVertices(P);
    ASSERT_GE(vertices.size(), 4u) << what << " polytope " << i;
    Eigen::AlignedBox3d hull;
    for (const auto& v : vertices) hull.extend(v);
    hull.min().array() -= 2.0 * h;
    hull.max().array() += 2.0 * h;
    map.PointsInBox(hull, &near);
    for (const auto& o : near) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner = o + h * Eigen::Vector3d((c & 1) ? 1 : -1, (c & 2) ? 1 : -1,
                                                               (c & 4) ? 1 : -1);
        ASSERT_LE(P.FaceClearance(corner), kTol) << what << " polytope " << i;
      }
      const HPolytope cube =
          HPolytope::FromBox(Eigen::AlignedBox3d(o.array() - h, o.array() + h));
      ASSERT_FALSE(Intersects(P, cube, 1e-6)) << what << " polytope " << i;
    }
  }
  // Consecutive polytopes overlap; at Pos/Att junctions with room for the body; Att/Att
  // junctions without the body's ball are counted.
  ASSERT_EQ(r.junctions.size(), r.corridor.polytopes.size() - 1);
  std::size_t att_thin = 0;
  for (const JunctionCheck& j : r.junctions) {
    const CorridorPolytope& p = r.corridor.polytopes[j.first];
    const CorridorPolytope& q = r.corridor.polytopes[j.first + 1];
    EXPECT_TRUE(j.intersects) << what << " junction " << j.first;
    const bool att_att = p.type == SegmentType::kAttitudeAware && q.type == SegmentType::kAttitudeAware;
    if (att_att) {
      double radius = 0.0;
      ASSERT_TRUE(ChebyshevCenter(IntersectPolytopes(p.polytope, q.polytope), &radius, kTol));
      EXPECT_EQ(j.body_room, radius >= BodyShape().half_extents().minCoeff() - 1e-7) << what;
      att_thin += !j.body_room;
    } else {
      EXPECT_TRUE(j.body_room) << what << " junction " << j.first;
    }
    EXPECT_TRUE(p.polytope.Contains(j.witness, -1e-7));
    EXPECT_TRUE(q.polytope.Contains(j.witness, -1e-7));
    if (p.type != q.type) {
      const HPolytope& pos = p.type == SegmentType::kPositionOnly ? p.polytope : q.polytope;
      EXPECT_GE(pos.FaceClearance(j.witness), r.d_safe_m - 1e-7) << what;
    }
  }
  EXPECT_EQ(r.stats.junction_failures, 0u);
  EXPECT_EQ(r.stats.att_junctions_without_room, att_thin) << what;
  EXPECT_EQ(r.stats.pos_count + r.stats.att_count, r.corridor.polytopes.size());
  EXPECT_EQ(r.guide_samples.size(), r.guide_types.size());
}

// Eq. 23 checked by brute force over all obstacle points: chi = 1 iff the bounding sphere
// meets some voxel cube.
void ExpectClassification(const ObstacleMap& map, const CorridorResult& r, double r_s) {
  const double h = 0.5 * map.resolution();
  for (std::size_t k = 0; k < r.guide_samples.size(); k += 3) {
    const Eigen::Vector3d& q = r.guide_samples[k];
    bool hit = false;
    for (const auto& o : map.points()) {
      if (((q - o).cwiseAbs().array() - h).max(0.0).matrix().norm() <= r_s) {
        hit = true;
        break;
      }
    }
    EXPECT_EQ(r.guide_types[k] == SegmentType::kAttitudeAware, hit) << "sample " << k;
  }
}

CorridorResult CorridorFor(const ObstacleMap& map, const Eigen::Vector3d& start,
                           const Eigen::Vector3d& goal, const BodyShape& body = BodyShape()) {
  const GuideResult guide = PlanGuidePath(map, start, goal);
  EXPECT_EQ(guide.status, Status::kSuccess) << guide.message;
  if (guide.status != Status::kSuccess) return {};
  CorridorOptions options;
  options.time_budget_ms = std::numeric_limits<double>::infinity();
  return BuildCorridor(map, guide.path, body, options);
}

TEST(BuildCorridor, RandomMapsGiveSafeOverlappingCorridors) {
  std::size_t att_total = 0;
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const test::TestWorld world = test::RandomWorld(seed, Eigen::Vector3d(8.0, 5.0, 2.0), 40);
    const ObstacleMap map = world.Map();
    const CorridorResult r = CorridorFor(map, world.start, world.goal);
    ExpectSafeCorridor(map, r, "seed " + std::to_string(seed));
    if (seed <= 4) ExpectClassification(map, r, BodyShape().bounding_radius());
    att_total += r.stats.att_count;
  }
  EXPECT_GT(att_total, 0u);  // the maps are cluttered enough to need attitude somewhere
}

TEST(BuildCorridor, NarrowSlotGetsExactlyOneBridgingAttSfc) {
  const double r_s = BodyShape().bounding_radius();
  for (double width : {0.5, 0.65, 0.8}) {
    const test::TestWorld world = test::SlotWorld(width);
    const ObstacleMap map = world.Map();
    const CorridorResult r = CorridorFor(map, world.start, world.goal);
    const std::string what = "width " + std::to_string(width);
    ExpectSafeCorridor(map, r, what);
    ExpectClassification(map, r, r_s);
    ASSERT_EQ(r.stats.att_count, 1u) << what;
    // Attitude-aware samples only where the sphere can reach the wall (|x - 3| <= 0.1 +
    // r_s plus the voxel overhang), and they exist there.
    for (std::size_t k = 0; k < r.guide_samples.size(); ++k) {
      if (r.guide_types[k] == SegmentType::kAttitudeAware) {
        EXPECT_LE(std::abs(r.guide_samples[k].x() - 3.0), 0.15 + r_s) << what;
      }
    }
    // The Att-SFC's seed spans the whole passage and beyond (Fig. 3B), between Pos-SFCs.
    for (std::size_t i = 0; i < r.corridor.polytopes.size(); ++i) {
      const CorridorPolytope& p = r.corridor.polytopes[i];
      if (p.type != SegmentType::kAttitudeAware) continue;
      EXPECT_LT(std::min(p.seed_begin.x(), p.seed_end.x()), 3.0 - 0.1 - r_s) << what;
      EXPECT_GT(std::max(p.seed_begin.x(), p.seed_end.x()), 3.0 + 0.1 + r_s) << what;
      ASSERT_GT(i, 0u);
      ASSERT_LT(i + 1, r.corridor.polytopes.size());
      EXPECT_EQ(r.corridor.polytopes[i - 1].type, SegmentType::kPositionOnly);
      EXPECT_EQ(r.corridor.polytopes[i + 1].type, SegmentType::kPositionOnly);
    }
  }
}

TEST(BuildCorridor, SlotWiderThanTheBoundingSphereNeedsNoAttSfc) {
  const test::TestWorld world = test::SlotWorld(1.4);
  const ObstacleMap map = world.Map();
  const CorridorResult r = CorridorFor(map, world.start, world.goal);
  ExpectSafeCorridor(map, r, "width 1.4");
  EXPECT_EQ(r.stats.att_count, 0u);
  EXPECT_EQ(r.stats.attitude_points, 0u);
}

TEST(BuildCorridor, GapScenario) {
  const double r_s = BodyShape().bounding_radius();
  for (double width : {0.5, 0.65, 0.8, 1.4}) {
    ScenarioParameters params;
    params.gap_width_m = width;
    const Scenario s = GenerateScenario("gap", params);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const CorridorResult r = CorridorFor(map, s.start, s.goal);
    const std::string what = "gap " + std::to_string(width);
    ExpectSafeCorridor(map, r, what);
    EXPECT_EQ(r.stats.att_count, width < 2.0 * r_s ? 1u : 0u) << what;
    for (std::size_t k = 0; k < r.guide_samples.size(); ++k) {
      if (r.guide_types[k] == SegmentType::kAttitudeAware) {
        EXPECT_LE(std::abs(r.guide_samples[k].y() - 4.0), 0.15 + r_s) << what;  // wall at y = 4
      }
    }
  }
}

TEST(BuildCorridor, WindowAndForestScenarios) {
  // Forest seeds 16 and 18 need junction repair (interval merging / extension to the end).
  const std::vector<std::pair<const char*, std::uint64_t>> cases = {
      {"window", 1}, {"window", 2}, {"forest", 1}, {"forest", 16}, {"forest", 18}};
  for (const auto& [name, seed] : cases) {
    {
      ScenarioParameters params;
      params.seed = seed;
      const Scenario s = GenerateScenario(name, params);
      const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
      const CorridorResult r = CorridorFor(map, s.start, s.goal);
      ExpectSafeCorridor(map, r, std::string(name) + " " + std::to_string(seed));
      if (std::string(name) == "window") {
        EXPECT_GE(r.stats.att_count, 1u);
      }
    }
  }
}

// The rotated window (FIRI Att-SFCs): the Att-SFC around the window centre holds the body
// there, rolled to the window's angle, with 2 cm to spare at every vertex (Eq. 14).
TEST(BuildCorridor, WindowAttSfcHoldsTheRolledBody) {
  constexpr double kVertexMargin = 0.02;
  const Eigen::Vector3d window_centre(0.0, 4.0, 1.5);
  const BodyShape body;
  for (double angle : {0.0, 35.0, 45.0, 55.0, -45.0}) {
    ScenarioParameters params;
    params.window_angle_deg = angle;
    const Scenario s = GenerateScenario("window", params);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const CorridorResult r = CorridorFor(map, s.start, s.goal, body);
    const std::string what = "window " + std::to_string(angle);
    ExpectSafeCorridor(map, r, what);
    const Eigen::Matrix3d roll =
        Eigen::AngleAxisd(angle * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    double best = -std::numeric_limits<double>::infinity();
    for (const CorridorPolytope& p : r.corridor.polytopes) {
      if (p.type != SegmentType::kAttitudeAware || !p.polytope.Contains(window_centre)) continue;
      double worst = std::numeric_limits<double>::infinity();
      for (const auto& q : body.vertices()) {
        worst = std::min(worst, p.polytope.FaceClearance(roll * q + window_centre));
      }
      best = std::max(best, worst);
    }
    EXPECT_GE(best, kVertexMargin) << what;
  }
}

// The Att-SFC around the window centre knows the passage's thin axis: the body's z axis
// rolled to the window's angle about the flight axis (y), within a few degrees.
TEST(BuildCorridor, WindowAttSfcThinAxisFollowsTheWindowsRoll) {
  constexpr double kToleranceDeg = 3.0;
  const Eigen::Vector3d window_centre(0.0, 4.0, 1.5);
  for (double angle : {0.0, 35.0, 45.0, 55.0, -45.0}) {
    ScenarioParameters params;
    params.window_angle_deg = angle;
    const Scenario s = GenerateScenario("window", params);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const CorridorResult r = CorridorFor(map, s.start, s.goal, BodyShape());
    const Eigen::Vector3d expected =
        Eigen::AngleAxisd(angle * M_PI / 180.0, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ();
    std::size_t found = 0;
    for (const CorridorPolytope& p : r.corridor.polytopes) {
      if (p.type != SegmentType::kAttitudeAware) {
        EXPECT_EQ(p.thin_axis.norm(), 0.0);
        continue;
      }
      if (!p.polytope.Contains(window_centre)) continue;
      ++found;
      EXPECT_NEAR(p.thin_axis.norm(), 1.0, 1e-9);
      EXPECT_GE(p.thin_axis.z(), 0.0);
      const double off_deg = std::acos(std::min(1.0, std::abs(p.thin_axis.dot(expected)))) * 180.0 / M_PI;
      EXPECT_LT(off_deg, kToleranceDeg) << "window " << angle << " thin axis " << p.thin_axis.transpose();
    }
    EXPECT_GE(found, 1u) << "window " << angle;
  }
}

// Pos body room (header guarantee): a point of a Pos seed whose clearance to every obstacle
// voxel (exact cube distance, brute force) is >= d_safe + 1e-4, inside the map bounds shrunk
// by d_safe, has FaceClearance >= d_safe in its Pos-SFC. Checked on 41 points per seed on
// forest seeds 1..20 and 15 random maps, and at the start of every forest corridor.
void ExpectPosBodyRoom(const ObstacleMap& map, const CorridorResult& r, const std::string& what,
                       std::size_t* checked) {
  constexpr double kGuaranteeTolerance = 1e-4;
  constexpr int kSamples = 40;
  const double d = r.d_safe_m;
  const double h = 0.5 * map.resolution();
  Eigen::AlignedBox3d inner = map.bounds();
  inner.min().array() += d;
  inner.max().array() -= d;
  std::vector<Eigen::Vector3d> near;
  for (std::size_t i = 0; i < r.corridor.polytopes.size(); ++i) {
    const CorridorPolytope& p = r.corridor.polytopes[i];
    if (p.type != SegmentType::kPositionOnly) continue;
    for (int k = 0; k <= kSamples; ++k) {
      const Eigen::Vector3d x = p.seed_begin + (p.seed_end - p.seed_begin) * (double(k) / kSamples);
      if (!inner.contains(x)) continue;
      map.PointsWithin(x, d + kGuaranteeTolerance + 2.0 * h, &near);
      double clearance = std::numeric_limits<double>::infinity();
      for (const auto& o : near) {
        clearance = std::min(clearance, ((x - o).cwiseAbs().array() - h).max(0.0).matrix().norm());
      }
      if (clearance < d + kGuaranteeTolerance) continue;
      ++*checked;
      ASSERT_GE(p.polytope.FaceClearance(x), d - 1e-9) << what << " polytope " << i << " k " << k;
    }
  }
}

TEST(BuildCorridor, PosSeedPointsWithClearanceHaveBodyRoom) {
  std::size_t checked = 0, starts = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    ScenarioParameters params;
    params.seed = seed;
    const Scenario s = GenerateScenario("forest", params);
    const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
    const CorridorResult r = CorridorFor(map, s.start, s.goal);
    const std::string what = "forest " + std::to_string(seed);
    ASSERT_EQ(r.status, Status::kSuccess) << what << ": " << r.message;
    ExpectPosBodyRoom(map, r, what, &checked);
    // The start has >= 1.2 m to every primitive, so its Pos-SFC leaves it the body room.
    ASSERT_EQ(r.corridor.polytopes.front().type, SegmentType::kPositionOnly) << what;
    EXPECT_GE(r.corridor.polytopes.front().polytope.FaceClearance(s.start), r.d_safe_m) << what;
    ++starts;
  }
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const test::TestWorld world = test::RandomWorld(seed, Eigen::Vector3d(8.0, 5.0, 2.0), 40);
    const ObstacleMap map = world.Map();
    const CorridorResult r = CorridorFor(map, world.start, world.goal);
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    ExpectPosBodyRoom(map, r, "random " + std::to_string(seed), &checked);
  }
  EXPECT_GT(checked, 2000u);  // the property is exercised, not vacuous
  EXPECT_EQ(starts, 20u);
}

TEST(BuildCorridor, BlockedMapGivesNoPathNotACrash) {
  test::TestWorld world = test::SlotWorld(0.65);
  test::AddBox(world.bounds,
               Eigen::AlignedBox3d(Eigen::Vector3d(2.9, 1.5, 0.0), Eigen::Vector3d(3.1, 2.5, 2.0)),
               &world.points);
  const ObstacleMap map = world.Map();
  const GuideResult guide = PlanGuidePath(map, world.start, world.goal);
  EXPECT_EQ(guide.status, Status::kNoPath);
  const CorridorResult r = BuildCorridor(map, guide.path, BodyShape());
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_FALSE(r.message.empty());
}

TEST(BuildCorridor, GuideThroughAWallIsRejected) {
  const test::TestWorld world = test::SlotWorld(0.65);
  const ObstacleMap map = world.Map();
  const std::vector<Eigen::Vector3d> through = {Eigen::Vector3d(1.0, 0.5, 1.0),
                                                Eigen::Vector3d(5.0, 0.5, 1.0)};
  const CorridorResult r = BuildCorridor(map, through, BodyShape());
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("obstacle"), std::string::npos);
}

// The office's wall planes: the centre lines of the ground truth's 0.2 m thick slabs, as
// (axis, coordinate).
std::vector<std::pair<int, double>> OfficeWallPlanes(const Scenario& s) {
  constexpr double kWallHalfM = 0.1;
  std::vector<std::pair<int, double>> walls;
  for (const GroundTruthBox& box : s.ground_truth.boxes) {
    for (int axis = 0; axis < 2; ++axis) {
      if (std::abs(box.half_extents(axis) - kWallHalfM) < kTol && box.half_extents(1 - axis) > kWallHalfM) {
        walls.emplace_back(axis, box.center(axis));
      }
    }
  }
  return walls;
}

// The office's doorways: the wall-hugging JPS guide makes whole corridor stretches
// attitude-aware and splits the interval at a door's corner into two FIRI wedges whose
// overlap holds no body pose (docs/design.md#guide-recentring). With the re-centred guide
// every junction has room for the body: Pos/Att the d_safe point, Att/Att the ball of the
// body's smallest half-extent, which every pose covers (so CheckCorridorPassage's condition
// holds too), and each Att-SFC's seed crosses a wall plane, i.e. bridges a doorway.
TEST(BuildCorridor, OfficeDoorwaysHaveRoomForTheBody) {
  const Scenario s = GenerateScenario("office", {});
  const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
  const CorridorResult r = CorridorFor(map, s.start, s.goal);
  ExpectSafeCorridor(map, r, "office");
  EXPECT_EQ(r.stats.att_junctions_without_room, 0u) << r.message;
  EXPECT_GT(r.stats.recentred_samples, 0u);
  const double body_ball = BodyShape().half_extents().minCoeff();
  for (std::size_t i = 0; i + 1 < r.corridor.polytopes.size(); ++i) {
    const CorridorPolytope& p = r.corridor.polytopes[i];
    const CorridorPolytope& q = r.corridor.polytopes[i + 1];
    const bool pos_p = p.type == SegmentType::kPositionOnly;
    const bool pos_q = q.type == SegmentType::kPositionOnly;
    if (pos_p && pos_q) continue;
    double radius = 0.0;
    ASSERT_TRUE(ChebyshevCenter(IntersectPolytopes(p.polytope, q.polytope), &radius, kTol)) << i;
    EXPECT_GE(radius, pos_p || pos_q ? std::min(body_ball, r.d_safe_m) : body_ball) << "junction " << i;
  }
  constexpr double kDoorwaySeedMaxM = 3.0;
  const std::vector<std::pair<int, double>> walls = OfficeWallPlanes(s);
  ASSERT_GE(r.corridor.count(SegmentType::kAttitudeAware), 1u);
  for (const CorridorPolytope& p : r.corridor.polytopes) {
    if (p.type != SegmentType::kAttitudeAware) continue;
    const Eigen::Vector3d& a = p.seed_begin;
    const Eigen::Vector3d& b = p.seed_end;
    bool crosses = false;
    for (const auto& [axis, at] : walls) crosses = crosses || (a(axis) - at) * (b(axis) - at) < 0.0;
    EXPECT_TRUE(crosses) << "Att seed " << a.transpose() << " -> " << b.transpose();
    EXPECT_LT((b - a).norm(), kDoorwaySeedMaxM) << "Att seed along a wall, not across a doorway";
  }
  // The guide as given reproduces the doorway without room, which the junction check names.
  CorridorOptions as_given;
  as_given.recentre_guide = false;
  as_given.time_budget_ms = std::numeric_limits<double>::infinity();
  const CorridorResult old = BuildCorridor(map, PlanGuidePath(map, s.start, s.goal).path, BodyShape(), as_given);
  ASSERT_EQ(old.status, Status::kSuccess) << old.message;
  EXPECT_GT(old.stats.att_junctions_without_room, 0u);
  EXPECT_EQ(old.stats.recentred_samples, 0u);
}

// Att seeds laid across their doorway (CorridorOptions::att_seed_align_min_skew_deg). JPS
// crosses the doorway from corridor 1 into the middle room at 45 deg; FIRI's ellipsoid
// followed that chord and its plane at the door jamb came out slanted into the opening, so
// that no level body fitted the Att-SFC in the doorway's wall plane (the search then had to
// pitch steeply through the junction). With the alignment every seed is within the bound of
// the plane across its thin axis, and a level body (no tilt, yaw 0: the square body's
// extents are those of a square crossing) fits each Att-SFC somewhere in the wall plane
// near the seed's crossing (all eight vertices inside, Eq. 14); without it, some doorway
// holds no such body.
TEST(BuildCorridor, OfficeAttSeedsCrossTheirDoorwaysSquarely) {
  const Scenario s = GenerateScenario("office", {});
  const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
  const GuideResult guide = PlanGuidePath(map, s.start, s.goal);
  ASSERT_EQ(guide.status, Status::kSuccess) << guide.message;
  const std::vector<std::pair<int, double>> walls = OfficeWallPlanes(s);
  const BodyShape body;
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  constexpr double kScanHalfM = 0.5, kScanStepM = 0.01;
  // Does the level body fit p somewhere within kScanHalfM along the wall of a seed crossing?
  auto level_body_fits_in_doorway = [&](const CorridorPolytope& p) {
    const Eigen::Vector3d d = p.seed_end - p.seed_begin;
    for (const auto& [axis, at] : walls) {
      const double ta = p.seed_begin(axis) - at, tb = p.seed_end(axis) - at;
      if (ta * tb >= 0.0) continue;
      const Eigen::Vector3d q = p.seed_begin + ta / (ta - tb) * d;
      for (double t = -kScanHalfM; t <= kScanHalfM; t += kScanStepM) {
        Eigen::Vector3d c = q;
        c(1 - axis) += t;
        bool inside = true;
        for (const Eigen::Vector3d& v : body.vertices()) inside = inside && p.polytope.Contains(c + v);
        if (inside) return true;
      }
    }
    return false;
  };
  CorridorOptions options;
  options.time_budget_ms = std::numeric_limits<double>::infinity();
  const CorridorResult r = BuildCorridor(map, guide.path, body, options);
  ExpectSafeCorridor(map, r, "office");
  EXPECT_GT(r.stats.aligned_att_seeds, 0u);
  ASSERT_GE(r.corridor.count(SegmentType::kAttitudeAware), 1u);
  for (const CorridorPolytope& p : r.corridor.polytopes) {
    if (p.type != SegmentType::kAttitudeAware) continue;
    const Eigen::Vector3d d = (p.seed_end - p.seed_begin).normalized();
    ASSERT_GT(p.thin_axis.norm(), 0.0);
    EXPECT_LE(std::abs(d.dot(p.thin_axis)), std::sin(options.att_seed_align_min_skew_deg * kDegToRad) + 1e-9)
        << "seed " << p.seed_begin.transpose() << " -> " << p.seed_end.transpose();
    EXPECT_TRUE(level_body_fits_in_doorway(p)) << "seed " << p.seed_begin.transpose();
  }
  CorridorOptions off = options;
  off.att_seed_align_min_skew_deg = 180.0;
  const CorridorResult old = BuildCorridor(map, guide.path, body, off);
  ExpectSafeCorridor(map, old, "office, no alignment");
  EXPECT_EQ(old.stats.aligned_att_seeds, 0u);
  bool all_fit = true;
  for (const CorridorPolytope& p : old.corridor.polytopes) {
    if (p.type == SegmentType::kAttitudeAware) all_fit = all_fit && level_body_fits_in_doorway(p);
  }
  EXPECT_FALSE(all_fit);
}

TEST(BuildCorridor, OptionsAreValidated) {
  CorridorOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.sample_spacing_m = 0.0;
  EXPECT_NE(o.Validate().find("sample_spacing_m"), std::string::npos);
  o = CorridorOptions{};
  o.d_safe_m = -0.1;
  EXPECT_NE(o.Validate().find("d_safe_m"), std::string::npos);
  o = CorridorOptions{};
  o.firi_max_iterations = 0;
  EXPECT_NE(o.Validate().find("firi_max_iterations"), std::string::npos);
  o = CorridorOptions{};
  o.firi_final_stretch = 0.5;
  EXPECT_NE(o.Validate().find("firi_final_stretch"), std::string::npos);
  o = CorridorOptions{};
  o.firi_min_volume_growth = -1.0;
  EXPECT_NE(o.Validate().find("firi_min_volume_growth"), std::string::npos);
  o = CorridorOptions{};
  o.max_att_seed_extension_m = 0.1;
  EXPECT_NE(o.Validate().find("max_att_seed_extension_m"), std::string::npos);
  o = CorridorOptions{};
  o.recentre_tolerance_m = 0.0;
  EXPECT_NE(o.Validate().find("recentre_tolerance_m"), std::string::npos);
  o = CorridorOptions{};
  o.recentre_max_shift_m = -1.0;
  EXPECT_NE(o.Validate().find("recentre_max_shift_m"), std::string::npos);
  o = CorridorOptions{};
  o.att_seed_align_min_skew_deg = 181.0;
  EXPECT_NE(o.Validate().find("att_seed_align_min_skew_deg"), std::string::npos);
  o = CorridorOptions{};
  const test::TestWorld world = test::SlotWorld(0.65);
  const ObstacleMap map = world.Map();
  o.time_budget_ms = 0.0;
  o.max_att_seed_extension_m = 2.0;
  EXPECT_EQ(BuildCorridor(map, {world.start, world.goal}, BodyShape(), o).status, Status::kTimeout);
}

}  // namespace
}  // namespace needle
