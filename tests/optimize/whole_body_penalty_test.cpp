// The whole-body penalties: analytic gradients against central finite differences on random
// seeded states (including tilts near 80 deg and every heading), and the attitude they use is
// the flatness model the verifier uses.
#include "needle/optimize/whole_body_penalty.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "needle/core/body_shape.hpp"
#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"

namespace needle {
namespace {

constexpr int kTrials = 400;
constexpr double kStep = 1e-6;
constexpr double kRelTolerance = 1e-5;

// A random polytope around the origin: a 0.6-1.2 m box plus random faces 0.3-0.8 m away, so
// that the 0.7 m body placed near it has a few vertices outside.
HPolytope RandomPolytope(std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> half(0.3 * scale, 0.6 * scale),
      offset(0.3 * scale, 0.8 * scale), unit(-1.0, 1.0);
  HPolytope P = HPolytope::FromBox(Eigen::AlignedBox3d(
      Eigen::Vector3d(-half(rng), -half(rng), -half(rng)), Eigen::Vector3d(half(rng), half(rng), half(rng))));
  for (int f = 0; f < 4; ++f) {
    Eigen::Vector3d n(unit(rng), unit(rng), unit(rng));
    if (n.norm() < 0.1) n = Eigen::Vector3d::UnitX();
    P.AddHalfspace(n.normalized(), offset(rng));
  }
  return P;
}

struct RandomState {
  Eigen::Vector3d p, v, a, j;
};

// Speeds 0.3-6 m/s in any horizontal direction (the heading yaw is active), accelerations
// with |a_xy| up to 25 m/s^2 and a_z + g down to 1 m/s^2: tilts up to ~87 deg.
RandomState Draw(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), speed(0.3, 6.0), angle(-M_PI, M_PI),
      lateral(0.0, 25.0), vertical(1.0, 20.0);
  RandomState s;
  s.p = 0.3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  const double heading = angle(rng), sp = speed(rng);
  s.v = Eigen::Vector3d(sp * std::cos(heading), sp * std::sin(heading), 2.0 * unit(rng));
  const double dir = angle(rng), mag = lateral(rng);
  s.a = Eigen::Vector3d(mag * std::cos(dir), mag * std::sin(dir), vertical(rng) - kGravity);
  s.j = 80.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  return s;
}

double Total(const HPolytope& P, const BodyShape& body, const RandomState& s,
             const AttitudeModel& att, const DynamicBounds& bounds, FlatStateGradient* g) {
  constexpr double kMargin = 0.02;
  return CorridorVertexPenalty(P, body.vertices(), s.p, s.v, s.a, att, kMargin, g) +
         DynamicLimitPenalty(s.v, s.a, s.j, bounds, g);
}

void ExpectGradientMatches(const HPolytope& P, const BodyShape& body, const RandomState& s,
                           const AttitudeModel& att, const DynamicBounds& bounds, int trial) {
  FlatStateGradient g;
  Total(P, body, s, att, bounds, &g);
  Eigen::Vector3d* fields[4] = {nullptr, nullptr, nullptr, nullptr};
  const Eigen::Vector3d* analytic[4] = {&g.position, &g.velocity, &g.acceleration, &g.jerk};
  for (int which = 0; which < 4; ++which) {
    for (int axis = 0; axis < 3; ++axis) {
      RandomState up = s, down = s;
      fields[0] = &up.p, fields[1] = &up.v, fields[2] = &up.a, fields[3] = &up.j;
      (*fields[which])(axis) += kStep;
      fields[0] = &down.p, fields[1] = &down.v, fields[2] = &down.a, fields[3] = &down.j;
      (*fields[which])(axis) -= kStep;
      const double fd = (Total(P, body, up, att, bounds, nullptr) -
                         Total(P, body, down, att, bounds, nullptr)) /
                        (2.0 * kStep);
      const double an = (*analytic[which])(axis);
      EXPECT_NEAR(an, fd, kRelTolerance * (1.0 + std::abs(fd)))
          << "trial " << trial << " derivative " << which << " axis " << axis;
    }
  }
}

TEST(WholeBodyPenalty, VertexGradientMatchesFiniteDifferences) {
  std::mt19937 rng(21);
  const BodyShape body;
  AttitudeModel att;
  DynamicBounds loose;  // dynamic terms off: only the vertex term is tested here
  loose.max_velocity_mps = loose.max_acceleration_mps2 = loose.max_jerk_mps3 = 1e6;
  loose.min_thrust_acc_mps2 = 0.0;
  loose.max_thrust_acc_mps2 = 1e6;
  loose.max_tilt_rad = M_PI;
  int active = 0, steep = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const HPolytope P = RandomPolytope(rng);
    const RandomState s = Draw(rng);
    FlatStateGradient g;
    active += CorridorVertexPenalty(P, body.vertices(), s.p, s.v, s.a, att, 0.02, &g) > 0.0;
    const Eigen::Vector3d thrust = s.a + kGravity * Eigen::Vector3d::UnitZ();
    steep += std::atan2(thrust.head<2>().norm(), thrust.z()) > 70.0 * M_PI / 180.0;
    ExpectGradientMatches(P, body, s, att, loose, trial);
  }
  // The trials must exercise the penalty, and at large tilt.
  EXPECT_GT(active, kTrials / 2);
  EXPECT_GT(steep, kTrials / 10);
}

