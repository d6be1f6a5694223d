#include "needle/control/reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace needle {
namespace {

constexpr double kPi = std::numbers::pi;

// Cubic Hermite segment from (p0, v0) to (p1, v1) over duration T.
PolynomialSegment Hermite(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0,
                          const Eigen::Vector3d& p1, const Eigen::Vector3d& v1, double T) {
  Eigen::Matrix3Xd c(3, 4);
  c.col(0) = p0;
  c.col(1) = v0;
  c.col(2) = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * T) / (T * T);
  c.col(3) = (2.0 * (p0 - p1) + (v0 + v1) * T) / (T * T * T);
  return PolynomialSegment(c, T);
}

// Counter-clockwise circle of radius r at speed s, `laps` times, as Hermite pieces.
Trajectory Circle(double radius, double speed, double laps, int pieces_per_lap) {
  Trajectory trajectory;
  const int pieces = static_cast<int>(laps * pieces_per_lap);
  const double omega = speed / radius;
  const double piece_angle = 2.0 * kPi / pieces_per_lap;
  const double T = piece_angle / omega;
  auto point = [&](double angle) {
    return Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), 1.0);
  };
  auto velocity = [&](double angle) {
    return Eigen::Vector3d(-speed * std::sin(angle), speed * std::cos(angle), 0.0);
  };
  for (int i = 0; i < pieces; ++i) {
    const double a0 = i * piece_angle;
    const double a1 = (i + 1) * piece_angle;
    trajectory.Append(Hermite(point(a0), velocity(a0), point(a1), velocity(a1), T));
  }
  return trajectory;
}

TEST(ReferenceTest, UnwrapNearStaysWithinPi) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-20.0, 20.0);
  for (int i = 0; i < 1000; ++i) {
    const double a = angle(rng);
    const double ref = angle(rng);
    const double u = UnwrapNear(a, ref);
    EXPECT_LE(std::abs(u - ref), kPi + 1e-12);
    EXPECT_NEAR(std::remainder(u - a, 2.0 * kPi), 0.0, 1e-9);
  }
}

TEST(ReferenceTest, SamplesTheTrajectoryAndHoldsTheEnd) {
  const Trajectory trajectory = Circle(3.0, 3.0, 0.5, 16);
  ReferenceSampler sampler(trajectory);
  const double end = trajectory.duration();
  const double t0 = end - 1.0;  // the horizon (2.4 s) runs past the end
  const auto samples = sampler.Sample(t0, 0.0);
  ASSERT_EQ(samples.size(), 17u);
  int held = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double t = t0 + static_cast<double>(k) * 0.15;
    const State& s = samples[k].state;
    if (t <= end) {
      const State expected = trajectory.StateAt(t);
      EXPECT_LT((s.position - expected.position).norm(), 1e-12);
      EXPECT_LT((s.velocity - expected.velocity).norm(), 1e-12);
      EXPECT_LT((s.acceleration - expected.acceleration).norm(), 1e-12);
      EXPECT_LT((s.jerk - expected.jerk).norm(), 1e-12);
    } else {
      ++held;
      EXPECT_LT((s.position - trajectory.Evaluate(end)).norm(), 1e-12);
      EXPECT_EQ(s.velocity.norm() + s.acceleration.norm() + s.jerk.norm(), 0.0);
      EXPECT_EQ(s.yaw, samples[k - 1].state.yaw);  // the last heading is held
      EXPECT_EQ(samples[k].yaw_rate_radps, 0.0);
    }
  }
  EXPECT_GT(held, 5);
}

