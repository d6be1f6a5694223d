#include "needle/refine/bridge_feasibility.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "needle/refine/refine.hpp"
#include "refine/refine_test_util.hpp"

namespace needle {
namespace {

// (p, v, a) of one axis after `t` of constant jerk j.
Eigen::Vector3d Integrate(const Eigen::Vector3d& s, double j, double t) {
  return {s(0) + s(1) * t + s(2) * t * t / 2.0 + j * t * t * t / 6.0, s(1) + s(2) * t + j * t * t / 2.0,
          s(2) + j * t};
}

// Puts one axis's (p, v, a) in row `axis` of a state.
void SetAxis(Eigen::Matrix3d& state, int axis, const Eigen::Vector3d& s) { state.row(axis) = s.transpose(); }

// Random piecewise-constant jerk profiles that stay within the limits (checked at 0.1 ms):
// every one is a bridge, so the test must never call one impossible (its soundness).
TEST(BridgeFeasibility, NeverExcludesAProfileThatExists) {
  const VehicleLimits limits;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), duration(0.1, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 400 && checked < 60; ++trial) {
    const double T = duration(rng);
    const int pieces = 1 + static_cast<int>(rng() % 7);
    std::vector<double> jerks(pieces);
    for (double& j : jerks) j = limits.max_jerk_mps3 * unit(rng);
    Eigen::Matrix3d from, to;
    bool within = true;
    for (int ax = 0; ax < 3 && within; ++ax) {
      Eigen::Vector3d s(unit(rng), 5.0 * unit(rng), 5.0 * unit(rng));
      SetAxis(from, ax, s);
      const double dt = T / pieces;
      for (int p = 0; p < pieces && within; ++p) {
        for (double t = 0.0; t < dt; t += 1e-4) {
          const Eigen::Vector3d x = Integrate(s, jerks[p], t);
          const double a_lo = ax == 2 ? limits.min_thrust_acc_mps2 - 9.81 : -limits.max_acceleration_mps2;
          within = within && std::abs(x(1)) <= limits.max_velocity_mps && x(2) <= limits.max_acceleration_mps2 &&
                   x(2) >= a_lo;
        }
        s = Integrate(s, jerks[p], dt);
      }
      SetAxis(to, ax, s);
    }
    if (!within) continue;
    ++checked;
    const BridgeFeasibilityResult r = CheckBridgeFeasibility(from, to, T, limits);
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    EXPECT_FALSE(r.impossible) << "trial " << trial << ": " << r.message;
  }
  EXPECT_GE(checked, 40);
}

TEST(BridgeFeasibility, AnAccelerationStepBeyondJerkTimesDurationIsImpossible) {
  const VehicleLimits limits;  // j_max 60: 0.1 s moves a by at most 6 m/s^2
  Eigen::Matrix3d from = Eigen::Matrix3d::Zero(), to = Eigen::Matrix3d::Zero();
  from(1, 1) = to(1, 1) = 2.0;
  to(1, 0) = 0.2;
  to(0, 2) = 7.0;  // x: 0 -> 7 m/s^2
  to(0, 1) = 0.35;
  to(0, 0) = 0.35 * 0.1 / 3.0;
  const BridgeFeasibilityResult r = CheckBridgeFeasibility(from, to, 0.1, limits);
  ASSERT_EQ(r.status, Status::kSuccess);
  EXPECT_TRUE(r.impossible);
  EXPECT_EQ(r.axis, 0);
  // Half the step is within reach along the same kind of ramp.
  to(0, 2) = 3.0;
  to(0, 1) = 0.15;
  to(0, 0) = 0.15 * 0.1 / 3.0;  // the linear ramp's displacement
  EXPECT_FALSE(CheckBridgeFeasibility(from, to, 0.1, limits).impossible);
}

// The velocity screen of refinement (MaxVelocityChange) is exact for the velocity alone:
// beyond it the LP is infeasible too, just inside it a profile exists.
TEST(BridgeFeasibility, AgreesWithTheVelocityScreen) {
  const VehicleLimits limits;
  const double T = 0.5;
  const double reach = MaxVelocityChange(0.0, 0.0, T, limits.max_acceleration_mps2, limits.max_jerk_mps3);
  Eigen::Matrix3d from = Eigen::Matrix3d::Zero(), to = Eigen::Matrix3d::Zero();
  // Just inside: a trapezoid at 0.98 j_max up to 0.97 a_max, held, and back down.
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  const double j = 0.98 * limits.max_jerk_mps3;
  const double ramp = 0.97 * limits.max_acceleration_mps2 / j;
  s = Integrate(s, j, ramp);
  s = Integrate(s, 0.0, T - 2.0 * ramp);
  s = Integrate(s, -j, ramp);
  ASSERT_LT(s(1), reach);
  SetAxis(to, 0, s);
  EXPECT_FALSE(CheckBridgeFeasibility(from, to, T, limits).impossible);
  // Beyond the screen's reach, whatever the displacement.
  to(0, 1) = reach + 0.01;
  for (double dp : {0.0, 0.5, 1.0, 2.0}) {
    to(0, 0) = dp;
    EXPECT_TRUE(CheckBridgeFeasibility(from, to, T, limits).impossible) << dp;
  }
}

// Rest to rest over 0.2 s cannot cover 1 m (j_max 60 m/s^3 allows about 0.015 m): the screen
// on velocity passes this span, the LP does not.
TEST(BridgeFeasibility, CatchesADisplacementTheVelocityScreenLetsThrough) {
  const VehicleLimits limits;
  EXPECT_GE(MaxVelocityChange(0.0, 0.0, 0.2, limits.max_acceleration_mps2, limits.max_jerk_mps3), 0.0);
  Eigen::Matrix3d from = Eigen::Matrix3d::Zero(), to = Eigen::Matrix3d::Zero();
  to(1, 0) = 1.0;
  const BridgeFeasibilityResult r = CheckBridgeFeasibility(from, to, 0.2, limits);
  EXPECT_TRUE(r.impossible);
  EXPECT_EQ(r.axis, 1);
  to(1, 0) = 0.01;  // jerk +-j_max in quarters covers 0.015 m
  EXPECT_FALSE(CheckBridgeFeasibility(from, to, 0.2, limits).impossible);
}

// The z axis keeps a_z above the floor refinement's certificate implies (min thrust 2 m/s^2 at
// the 80 deg tilt limit: a_z >= 2 cos(1.4) - 9.81 = -9.47): holding -9.6 m/s^2 (within
// +-a_max) is a free fall the rotors cannot fly. Holding -9.3 is below min thrust - g (-7.81)
// but flyable tilted (thrust 2 m/s^2 needs |a_xy| = 1.9 at a_z + g = 0.51), so not excluded.
TEST(BridgeFeasibility, HoldsTheMinimumThrustOnTheVerticalAxis) {
  const VehicleLimits limits;
  EXPECT_NEAR(VerticalAccelerationFloor(limits), 2.0 * std::cos(1.4) - 9.81, 1e-12);
  auto holding = [](double a, double T, int axis) {
    Eigen::Matrix3d from = Eigen::Matrix3d::Zero(), to = Eigen::Matrix3d::Zero();
    to(axis, 1) = a * T;
    to(axis, 0) = 0.5 * a * T * T;
    from(axis, 2) = to(axis, 2) = a;
    return std::make_pair(from, to);
  };
  const double T = 1.0;
  const auto [from, to] = holding(-9.6, T, 2);
  const BridgeFeasibilityResult r = CheckBridgeFeasibility(from, to, T, limits);
  EXPECT_TRUE(r.impossible);
  EXPECT_EQ(r.axis, 2);
  const auto [lateral, lateral_to] = holding(-9.6, T, 0);
  EXPECT_FALSE(CheckBridgeFeasibility(lateral, lateral_to, T, limits).impossible);
  const auto [tilted, tilted_to] = holding(-9.3, T, 2);
  EXPECT_FALSE(CheckBridgeFeasibility(tilted, tilted_to, T, limits).impossible);
}

TEST(BridgeFeasibility, InvalidInputIsReportedNotDecided) {
  const VehicleLimits limits;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  EXPECT_EQ(CheckBridgeFeasibility(s, s, 0.0, limits).status, Status::kInvalidInput);
  EXPECT_EQ(CheckBridgeFeasibility(s, s, std::numeric_limits<double>::quiet_NaN(), limits).status, Status::kInvalidInput);
  Eigen::Matrix3d bad = s;
  bad(1, 1) = std::numeric_limits<double>::infinity();
  const BridgeFeasibilityResult r = CheckBridgeFeasibility(bad, s, 1.0, limits);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_FALSE(r.impossible);
  EXPECT_NE(r.message.find("finite"), std::string::npos);
  BridgeFeasibilityOptions o;
  o.cells = 1;
  EXPECT_NE(CheckBridgeFeasibility(s, s, 1.0, limits, o).message.find("cells"), std::string::npos);
  VehicleLimits broken;
  broken.max_jerk_mps3 = -1.0;
  EXPECT_EQ(CheckBridgeFeasibility(s, s, 1.0, broken).status, Status::kInvalidInput);
  EXPECT_EQ(CheckBridgeFeasibility(s, s, 1.0, limits).status, Status::kSuccess);
  EXPECT_FALSE(CheckBridgeFeasibility(s, s, 1.0, limits).impossible);  // hovering in place
}

// A 0.1 s segment at -10 m/s^2 between fixed ones at +10: no acceleration profile from +10
// back to +10 within j_max loses 1 m/s at any scale up to 3, so its jumps are forced. A 0.4 s
// segment at +5 between hovering ones is kept by one quintic per segment (jerk 75 m/s^3) but
// joined by two pieces: its jumps are refinement's shortfall there, not forced.
TEST(CountForcedJumps, TellsForcedJumpsFromRefinementsShortfall) {
  using refine_test::SandwichedSegment;
  const Corridor corridor = refine_test::RoomyCorridor();
  RefineOptions o;
  const Trajectory forced = SandwichedSegment(Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(10, 0, 0),
                                              Eigen::Vector3d(-10, 0, 0), 0.1, Eigen::Vector3d(10, 0, 0));
  RefineResult r = RefineTrajectory(forced, corridor, o);
  ASSERT_EQ(r.stats.runs_fallback, 1u) << r.message;
  ForcedJumpCount count = CountForcedJumps(forced, r.trajectory, r.source_segment, o);
  EXPECT_EQ(count.discontinuous_runs, 1u);
  EXPECT_EQ(count.forced_runs, 1u);

  const Trajectory shortfall = SandwichedSegment(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d(5, 0, 0), 0.4, Eigen::Vector3d::Zero());
  RefineOptions one = o;
  one.finer_pieces_per_segment = 1;
  r = RefineTrajectory(shortfall, corridor, one);
  ASSERT_EQ(r.stats.runs_fallback, 1u) << r.message;
  count = CountForcedJumps(shortfall, r.trajectory, r.source_segment, one);
  EXPECT_EQ(count.discontinuous_runs, 1u);
  EXPECT_EQ(count.forced_runs, 0u);
  r = RefineTrajectory(shortfall, corridor, o);  // two pieces: refined, nothing left
  ASSERT_EQ(r.stats.runs_refined, 1u) << r.message;
  count = CountForcedJumps(shortfall, r.trajectory, r.source_segment, o);
  EXPECT_EQ(count.discontinuous_runs, 0u);
  EXPECT_EQ(count.forced_runs, 0u);
  // The searched trajectory itself: both runs' jumps are counted, only the first is forced.
  EXPECT_EQ(CountForcedJumps(forced, forced, {0, 1, 2}, o).forced_runs, 1u);
  EXPECT_EQ(CountForcedJumps(shortfall, shortfall, {0, 1, 2}, o).forced_runs, 0u);
}

}  // namespace
}  // namespace needle
