// Flight in unknown environments: the range sensor, the speed that can stop within it, and a
// forest flown seeing only what the sensor reveals, its flown reference verified against the
// ground truth.
#include "needle/explore/explore.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

const Eigen::AlignedBox3d kBox(Eigen::Vector3d(-10, -10, -10), Eigen::Vector3d(10, 10, 10));

TEST(RangeSensor, SeesTheVoxelsWithinItsRangeOnce) {
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 10; ++i) cloud.emplace_back(0.05 + 0.5 * i, 0.05, 0.05);  // x = 0.05 .. 4.55
  const ObstacleMap world(cloud, kBox, 0.1);
  RangeSensor sensor(world, 2.0, false);
  EXPECT_EQ(sensor.Sense(Eigen::Vector3d(0.05, 1.05, 0.05)), 4u);  // x <= 1.55: within 2 m of the eye
  for (const Eigen::Vector3d& p : sensor.known_points()) {
    EXPECT_LE((p - Eigen::Vector3d(0.05, 1.05, 0.05)).norm(), 2.0);
  }
  EXPECT_EQ(sensor.Sense(Eigen::Vector3d(0.05, 1.05, 0.05)), 0u);  // nothing new
  EXPECT_EQ(sensor.Sense(Eigen::Vector3d(4.05, 1.05, 0.05)), 5u);  // x = 2.55 .. 4.55 (2.05 is 2.24 m away)
  EXPECT_EQ(sensor.known_points().size(), 9u);
  EXPECT_THROW(RangeSensor(world, 0.0, true), std::invalid_argument);
  EXPECT_THROW(RangeSensor(world, std::nan(""), true), std::invalid_argument);
}

TEST(RangeSensor, AWallHidesWhatIsBehindIt) {
  std::vector<Eigen::Vector3d> cloud;
  for (int j = -5; j <= 5; ++j) {
    for (int k = -5; k <= 5; ++k) cloud.emplace_back(2.05, 0.05 + 0.1 * j, 0.05 + 0.1 * k);  // a plate at x = 2
  }
  const Eigen::Vector3d behind(3.05, 0.05, 0.05), beside(3.05, 3.05, 0.05);
  cloud.push_back(behind);
  cloud.push_back(beside);
  const ObstacleMap world(cloud, kBox, 0.1);
  const Eigen::Vector3d eye(0.05, 0.05, 0.05);
  RangeSensor occluded(world, 8.0, true);
  occluded.Sense(eye);
  RangeSensor transparent(world, 8.0, false);
  EXPECT_EQ(transparent.Sense(eye), cloud.size());
  auto knows = [](const RangeSensor& s, const Eigen::Vector3d& q) {
    for (const Eigen::Vector3d& p : s.known_points()) {
      if ((p - q).norm() < 1e-9) return true;
    }
    return false;
  };
  EXPECT_FALSE(knows(occluded, behind));
  EXPECT_TRUE(knows(occluded, beside));
  EXPECT_TRUE(knows(occluded, Eigen::Vector3d(2.05, 0.05, 0.05)));  // the plate's nearest voxel
  EXPECT_LT(occluded.known_points().size(), cloud.size());
  // Seen from beside the plate, the hidden voxel shows.
  occluded.Sense(Eigen::Vector3d(3.05, -2.05, 0.05));
  EXPECT_TRUE(knows(occluded, behind));
}

TEST(SensingLimitedSpeed, StopsWithinTheRange) {
  ExploreOptions o;
  const double a = 10.0, radius = 0.5;
  const double v = SensingLimitedSpeed(o, a, radius);
  const double s = std::sqrt(2.0) * v;
  EXPECT_NEAR(s * (o.sensing_period_s + o.commit_time_s) + s * s / (2.0 * a), o.sensing_range_m - radius, 1e-9);
  o.sensing_range_m = 12.0;
  EXPECT_GT(SensingLimitedSpeed(o, a, radius), v);  // sees further, may fly faster
  o.sensing_range_m = 0.4;
  EXPECT_EQ(SensingLimitedSpeed(o, a, radius), 0.0);
}

