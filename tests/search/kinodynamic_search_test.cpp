#include "needle/search/kinodynamic_search.hpp"

#include <gtest/gtest.h>

#include <array>

#include <cmath>

#include "needle/core/flatness.hpp"
#include "needle/search/lqmt.hpp"
#include "needle/search/primitive_validator.hpp"
#include "needle/verify/verifier.hpp"
#include "slot_scene.hpp"

namespace needle {
namespace {

using test::kHalfPi;

State At(const Eigen::Vector3d& p, double yaw = kHalfPi) {
  State s;
  s.position = p;
  s.yaw = yaw;
  return s;
}

VerifyResult Verify(const Trajectory& trajectory, const GroundTruth& truth, double start_yaw) {
  VerifyOptions options;
  options.yaw_fallback_rad = start_yaw;
  // A stage's own output, checked pose by pose (the paper's model): steps in acceleration
  // are what refinement and smoothing remove later in the pipeline.
  options.sweep_attitude_jumps = false;
  return VerifyTrajectory(trajectory, BodyShape(), truth, options);
}

// Largest tilt while the centre is inside the wall's thickness (|y| <= 0.1).
double MaxTiltInWall(const Trajectory& trajectory, double start_yaw) {
  double yaw = start_yaw, tilt = 0.0;
  for (double t = 0.0; t <= trajectory.duration(); t += 1e-3) {
    const State s = trajectory.StateAt(t);
    yaw = YawFollowingHeading(s.velocity, s.acceleration, yaw).yaw;
    if (std::abs(s.position.y()) > test::kWallHalfThickness) continue;
    const auto R = AttitudeFromFlatOutput(s.acceleration, yaw);
    if (R) tilt = std::max(tilt, TiltAngle(*R));
  }
  return tilt;
}

void ExpectWellFormed(const SearchResult& r, const State& start, const State& goal,
                      const SearchOptions& options, double rho) {
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  const Trajectory& traj = r.trajectory;
  ASSERT_GE(traj.size(), 1u);
  EXPECT_LT(traj.MaxJunctionJump(0), 1e-9);
  EXPECT_LT(traj.MaxJunctionJump(1), 1e-9);
  EXPECT_LT((traj.Evaluate(0.0) - start.position).norm(), 1e-12);
  EXPECT_LT((traj.Evaluate(traj.duration()) - goal.position).norm(), 1e-9);
  EXPECT_LT(traj.Evaluate(traj.duration(), 1).norm(), 1e-9);
  for (std::size_t i = 0; i + 1 < traj.size(); ++i) {
    const double d = traj.segment(i).duration();  // Eq. 21: tau, or the attitude-aware tau
    EXPECT_TRUE(d == options.primitive_duration_s || d == options.att_primitive_duration_s) << d;
  }
  // The LQMT heuristic at the start never exceeds the cost of the found path.
  EXPECT_LE(SolveLqmt(options.integrator_order, start, goal, rho).cost, r.cost * (1 + 1e-12));
  EXPECT_GT(r.stats.nodes_expanded, 0u);
}

TEST(SearchHierarchical, ThreadsA65cmSlotRolledAndVerified) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  const State start = At(scene.start), goal = At(scene.goal);
  for (double res : {0.02, 0.05}) {
    // With the paper's tau = 0.2 s the lattice positions are 0.1 m apart and the search
    // does not find the narrow window of centre positions in which the rolled body fits
    // within 1 s; tau = 0.1 s and w = 2 find it (see the report).
    SearchOptions options;
    options.time_resolution_s = res;
    options.primitive_duration_s = 0.1;
    options.heuristic_weight = 2.0;
    const SearchResult r = SearchHierarchical(scene.corridor, start, goal, BodyShape(),
                                              VehicleLimits(), options);
    ExpectWellFormed(r, start, goal, options, 400.0);
    if (r.status != Status::kSuccess) continue;
    std::size_t att = 0;
    for (const auto& s : r.trajectory.segments()) {
      ASSERT_TRUE(s.corridor_index().has_value());
      att += s.type() == SegmentType::kAttitudeAware;
    }
    EXPECT_GT(att, 0u);
    EXPECT_EQ(*r.trajectory.segments().back().corridor_index(), 2u);
    // 0.65 m < 0.70 m span: the body has to roll in the slot.
    EXPECT_GT(MaxTiltInWall(r.trajectory, start.yaw), 0.5);
    const VerifyResult v = Verify(r.trajectory, scene.truth, start.yaw);
    EXPECT_TRUE(v.ok()) << "res " << res << " clearance " << v.min_clearance_m << " limits "
                        << v.limits_ok << " " << v.message;
    std::printf("[ slot 0.65 res %.2f ] expanded %zu generated %zu time %.2f ms te %.2f s\n", res,
                r.stats.nodes_expanded, r.stats.nodes_generated, r.stats.time_ms,
                r.trajectory.duration());
  }
}

TEST(SearchHierarchical, SlotThinnerThanTheBodyIsNoPath) {
  // 0.12 m < 0.15 m, the body's thinnest cross-section: no attitude fits.
  const test::SlotScene scene = test::HorizontalSlot(0.12);
  // Proving "no path" means exhausting the lattice in the approach box; the paper's coarse
  // lattice alone (no attitude-aware lattice, which would only refine the same dead end)
  // does that in a few seconds.
  SearchOptions exhaustive;
  exhaustive.att_lattice_enabled = false;
  exhaustive.primitive_duration_s = 0.2;
  exhaustive.time_budget_ms = 30000.0;
  exhaustive.check_corridor_passage = false;  // the search itself proves it
  const SearchResult r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal),
                                            BodyShape(), VehicleLimits(), exhaustive);
  EXPECT_EQ(r.status, Status::kNoPath) << r.message;
  EXPECT_TRUE(r.trajectory.empty());
  EXPECT_GT(r.stats.nodes_expanded, 10u);
  // With the passage check (default) the same verdict comes before any expansion: no pose
  // of the body fits the overlap of the slot's polytope with its neighbours.
  const SearchResult quick = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal),
                                                BodyShape(), VehicleLimits(), SearchOptions());
  EXPECT_EQ(quick.status, Status::kNoPath) << quick.message;
  EXPECT_EQ(quick.stats.nodes_expanded, 0u);
  EXPECT_NE(quick.message.find("no room for the body"), std::string::npos);
  // A 0.2 m slot is passable flat.
  const test::SlotScene open = test::HorizontalSlot(0.2);
  const SearchResult ok = SearchHierarchical(open.corridor, At(open.start), At(open.goal),
                                             BodyShape(), VehicleLimits(), SearchOptions());
  ASSERT_EQ(ok.status, Status::kSuccess) << ok.message;
  EXPECT_TRUE(Verify(ok.trajectory, open.truth, kHalfPi).ok());
}

