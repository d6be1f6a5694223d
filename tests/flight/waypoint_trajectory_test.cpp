// Waypoint references: interpolation, continuity, rest-to-rest ends, optimality against
// perturbations, and the sec. 5.3 reference checked by the independent verifier.
#include "needle/flight/waypoint_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "needle/core/body_shape.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

constexpr int kTrials = 50;
constexpr int kPatternSearchTrials = 15;  // the peak-use pattern search costs ~80 ms a trial
constexpr std::uint64_t kSeed = 6;

int Order(WaypointObjective objective) {
  return objective == WaypointObjective::kMinimumJerk ? 3 : 4;
}

std::vector<Eigen::Vector3d> RandomWaypoints(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> count(2, 7);
  std::uniform_real_distribution<double> step(-4.0, 4.0);
  std::vector<Eigen::Vector3d> w(static_cast<std::size_t>(count(rng)));
  w[0] = Eigen::Vector3d(step(rng), step(rng), step(rng));
  for (std::size_t i = 1; i < w.size(); ++i) {
    Eigen::Vector3d d(step(rng), step(rng), step(rng));
    if (d.norm() < 0.5) d = Eigen::Vector3d(1.0, 0.0, 0.0);
    w[i] = w[i - 1] + d;
  }
  return w;
}

// Largest |d| over the value scale of the derivative across the trajectory.
double Scale(const Trajectory& t, int derivative) {
  double s = 0.0;
  for (double time = 0.0; time <= t.duration(); time += t.duration() / 200.0) {
    s = std::max(s, t.Evaluate(time, derivative).norm());
  }
  return std::max(s, 1.0);
}

class WaypointObjectiveTest
    : public ::testing::TestWithParam<std::tuple<WaypointObjective, TimeAllocation>> {};

TEST_P(WaypointObjectiveTest, InterpolatesIsSmoothAndStartsAndEndsAtRest) {
  const auto [objective, allocation] = GetParam();
  const int r = Order(objective);
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> duration(3.0, 20.0);
  const int trials =
      allocation == TimeAllocation::kMinimumPeakLimitUse ? kPatternSearchTrials : kTrials;
  for (int trial = 0; trial < trials; ++trial) {
    const auto w = RandomWaypoints(rng);
    WaypointTrajectoryOptions options;
    options.objective = objective;
    options.allocation = allocation;
    const double total = duration(rng);
    const WaypointTrajectoryResult result = WaypointTrajectory(w, total, options);
    ASSERT_EQ(result.status, Status::kSuccess) << result.message;
    const Trajectory& t = result.trajectory;
    ASSERT_EQ(t.size(), w.size() - 1);
    EXPECT_NEAR(t.duration(), total, 1e-9 * total);
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_EQ(t.segment(i).degree(), 2 * r - 1);
      EXPECT_LT((t.segment(i).Evaluate(0.0) - w[i]).norm(), 1e-8) << "trial " << trial;
      EXPECT_LT((t.segment(i).Evaluate(t.segment(i).duration()) - w[i + 1]).norm(), 1e-8);
    }
    // Derivatives 1 .. 2r - 2 continuous at the waypoints (C4 for jerk, C6 for snap).
    for (int d = 1; d <= 2 * r - 2; ++d) {
      EXPECT_LT(t.MaxJunctionJump(d), 1e-7 * Scale(t, d)) << "derivative " << d;
    }
    // The highest derivative, 2r - 1, is not continuous in general (the spline's knots).
    for (int d = 1; d < r; ++d) {
      EXPECT_LT(t.Evaluate(0.0, d).norm(), 1e-7 * Scale(t, d));
      EXPECT_LT(t.Evaluate(t.duration(), d).norm(), 1e-7 * Scale(t, d));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllObjectives, WaypointObjectiveTest,
    ::testing::Combine(
        ::testing::Values(WaypointObjective::kMinimumJerk, WaypointObjective::kMinimumSnap),
        ::testing::Values(TimeAllocation::kProportionalToDistance, TimeAllocation::kMinimumCost,
                          TimeAllocation::kMinimumPeakLimitUse)));

TEST(WaypointTrajectoryTest, TwoWaypointsGiveTheClassicQuintic) {
  const Eigen::Vector3d a(1, 2, 3), b(4, -2, 5);
  const double T = 2.5;
  const auto result = WaypointTrajectory({a, b}, T);
  ASSERT_EQ(result.status, Status::kSuccess);
  for (double s = 0.0; s <= 1.0; s += 0.05) {
    const Eigen::Vector3d expected =
        a + (b - a) * (10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5));
    EXPECT_LT((result.trajectory.Evaluate(s * T) - expected).norm(), 1e-9);
  }
}

