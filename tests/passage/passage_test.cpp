#include "needle/passage/passage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace needle {
namespace {

TEST(PassageOptions, DefaultsAreValid) { EXPECT_EQ(PassageOptions().Validate(), ""); }

TEST(PassageOptions, BadValuesNameTheirField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PassageOptions o;
  o.margin_m = -0.1;
  EXPECT_NE(o.Validate().find("margin_m"), std::string::npos);
  o = PassageOptions();
  o.entry_margin_m = nan;
  EXPECT_NE(o.Validate().find("entry_margin_m"), std::string::npos);
  o = PassageOptions();
  o.min_margin_m = 2.0 * o.margin_m;
  EXPECT_NE(o.Validate().find("min_margin_m"), std::string::npos);
  o = PassageOptions();
  o.speeds_mps = {3.0, nan};
  EXPECT_NE(o.Validate().find("speeds_mps"), std::string::npos);
  o = PassageOptions();
  o.join_tilt_rate_shares = {};
  EXPECT_NE(o.Validate().find("join_tilt_rate_shares"), std::string::npos);
  o.join_tilt_rate_shares = {0.6, 1.2};
  EXPECT_NE(o.Validate().find("join_tilt_rate_shares"), std::string::npos);
}

State RandomState(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<double, 3, 4> draws;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) draws(r, c) = normal(rng);
  }
  State s;
  s.position = 2.0 * draws.col(0);
  s.velocity = 3.0 * draws.col(1);
  s.acceleration = 5.0 * draws.col(2);
  s.jerk = 30.0 * draws.col(3);
  return s;
}

// The two joins are Hermite interpolants: each meets the derivatives it is given at both ends.
TEST(PassageJoins, SepticMatchesPositionToJerkAndQuinticPositionToAcceleration) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> duration(0.05, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const State from = RandomState(rng), to = RandomState(rng);
    const double T = duration(rng);
    const PolynomialSegment septic = MinimumSnapSeptic(from, to, T);
    const PolynomialSegment quintic = MinimumJerkQuintic(from, to, T);
    EXPECT_EQ(septic.degree(), 7);
    EXPECT_DOUBLE_EQ(septic.duration(), T);
    const Eigen::Vector3d* ends[2][4] = {{&from.position, &from.velocity, &from.acceleration, &from.jerk},
                                         {&to.position, &to.velocity, &to.acceleration, &to.jerk}};
    for (int end = 0; end < 2; ++end) {
      const double t = end == 0 ? 0.0 : T;
      for (int d = 0; d <= 3; ++d) {
        const double scale = 1.0 + ends[end][d]->norm();
        EXPECT_LT((septic.Evaluate(t, d) - *ends[end][d]).norm(), 1e-8 * scale) << "septic, d " << d << ", T " << T;
        if (d <= 2) {
          EXPECT_LT((quintic.Evaluate(t, d) - *ends[end][d]).norm(), 1e-8 * scale) << "quintic, d " << d;
        }
      }
    }
  }
}

// Among the polynomials that meet the same ends, the septic has the least snap: adding any
// septic that vanishes to third order at both ends (s^4 (1 - s)^4 per axis) raises it.
TEST(PassageJoins, SepticHasTheLeastSnapOfItsEndConditions) {
  std::mt19937_64 rng(8);
  const State from = RandomState(rng), to = RandomState(rng);
  constexpr double T = 0.4;
  const PolynomialSegment septic = MinimumSnapSeptic(from, to, T);
  auto snap_cost = [&](const Eigen::Matrix3Xd& c) {
    const PolynomialSegment p(c, T);
    double cost = 0.0;
    constexpr int kSteps = 400;
    for (int k = 0; k < kSteps; ++k) cost += p.Evaluate((k + 0.5) * T / kSteps, 4).squaredNorm() * T / kSteps;
    return cost;
  };
  // The bump s^4 (1 - s)^4 = s^4 - 4 s^5 + 6 s^6 - 4 s^7 + s^8, s = t / T, on the x axis.
  const double base = snap_cost(septic.coefficients());
  for (double size : {1e-3, 1e-1, 1.0}) {
    Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 9);
    c.leftCols(8) = septic.coefficients();
    const double bump[9] = {0, 0, 0, 0, 1, -4, 6, -4, 1};
    for (int i = 0; i < 9; ++i) c(0, i) += size * bump[i] / std::pow(T, i);
    EXPECT_GT(snap_cost(c), base) << "bump " << size;
    // Its ends are those of the septic.
    const PolynomialSegment bumped(c, T);
    for (int d = 0; d <= 3; ++d) {
      EXPECT_LT((bumped.Evaluate(T, d) - septic.Evaluate(T, d)).norm(), 1e-6 * (1.0 + septic.Evaluate(T, d).norm()));
    }
  }
}

}  // namespace
}  // namespace needle