TEST(SearchHierarchical, StartAndGoalOutsideTheirPolytopes) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  SearchOptions options;
  // 0.3 m from the Pos box's side: inside the box but not with d_safe = r_s.
  auto r = SearchHierarchical(scene.corridor, At(Eigen::Vector3d(1.2, -2.5, 1.5)), At(scene.goal),
                              BodyShape(), VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kStartInCollision);
  r = SearchHierarchical(scene.corridor, At(scene.start), At(Eigen::Vector3d(0, -2.5, 1.5)),
                         BodyShape(), VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kGoalInCollision);  // not in the last polytope
  options.time_resolution_s = -1.0;
  r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                         VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("time_resolution_s"), std::string::npos);
}

// The route term of the heuristic: the remaining length along the chain of seed ends is
// the distance to the goal's seed end in the last polytope, grows with the distance from the
// route, and falls as a point moves along it.
TEST(CorridorValidator, RemainingRouteLengthFollowsTheSeedChain) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  HierarchicalCheckOptions check;
  check.pos_safe_distance_m = BodyShape().bounding_radius();
  const CorridorValidator validator(scene.corridor, BodyShape(), check);
  const auto& polytopes = scene.corridor.polytopes;
  const std::size_t last = polytopes.size() - 1;
  State s;
  s.position = polytopes[last].seed_end + Eigen::Vector3d(0.3, 0.0, 0.4);
  EXPECT_NEAR(validator.RemainingRouteLength(s, last), 0.5, 1e-12);
  double chain = 0.0;
  for (std::size_t j = 1; j <= last; ++j) chain += (polytopes[j].seed_end - polytopes[j - 1].seed_end).norm();
  s.position = polytopes[0].seed_end;
  EXPECT_NEAR(validator.RemainingRouteLength(s, 0), chain, 1e-9);
  State off = s;
  off.position.x() += 1.0;
  EXPECT_GT(validator.RemainingRouteLength(off, 0), validator.RemainingRouteLength(s, 0));
  State ahead = s;
  ahead.position = 0.5 * (polytopes[0].seed_end + polytopes[1].seed_end);
  EXPECT_LT(validator.RemainingRouteLength(ahead, 0), validator.RemainingRouteLength(s, 0));
}

