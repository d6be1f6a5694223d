// The full Base-B objective (MINCO + time + sampled whole-body and dynamic penalties, through
// the duration map) against central finite differences in every variable, at random seeded
// points where many penalties are active.
#include "needle/optimize/whole_body_objective.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace needle {
namespace {

constexpr double kStep = 1e-6;
// The objective reaches ~1e7 where the dynamic penalties are active and is strongly curved
// there: a plain central difference has either ~1e-4 relative truncation error (step 1e-5) or
// ~1e-3 absolute rounding error (step 1e-6). The five-point stencil (truncation O(h^4)) at a
// moderate step avoids both.
constexpr double kObjectiveStep = 2e-5;

TEST(DurationMap, IsPositiveMonotoneAndInvertible) {
  double previous = 0.0;
  for (double tau = -20.0; tau <= 20.0; tau += 0.01) {
    const double T = DurationFromTau(tau);
    EXPECT_GT(T, previous);
    previous = T;
    EXPECT_NEAR(TauFromDuration(T), tau, 1e-9 * (1.0 + std::abs(tau)));
    const double fd = (DurationFromTau(tau + kStep) - DurationFromTau(tau - kStep)) / (2 * kStep);
    EXPECT_NEAR(DurationDerivative(tau), fd, 1e-6 * (1.0 + fd));
  }
}

// A corridor of three overlapping 1.0 m (tight for the 0.7 m body) boxes turning in the
// plane, start and goal moving so that the yaw follows the heading almost everywhere.
Corridor TightCorridor() {
  Corridor c;
  const Eigen::Vector3d lo[3] = {{-0.5, -0.5, 0.5}, {0.5, -0.5, 0.5}, {1.2, 0.2, 0.5}};
  const Eigen::Vector3d hi[3] = {{1.3, 0.5, 1.5}, {2.0, 0.6, 1.5}, {2.2, 2.0, 1.5}};
  for (int k = 0; k < 3; ++k) {
    CorridorPolytope p;
    p.polytope = HPolytope::FromBox(Eigen::AlignedBox3d(lo[k], hi[k]));
    p.type = SegmentType::kAttitudeAware;
    c.polytopes.push_back(p);
  }
  return c;
}

TEST(WholeBodyObjective, GradientMatchesFiniteDifferences) {
  const Corridor corridor = TightCorridor();
  State start, goal;
  start.position = {0.0, 0.0, 1.0};
  start.velocity = {1.5, 0.0, 0.0};
  goal.position = {1.7, 1.6, 1.0};
  goal.velocity = {0.0, 1.5, 0.0};
  goal.acceleration = {0.5, 0.0, 0.3};
  VehicleLimits limits;
  limits.max_velocity_mps = 2.5;  // tight, so that the dynamic terms are active too
  limits.max_acceleration_mps2 = 4.0;
  limits.max_jerk_mps3 = 20.0;
  WholeBodyOptimizerOptions options;
  const std::vector<std::size_t> assignment = {0, 0, 1, 2, 2};
  WholeBodyObjective objective(corridor, start, goal, BodyShape(), limits, options, assignment);
  const int n = objective.variables();
  ASSERT_EQ(n, 5 + 3 * 4);
  const Eigen::Vector3d base_waypoints[4] = {{0.6, 0.0, 1.0}, {1.2, 0.0, 1.0}, {1.6, 0.4, 1.0},
                                             {1.7, 1.0, 1.0}};
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> noise(-0.15, 0.15), tau(-0.8, 0.2);
  int with_penalty = 0;
  for (int trial = 0; trial < 25; ++trial) {
    std::vector<double> x(n), g(n);
    for (int i = 0; i < 5; ++i) x[i] = tau(rng);
    for (int w = 0; w < 4; ++w) {
      for (int axis = 0; axis < 3; ++axis) x[5 + 3 * w + axis] = base_waypoints[w](axis) + noise(rng);
    }
    const double f = objective.Evaluate(x.data(), g.data());
    const double smooth_part = objective.minco().JerkCost() +
                               options.time_weight * objective.minco().durations().sum();
    with_penalty += f > smooth_part * (1.0 + 1e-9);
    for (int k = 0; k < n; ++k) {
      auto at = [&](double offset) {
        std::vector<double> shifted = x;
        shifted[k] += offset;
        return objective.Evaluate(shifted.data(), nullptr);
      };
      const double h = kObjectiveStep;
      const double fd = (-at(2 * h) + 8.0 * at(h) - 8.0 * at(-h) + at(-2 * h)) / (12.0 * h);
      EXPECT_NEAR(g[k], fd, 1e-5 * (1.0 + std::abs(fd)))
          << "trial " << trial << " variable " << k;
    }
  }
  EXPECT_GT(with_penalty, 20);  // the penalties are what this test is about
}

// The hierarchical form (whole-body smoothing): centre-checked pieces, vertex-checked pieces
// at a given Hermite yaw and at the heading, and the rate terms.
TEST(WholeBodyObjective, HierarchicalGradientMatchesFiniteDifferences) {
  const Corridor corridor = TightCorridor();
  State start, goal;
  start.position = {0.0, 0.0, 1.0};
  start.velocity = {1.5, 0.0, 0.0};
  goal.position = {1.7, 1.6, 1.0};
  goal.velocity = {0.0, 1.5, 0.0};
  VehicleLimits limits;
  limits.max_velocity_mps = 2.5;
  limits.max_acceleration_mps2 = 4.0;
  limits.max_jerk_mps3 = 20.0;
  limits.max_body_rate_radps = 1.0;  // tight: the rate terms are active
  limits.max_yaw_rate_radps = 0.5;
  WholeBodyOptimizerOptions options;
  std::vector<PieceConstraint> pieces(5);
  pieces[0] = {0, PieceCheck::kCentre, std::nullopt};
  pieces[1] = {0, PieceCheck::kVertices, PieceYaw{0.1, 0.4, 0.3, -0.2}};
  pieces[2] = {1, PieceCheck::kVertices, std::nullopt};
  pieces[3] = {2, PieceCheck::kVertices, PieceYaw{1.2, 0.0, 1.5, 0.8}};
  pieces[4] = {2, PieceCheck::kCentre, std::nullopt};
  WholeBodyObjective objective(corridor, start, goal, BodyShape(), limits, options, pieces, 0.3, true);
  const int n = objective.variables();
  const Eigen::Vector3d base_waypoints[4] = {{0.6, 0.0, 1.0}, {1.2, 0.0, 1.0}, {1.6, 0.4, 1.0},
                                             {1.7, 1.0, 1.0}};
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> noise(-0.15, 0.15), tau(-0.8, 0.2);
  for (int trial = 0; trial < 25; ++trial) {
    std::vector<double> x(n), g(n);
    for (int i = 0; i < 5; ++i) x[i] = tau(rng);
    for (int w = 0; w < 4; ++w) {
      for (int axis = 0; axis < 3; ++axis) x[5 + 3 * w + axis] = base_waypoints[w](axis) + noise(rng);
    }
    objective.Evaluate(x.data(), g.data());
    for (int k = 0; k < n; ++k) {
      auto at = [&](double offset) {
        std::vector<double> shifted = x;
        shifted[k] += offset;
        return objective.Evaluate(shifted.data(), nullptr);
      };
      const double h = kObjectiveStep;
      const double fd = (-at(2 * h) + 8.0 * at(h) - 8.0 * at(-h) + at(-2 * h)) / (12.0 * h);
      EXPECT_NEAR(g[k], fd, 1e-5 * (1.0 + std::abs(fd))) << "trial " << trial << " variable " << k;
    }
  }
}

}  // namespace
}  // namespace needle