TEST(ReferenceTest, YawFollowsHeadingUnwrappedOverSeveralLaps) {
  const double speed = 3.0;
  const double radius = 3.0;
  const Trajectory trajectory = Circle(radius, speed, 2.5, 32);
  ReferenceSampler sampler(trajectory);
  const double omega = speed / radius;
  double anchor = kPi / 2.0;  // heading at the start of a CCW circle from (r, 0)
  double previous_first = anchor;
  for (double t = 0.0; t < trajectory.duration() - 2.5; t += 0.05) {
    const auto samples = sampler.Sample(t, anchor);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double yaw = samples[k].state.yaw;
      // Heading of the tangent, 2 pi periodic.
      const Eigen::Vector3d& v = samples[k].state.velocity;
      EXPECT_NEAR(std::remainder(yaw - std::atan2(v.y(), v.x()), 2.0 * kPi), 0.0, 1e-12);
      if (k > 0) {
        const double step = yaw - samples[k - 1].state.yaw;
        EXPECT_LT(std::abs(step), kPi);
        EXPECT_NEAR(step, omega * 0.15, 0.02);  // continuous: no 2 pi jumps
      }
      EXPECT_NEAR(samples[k].yaw_rate_radps, omega, 0.02);
    }
    if (t > 0.0) {
      EXPECT_NEAR(samples[0].state.yaw - previous_first, omega * 0.05, 0.01);
    }
    previous_first = samples[0].state.yaw;
    anchor = samples[0].state.yaw;  // as a controller would: its current yaw
  }
  EXPECT_GT(anchor, 4.0 * kPi);  // unwrapped through more than two laps
}

TEST(ReferenceTest, UnwrapNearWithAPeriodStaysWithinHalfOfIt) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> angle(-20.0, 20.0);
  for (double period : {kPi, kPi / 2.0}) {
    for (int i = 0; i < 1000; ++i) {
      const double a = angle(rng);
      const double ref = angle(rng);
      const double u = UnwrapNear(a, ref, period);
      EXPECT_LE(std::abs(u - ref), period / 2.0 + 1e-12);
      EXPECT_NEAR(std::remainder(u - a, period), 0.0, 1e-9);
    }
  }
}

// A straight line whose velocity reverses (v_x from -1 to +1 m/s): the heading turns by pi.
// With the cuboid's half-turn symmetry (the default) the yaw holds; without it (2 pi) the
// reference asks for the half turn.
TEST(ReferenceTest, AReversalKeepsTheYawUnderTheBodysHalfTurnSymmetry) {
  Trajectory line;
  line.Append(Hermite(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, 1),
                      Eigen::Vector3d(1, 0, 0), 2.0));
  auto yaw_span = [&](const ReferenceOptions& options) {
    ReferenceSampler sampler(line, options);
    const auto samples = sampler.Sample(0.0, 0.0);
    double lo = samples[0].state.yaw, hi = lo;
    for (const auto& s : samples) {
      if (s.state.velocity.head<2>().norm() < 2.0 * options.min_heading_speed_mps) continue;
      lo = std::min(lo, s.state.yaw);
      hi = std::max(hi, s.state.yaw);
    }
    return hi - lo;
  };
  ReferenceOptions options;
  options.horizon_steps = 13;  // 1.95 s: both sides of the reversal at t = 1 s
  EXPECT_LT(yaw_span(options), 1e-9);
  options.yaw_symmetry_period_rad = 2.0 * kPi;
  EXPECT_NEAR(yaw_span(options), kPi, 1e-9);
}

TEST(ReferenceTest, RejectsBadOptions) {
  ReferenceOptions options;
  options.step_s = 0.0;
  EXPECT_NE(options.Validate(), "");
  EXPECT_THROW(ReferenceSampler(Circle(1.0, 1.0, 1.0, 8), options), std::invalid_argument);
  EXPECT_THROW(ReferenceSampler(Trajectory{}), std::invalid_argument);
  for (double bad : {0.0, 1.0, -kPi, std::nan("")}) {
    options = ReferenceOptions();
    options.yaw_symmetry_period_rad = bad;
    EXPECT_NE(options.Validate().find("yaw_symmetry_period_rad"), std::string::npos) << bad;
  }
  options = ReferenceOptions();
  options.yaw_symmetry_period_rad = kPi / 2.0;  // a square body
  EXPECT_EQ(options.Validate(), "");
}

}  // namespace
}  // namespace needle