// The anchors of the dynamic route term are the seed ends from the node's polytope on, each
// with the chain length after it: at an anchor, |p - e_j| + L_j is RemainingRouteLength.
TEST(CorridorValidator, RouteAnchorsAreTheSeedEndsAhead) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  HierarchicalCheckOptions check;
  check.pos_safe_distance_m = BodyShape().bounding_radius();
  const CorridorValidator validator(scene.corridor, BodyShape(), check);
  const auto& polytopes = scene.corridor.polytopes;
  std::array<RouteAnchor, kMaxRouteAnchors> anchors;
  for (std::size_t region = 0; region < polytopes.size(); ++region) {
    const std::size_t n = validator.RouteAnchorsAhead(region, anchors.data());
    EXPECT_EQ(n, std::min(kMaxRouteAnchors, polytopes.size() - region));
    for (std::size_t j = 0; j < n; ++j) {
      EXPECT_EQ(anchors[j].position, polytopes[region + j].seed_end);
      State at;
      at.position = anchors[j].position;
      EXPECT_NEAR(validator.RemainingRouteLength(at, region + j), anchors[j].route_after_m, 1e-12);
    }
  }
  EXPECT_EQ(anchors[0].route_after_m, 0.0);  // the last region's anchor: nothing after it
}

// Where the approach primitives apply: the distance to the next Att-SFC's seed (0 inside an
// Att-SFC, infinity past the last one); the passage axes come from that Att-SFC.
TEST(CorridorValidator, DistanceToAttitudeAwareAndPassageAxes) {
  test::SlotScene scene = test::VerticalSlot(0.65);
  HierarchicalCheckOptions check;
  check.pos_safe_distance_m = BodyShape().bounding_radius();
  auto& polytopes = scene.corridor.polytopes;
  std::size_t first_att = polytopes.size(), last_att = 0;
  for (std::size_t j = 0; j < polytopes.size(); ++j) {
    if (polytopes[j].type != SegmentType::kAttitudeAware) continue;
    first_att = std::min(first_att, j);
    last_att = j;
    polytopes[j].thin_axis = Eigen::Vector3d::UnitX();  // the slot's: across its width
    polytopes[j].seed_begin -= Eigen::Vector3d(0.0, 1.0, 0.0);  // a seed along the flight (y)
    polytopes[j].seed_end += Eigen::Vector3d(0.0, 1.0, 0.0);
  }
  ASSERT_GT(first_att, 0u);
  ASSERT_LT(last_att + 1, polytopes.size());
  const CorridorValidator validator(scene.corridor, BodyShape(), check);
  State s;
  s.position = polytopes[0].seed_begin;
  EXPECT_NEAR(validator.DistanceToAttitudeAware(s, 0),
              (polytopes[first_att].seed_begin - s.position).norm(), 1e-12);
  EXPECT_EQ(validator.DistanceToAttitudeAware(s, first_att), 0.0);
  EXPECT_EQ(validator.DistanceToAttitudeAware(s, last_att + 1), std::numeric_limits<double>::infinity());

  Eigen::Vector3d thin, travel;
  ASSERT_TRUE(validator.PassageAxes(first_att, &thin, &travel));
  EXPECT_EQ(thin, Eigen::Vector3d::UnitX());
  EXPECT_NEAR(travel.norm(), 1.0, 1e-12);
  EXPECT_NEAR(travel.y(), 1.0, 1e-12);
  EXPECT_TRUE(validator.PassageAxes(first_att - 1, &thin, &travel));  // the entrance
  EXPECT_FALSE(validator.PassageAxes(last_att + 1, &thin, &travel));
}

TEST(SearchHierarchical, BudgetsEndInTimeout) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  SearchOptions options;
  options.max_nodes = 50;
  auto r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                              VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kTimeout);
  EXPECT_NE(r.message.find("node"), std::string::npos);
  // The message says how far it got and which budget to raise.
  EXPECT_NE(r.message.find(std::to_string(r.stats.nodes_expanded) + " expansions"), std::string::npos);
  EXPECT_NE(r.message.find("raise search.max_nodes"), std::string::npos);
  // Every expanded node was created (nodes_generated also counts improvements of a node).
  EXPECT_LE(r.stats.nodes_expanded, 50u);
  options = SearchOptions();
  options.time_budget_ms = 1e-6;
  r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                         VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kTimeout);
  EXPECT_NE(r.message.find("time"), std::string::npos);
  EXPECT_NE(r.message.find("raise search.time_budget_ms"), std::string::npos);
  // An expansion budget ends after exactly that many expansions, whatever the machine's speed.
  options = SearchOptions();
  options.max_expansions = 7;
  r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(), VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kTimeout);
  EXPECT_EQ(r.stats.nodes_expanded, 7u);
  EXPECT_NE(r.message.find("raise search.max_expansions"), std::string::npos);
}