// The forest (seed 1) flown seeing only the sensor's voxels: it replans along the way, never
// knows the whole forest, and what it flew passes the verifier against the ground truth.
TEST(FlyUnknownScenario, FliesTheForestItDiscoversAndTheFlownReferenceIsSafe) {
  ScenarioParameters p;
  p.seed = 1;
  const Scenario s = GenerateScenario("forest", p);
  ExploreOptions o;
  o.planner.search.time_budget_ms = 5000.0;  // independent of the machine's load
  const BodyShape body;
  const VehicleLimits limits;
  const ExploreResult r = FlyUnknownScenario(s, body, limits, o);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  ASSERT_FALSE(r.replans.empty());
  EXPECT_EQ(r.replans.front().status, Status::kSuccess);
  EXPECT_GE(r.replans_succeeded, 10u);
  // Some replans were triggered by voxels seen near the reference, not by the period; each
  // query starts at least commit_time_s after the instant it was made.
  std::size_t threatened = 0;
  for (std::size_t i = 1; i < r.replans.size(); ++i) {
    threatened += r.replans[i].threatened;
    EXPECT_GE(r.replans[i].start_time_s, r.replans[i].time_s + o.commit_time_s - 1e-9);
  }
  EXPECT_GT(threatened, 0u);
  // It saw more as it flew: at take-off under a tenth of the forest, never all of it.
  EXPECT_LT(r.replans.front().known_points, r.world_points / 10);
  EXPECT_LT(r.replans.front().known_points, r.known_points);
  EXPECT_LT(r.known_points, r.world_points);
  // The flown reference: start to goal, continuous in p and v at every stitch.
  EXPECT_LT((r.reference.Evaluate(0.0) - s.start).norm(), 1e-9);
  EXPECT_LT((r.reference.Evaluate(r.reference.duration()) - s.goal).norm(), 1e-6);
  EXPECT_LT(r.reference.MaxJunctionJump(0), 1e-6);
  EXPECT_LT(r.reference.MaxJunctionJump(1), 1e-6);
  // Planned at the speed that can stop within the sensing range.
  EXPECT_LT(r.planning_max_velocity_mps, limits.max_velocity_mps);
  VerifyOptions v;
  v.limits = limits;
  v.yaw_fallback_rad = r.start_yaw_rad;
  const VerifyResult verdict = VerifyTrajectory(r.reference, body, s.ground_truth, v);
  EXPECT_TRUE(verdict.ok()) << verdict.message;
  for (const PolynomialSegment& segment : r.reference.segments()) {
    for (double t = 0.0; t <= segment.duration(); t += 0.01) {
      EXPECT_LE(segment.Evaluate(t, 1).cwiseAbs().maxCoeff(), r.planning_max_velocity_mps * (1.0 + 1e-6));
    }
  }
  EXPECT_EQ(r.flight.status, Status::kSuccess) << r.flight.message;
  EXPECT_TRUE(r.flight.contact_free()) << r.flight.contact_count << " contacts";
  EXPECT_LT(r.flight.tracking.final_position_error_m, 0.1);
}

TEST(FlyUnknownScenario, InvalidInputsAreReported) {
  ScenarioParameters p;
  p.seed = 1;
  const Scenario forest = GenerateScenario("forest", p);
  ExploreOptions o;
  o.sensing_range_m = 0.0;
  EXPECT_EQ(FlyUnknownScenario(forest, BodyShape(), VehicleLimits{}, o).status, Status::kInvalidInput);
  o = ExploreOptions{};
  o.replan_period_s = std::nan("");
  EXPECT_EQ(FlyUnknownScenario(forest, BodyShape(), VehicleLimits{}, o).status, Status::kInvalidInput);
  o = ExploreOptions{};
  o.sensing_range_m = 0.3;  // inside the body's bounding sphere: it could never move
  const ExploreResult blind = FlyUnknownScenario(forest, BodyShape(), VehicleLimits{}, o);
  EXPECT_EQ(blind.status, Status::kInvalidInput);
  EXPECT_NE(blind.message.find("bounding radius"), std::string::npos) << blind.message;
  Scenario cloud_only = forest;
  cloud_only.ground_truth = {};
  const ExploreResult no_truth = FlyUnknownScenario(cloud_only, BodyShape(), VehicleLimits{}, ExploreOptions{});
  EXPECT_EQ(no_truth.status, Status::kInvalidInput);
  EXPECT_NE(no_truth.message.find("ground-truth"), std::string::npos) << no_truth.message;
  Scenario outside = forest;
  outside.goal = forest.bounds.max() + Eigen::Vector3d::Ones();
  EXPECT_EQ(FlyUnknownScenario(outside, BodyShape(), VehicleLimits{}, ExploreOptions{}).status, Status::kInvalidInput);
}

}  // namespace
}  // namespace needle