// The min-jerk spline is the minimiser over all smooth curves through the waypoints with the
// same rest ends: adding any bump that vanishes with its derivatives up to the junction
// order at both ends of a piece (so the waypoints, the ends and the continuity are kept)
// must raise the exact jerk integral (PolynomialSegment::JerkCost, independent of the solver).
TEST(WaypointTrajectoryTest, MinimumJerkBeatsEveryAdmissiblePerturbation) {
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> coefficient(-1.0, 1.0);
  WaypointTrajectoryOptions options;
  options.objective = WaypointObjective::kMinimumJerk;
  options.allocation = TimeAllocation::kProportionalToDistance;
  constexpr int kBumpPower = 5;  // s^5 (1 - s)^5: derivatives 0..4 vanish at both ends
  for (int trial = 0; trial < kTrials; ++trial) {
    const auto w = RandomWaypoints(rng);
    const auto result = WaypointTrajectory(w, 10.0, options);
    ASSERT_EQ(result.status, Status::kSuccess);
    const double base = result.trajectory.JerkCost();
    EXPECT_NEAR(result.cost, base, 1e-8 * base);
    std::uniform_int_distribution<std::size_t> piece(0, result.trajectory.size() - 1);
    const std::size_t i = piece(rng);
    const PolynomialSegment& seg = result.trajectory.segment(i);
    const double T = seg.duration();
    // bump(t) = e * (t/T)^5 (1 - t/T)^5, expanded in t.
    const Eigen::Vector3d e(coefficient(rng), coefficient(rng), coefficient(rng));
    const int degree = std::max(seg.degree(), 2 * kBumpPower);
    Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, degree + 1);
    c.leftCols(seg.degree() + 1) = seg.coefficients();
    for (int k = 0; k <= kBumpPower; ++k) {  // (1 - s)^5 = sum C(5,k) (-s)^k
      const double binomial =
          std::tgamma(kBumpPower + 1) / (std::tgamma(k + 1) * std::tgamma(kBumpPower - k + 1));
      const int power = kBumpPower + k;
      c.col(power) += e * binomial * std::pow(-1.0, k) / std::pow(T, power);
    }
    std::vector<PolynomialSegment> segments = result.trajectory.segments();
    segments[i] = PolynomialSegment(c, T);
    const Trajectory perturbed(segments);
    const double mid = result.trajectory.StartTime(i) + 0.5 * T;  // |bump(T/2)| = |e| / 1024
    EXPECT_NEAR((perturbed.Evaluate(mid) - result.trajectory.Evaluate(mid)).norm(),
                e.norm() / 1024.0, 1e-9);
    EXPECT_GT(perturbed.JerkCost(), base) << "trial " << trial;
  }
}