// A velocity cell wider than one primitive's velocity change would make every successor of
// the resting start a duplicate of it ("no path" for any scene): the search says why.
TEST(SearchHierarchical, VelocityCellWiderThanAPrimitiveStepIsAnError) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  SearchOptions options;
  options.max_input = 9.0;  // u_max tau = 0.9 m/s < velocity_cell_mps = 1.0
  auto r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                              VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("velocity_cell_mps"), std::string::npos) << r.message;
  EXPECT_EQ(r.stats.nodes_expanded, 0u);
  options.velocity_cell_mps = 0.9;  // the cell now matches the step: the slot is threaded
  r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                         VehicleLimits(), options);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_TRUE(Verify(r.trajectory, scene.truth, kHalfPi).ok());
  options = SearchOptions();
  options.att_velocity_cell_mps = 1.5;  // > u_max att_primitive_duration_s = 1.0
  r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                         VehicleLimits(), options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("att_velocity_cell_mps"), std::string::npos) << r.message;
}

TEST(SearchBaseA, FindsAVerifiedPathAroundAPillar) {
  GroundTruth truth;
  truth.boxes.push_back(test::Box(Eigen::Vector3d(-0.6, -0.2, 0), Eigen::Vector3d(0.4, 0.2, 3)));
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-2, -3, 0), Eigen::Vector3d(2, 3, 3));
  const ObstacleMap map(test::VoxelCloud(truth, bounds, 0.1), bounds, 0.1);
  const State start = At(Eigen::Vector3d(0, -2, 1.5)), goal = At(Eigen::Vector3d(0, 2, 1.5));
  for (double res : {0.02, 0.05}) {
    SearchOptions options = BaseAOptions();
    options.time_resolution_s = res;
    options.time_budget_ms = 60000.0;  // ends by plan (91 expansions), not by the machine's speed
    const SearchResult r = SearchBaseA(map, start, goal, BodyShape(), VehicleLimits(), options);
    ExpectWellFormed(r, start, goal, options, 4.0 * 60.0 * 60.0);
    if (r.status != Status::kSuccess) continue;
    EXPECT_LT(r.trajectory.MaxJunctionJump(2), 1e-9);  // jerk control: acceleration continuous
    const VerifyResult v = Verify(r.trajectory, truth, start.yaw);
    EXPECT_TRUE(v.ok()) << "clearance " << v.min_clearance_m << " limits " << v.limits_ok;
    std::printf("[ base-a pillar res %.2f ] expanded %zu generated %zu time %.2f ms\n", res,
                r.stats.nodes_expanded, r.stats.nodes_generated, r.stats.time_ms);
  }
  // Start inside the pillar.
  const SearchResult bad = SearchBaseA(map, At(Eigen::Vector3d(0, 0, 1.5)), goal, BodyShape(),
                                       VehicleLimits(), BaseAOptions());
  EXPECT_EQ(bad.status, Status::kStartInCollision);
}

TEST(SearchOptions, ValidateNamesTheField) {
  SearchOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.integrator_order = 4;
  EXPECT_NE(o.Validate().find("integrator_order"), std::string::npos);
  o = SearchOptions();
  o.velocity_cell_mps = 0.0;
  EXPECT_NE(o.Validate().find("velocity_cell_mps"), std::string::npos);
  o = SearchOptions();
  o.max_nodes = 0;
  EXPECT_NE(o.Validate().find("max_nodes"), std::string::npos);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    o = SearchOptions();
    o.max_acceleration_step_mps2 = bad;
    EXPECT_NE(o.Validate().find("max_acceleration_step_mps2"), std::string::npos) << bad;
  }
  EXPECT_EQ(BaseAOptions().integrator_order, 3);
  EXPECT_FALSE(BaseAOptions().bound_acceleration_steps);
}

}  // namespace
}  // namespace needle