TEST(WholeBodyPenalty, DynamicGradientMatchesFiniteDifferences) {
  std::mt19937 rng(22);
  const BodyShape body;
  AttitudeModel att;
  DynamicBounds tight;  // low bounds so that every term is active in some trials
  tight.max_velocity_mps = 3.0;
  tight.max_acceleration_mps2 = 8.0;
  tight.max_jerk_mps3 = 40.0;
  tight.min_thrust_acc_mps2 = 6.0;
  tight.max_thrust_acc_mps2 = 20.0;
  tight.max_tilt_rad = 0.8;
  const HPolytope huge = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-100.0), Eigen::Vector3d::Constant(100.0)));
  for (int trial = 0; trial < kTrials; ++trial) {
    ExpectGradientMatches(huge, body, Draw(rng), att, tight, trial);
  }
}

// The body-rate terms: the tilt rate |omega_xy| and the heading rate beyond their bounds.
TEST(WholeBodyPenalty, RateGradientMatchesFiniteDifferences) {
  std::mt19937 rng(24);
  const BodyShape body;
  AttitudeModel att;
  DynamicBounds rates;
  rates.max_velocity_mps = rates.max_acceleration_mps2 = rates.max_jerk_mps3 = 1e6;
  rates.min_thrust_acc_mps2 = 0.0;
  rates.max_thrust_acc_mps2 = 1e6;
  rates.max_tilt_rad = M_PI;
  rates.max_tilt_rate_radps = 4.0;
  rates.max_heading_rate_radps = 1.0;
  const HPolytope huge = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-100.0), Eigen::Vector3d::Constant(100.0)));
  int active = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const RandomState s = Draw(rng);
    active += DynamicLimitPenalty(s.v, s.a, s.j, rates, nullptr) > 0.0;
    ExpectGradientMatches(huge, body, s, att, rates, trial);
  }
  EXPECT_GT(active, kTrials / 2);
}

TEST(WholeBodyPenalty, CentreGradientMatchesFiniteDifferences) {
  std::mt19937 rng(25);
  int active = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const HPolytope P = RandomPolytope(rng);
    const RandomState s = Draw(rng);
    FlatStateGradient g;
    const double value = CentreClearancePenalty(P, s.p, 0.4, &g);
    active += value > 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d up = s.p, down = s.p;
      up(axis) += kStep;
      down(axis) -= kStep;
      const double fd = (CentreClearancePenalty(P, up, 0.4, nullptr) - CentreClearancePenalty(P, down, 0.4, nullptr)) /
                        (2.0 * kStep);
      EXPECT_NEAR(g.position(axis), fd, kRelTolerance * (1.0 + std::abs(fd))) << "trial " << trial;
    }
  }
  EXPECT_GT(active, kTrials / 2);
}

// Below the heading speed the yaw is the fallback and does not depend on v.
TEST(WholeBodyPenalty, FallbackYawGradientMatchesFiniteDifferences) {
  std::mt19937 rng(23);
  const BodyShape body;
  AttitudeModel att;
  att.fallback_yaw_rad = 0.7;
  DynamicBounds loose;
  loose.max_tilt_rad = M_PI;
  loose.min_thrust_acc_mps2 = 0.0;
  for (int trial = 0; trial < kTrials / 4; ++trial) {
    RandomState s = Draw(rng);
    s.v.head<2>() *= 0.05 / std::max(s.v.head<2>().norm(), 1e-9);  // 5 cm/s
    ExpectGradientMatches(RandomPolytope(rng), body, s, att, loose, trial);
  }
}

// The penalty (margin 0) is positive exactly when some vertex of the verifier's pose model,
// AttitudeFromFlatOutput(a, YawFollowingHeading(v, a, fallback).yaw), is outside.
TEST(WholeBodyPenalty, UsesTheVerifiersAttitudeModel) {
  std::mt19937 rng(24);
  const BodyShape body;
  AttitudeModel att;
  att.fallback_yaw_rad = 1.2;
  int outside = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const HPolytope P = RandomPolytope(rng, 1.6);  // roomier: about half the poses fit
    const RandomState s = Draw(rng);
    const double yaw = YawFollowingHeading(s.v, s.a, att.fallback_yaw_rad).yaw;
    const Eigen::Matrix3d R = *AttitudeFromFlatOutput(s.a, yaw);
    bool any_outside = false;
    for (const auto& q : body.vertices()) any_outside |= !P.Contains(R * q + s.p);
    outside += any_outside;
    EXPECT_EQ(CorridorVertexPenalty(P, body.vertices(), s.p, s.v, s.a, att, 0.0, nullptr) > 0.0,
              any_outside)
        << trial;
  }
  EXPECT_GT(outside, 0);
  EXPECT_LT(outside, kTrials);
}

}  // namespace
}  // namespace needle