TEST(WaypointTrajectoryTest, AllocationsLowerTheirObjective) {
  std::mt19937_64 rng(kSeed);
  for (int trial = 0; trial < kPatternSearchTrials; ++trial) {
    const auto w = RandomWaypoints(rng);
    if (w.size() < 3) continue;
    WaypointTrajectoryOptions options;
    options.allocation = TimeAllocation::kProportionalToDistance;
    const auto proportional = WaypointTrajectory(w, 8.0, options);
    options.allocation = TimeAllocation::kMinimumCost;
    const auto min_cost = WaypointTrajectory(w, 8.0, options);
    options.allocation = TimeAllocation::kMinimumPeakLimitUse;
    const auto min_peak = WaypointTrajectory(w, 8.0, options);
    ASSERT_EQ(min_peak.status, Status::kSuccess);
    EXPECT_LE(min_cost.cost, proportional.cost * (1.0 + 1e-12));
    const auto use = [&](const WaypointTrajectoryResult& r) {
      return std::max(r.peak_velocity_mps.maxCoeff() / options.max_velocity_mps,
                      r.peak_acceleration_mps2.maxCoeff() / options.max_acceleration_mps2);
    };
    EXPECT_LE(use(min_peak), use(min_cost) * (1.0 + 1e-12));
    double sum = 0.0;
    for (double d : min_peak.piece_durations_s) sum += d;
    EXPECT_NEAR(sum, 8.0, 1e-9);
  }
}

// Paper sec. 5.3: 11 s from (0,0,1) to (0,66,1) through four waypoints, peaks v_y 9.3 m/s and
// a_x 9.5 m/s^2 "close to the physical limits". Ours must be within the limits (exact
// extrema, by the verifier), close to those peaks, and collision-free in the scene.
TEST(WaypointTrajectoryTest, AggressiveReferenceIsNearTheLimitsAndCollisionFree) {
  const WaypointTrajectoryResult reference = AggressiveReference();
  ASSERT_EQ(reference.status, Status::kSuccess) << reference.message;
  const Trajectory& t = reference.trajectory;
  EXPECT_NEAR(t.duration(), kAggressiveDurationS, 1e-9);
  EXPECT_LT((t.Evaluate(0.0) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-9);
  EXPECT_LT((t.Evaluate(t.duration()) - Eigen::Vector3d(0, 66, 1)).norm(), 1e-9);

  const Scenario scene = GenerateScenario("aggressive");
  VerifyOptions verify;
  const VerifyResult v = VerifyTrajectory(t, BodyShape{}, scene.ground_truth, verify);
  ASSERT_EQ(v.status, Status::kSuccess) << v.message;
  EXPECT_TRUE(v.collision_free);
  EXPECT_GT(v.min_clearance_m, 0.3);  // measured 0.66 m
  EXPECT_TRUE(v.limits_ok) << (v.violations.empty() ? "" : v.violations[0].quantity);
  // Near the limits: per-axis peaks of 9.09 m/s (y) and 9.09 m/s^2 (x) measured.
  EXPECT_GT(reference.peak_velocity_mps.y(), 8.5);
  EXPECT_GT(reference.peak_acceleration_mps2.x(), 8.5);
  EXPECT_GT(v.max_speed_mps, 9.0);
  // The proportional allocation of the same curve breaks the velocity limit: the search
  // over durations is what makes the reference feasible.
  WaypointTrajectoryOptions proportional;
  proportional.allocation = TimeAllocation::kProportionalToDistance;
  const VerifyResult vp = VerifyTrajectory(AggressiveReference(proportional).trajectory,
                                           BodyShape{}, scene.ground_truth, verify);
  EXPECT_FALSE(vp.limits_ok);
}

TEST(WaypointTrajectoryTest, InvalidInputsAreReported) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0);
  EXPECT_EQ(WaypointTrajectory({a}, 1.0).status, Status::kInvalidInput);
  EXPECT_EQ(WaypointTrajectory({a, a}, 1.0).status, Status::kInvalidInput);
  EXPECT_EQ(WaypointTrajectory({a, b}, 0.0).status, Status::kInvalidInput);
  EXPECT_EQ(WaypointTrajectory({a, b}, std::nan("")).status, Status::kInvalidInput);
  EXPECT_EQ(WaypointTrajectory({a, Eigen::Vector3d(std::nan(""), 0, 0)}, 1.0).status,
            Status::kInvalidInput);
  WaypointTrajectoryOptions bad;
  bad.min_duration_fraction = 0.0;
  const auto r = WaypointTrajectory({a, b}, 1.0, bad);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("min_duration_fraction"), std::string::npos);
}

}  // namespace
}  // namespace needle
