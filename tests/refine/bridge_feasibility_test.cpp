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
  ForcedJumpCount count = CountForcedJumps(forced, r.trajectory, r.source_segment, corridor, o);
  EXPECT_EQ(count.discontinuous_runs, 1u);
  EXPECT_EQ(count.forced_runs, 1u);

  const Trajectory shortfall = SandwichedSegment(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d(5, 0, 0), 0.4, Eigen::Vector3d::Zero());
  RefineOptions one = o;
  one.finer_pieces_per_segment = 1;
  r = RefineTrajectory(shortfall, corridor, one);
  ASSERT_EQ(r.stats.runs_fallback, 1u) << r.message;
  count = CountForcedJumps(shortfall, r.trajectory, r.source_segment, corridor, one);
  EXPECT_EQ(count.discontinuous_runs, 1u);
  EXPECT_EQ(count.forced_runs, 0u);
  r = RefineTrajectory(shortfall, corridor, o);  // two pieces: refined, nothing left
  ASSERT_EQ(r.stats.runs_refined, 1u) << r.message;
  count = CountForcedJumps(shortfall, r.trajectory, r.source_segment, corridor, o);
  EXPECT_EQ(count.discontinuous_runs, 0u);
  EXPECT_EQ(count.forced_runs, 0u);
  // The searched trajectory itself: both runs' jumps are counted, only the first is forced.
  EXPECT_EQ(CountForcedJumps(forced, forced, {0, 1, 2}, corridor, o).forced_runs, 1u);
  EXPECT_EQ(CountForcedJumps(shortfall, shortfall, {0, 1, 2}, corridor, o).forced_runs, 0u);
}

// Random jerk-limited profiles (as above) inside two box polytopes, one for each half of the
// duration, each grown by d_safe plus a millimetre around the positions it holds (sampled
// every 0.1 ms: between samples a path within v_max moves less than the millimetre): every
// one lies in its zones with d_safe, so the corridor test must never call one impossible.
TEST(CorridorBridgeFeasibility, NeverExcludesAProfileInsideItsZones) {
  const VehicleLimits limits;
  const double d_safe = 0.3, pad = 1e-3, dt = 1e-4;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), duration(0.2, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 400 && checked < 30; ++trial) {
    const double T = duration(rng);
    const int pieces = 1 + static_cast<int>(rng() % 7);
    std::vector<Eigen::Vector3d> jerks(pieces);
    for (Eigen::Vector3d& j : jerks) j = limits.max_jerk_mps3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    Eigen::Matrix3d from, to, s;
    for (int ax = 0; ax < 3; ++ax) SetAxis(from, ax, Eigen::Vector3d(unit(rng), 5.0 * unit(rng), 5.0 * unit(rng)));
    s = from;
    Eigen::AlignedBox3d first_half, second_half;
    bool within = true;
    const double piece = T / pieces;
    for (int p = 0; p < pieces && within; ++p) {
      for (double t = 0.0; t <= piece && within; t += dt) {
        Eigen::Vector3d pos;
        for (int ax = 0; ax < 3; ++ax) {
          const Eigen::Vector3d x = Integrate(s.row(ax).transpose(), jerks[p](ax), t);
          pos(ax) = x(0);
          const double a_lo = ax == 2 ? VerticalAccelerationFloor(limits) : -limits.max_acceleration_mps2;
          within = within && std::abs(x(1)) <= limits.max_velocity_mps && x(2) <= limits.max_acceleration_mps2 &&
                   x(2) >= a_lo;
        }
        const double global = p * piece + t;
        if (global <= 0.5 * T + dt) first_half.extend(pos);
        if (global >= 0.5 * T - dt) second_half.extend(pos);
      }
      for (int ax = 0; ax < 3; ++ax) SetAxis(s, ax, Integrate(s.row(ax).transpose(), jerks[p](ax), piece));
    }
    if (!within) continue;
    to = s;
    ++checked;
    auto grown = [&](Eigen::AlignedBox3d box) {
      box.min().array() -= d_safe + pad;
      box.max().array() += d_safe + pad;
      return HPolytope::FromBox(box);
    };
    const HPolytope a = grown(first_half), b = grown(second_half);
    const std::vector<PolytopeWindow> windows{{0.0, 0.5 * T, &a}, {0.5 * T, T, &b}};
    const BridgeFeasibilityResult r = CheckCorridorBridgeFeasibility(from, to, T, limits, windows, d_safe);
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    EXPECT_GT(r.corridor_rows, 0u);
    EXPECT_FALSE(r.impossible) << "trial " << trial << ": " << r.message;
  }
  EXPECT_GE(checked, 20);
}

// A slab |y| <= 0.1 (0.4 grown by d_safe 0.3) that the bridge starts in at 3 m/s across it:
// stopping within 0.1 m needs 45 m/s^2, so it must leave the slab. Within the limits alone the
// swing out and back is flown (the limits test cannot exclude it); the corridor test does.
// A wide slab lets it through again.
TEST(CorridorBridgeFeasibility, ExcludesASwingOutOfAThinSlab) {
  const VehicleLimits limits;
  const double d_safe = 0.3, T = 1.0;
  Eigen::Matrix3d from = Eigen::Matrix3d::Zero(), to = Eigen::Matrix3d::Zero();
  from(0, 1) = to(0, 1) = 1.0;
  to(0, 0) = 1.0;
  from(1, 1) = 3.0;
  to(1, 1) = -3.0;
  ASSERT_FALSE(CheckBridgeFeasibility(from, to, T, limits).impossible);
  const HPolytope thin = HPolytope::FromBox({Eigen::Vector3d(-5, -0.4, -5), Eigen::Vector3d(5, 0.4, 5)});
  const BridgeFeasibilityResult r = CheckCorridorBridgeFeasibility(from, to, T, limits, {{0.0, T, &thin}}, d_safe);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_TRUE(r.impossible) << r.message;
  EXPECT_FALSE(r.boundary_outside_zone);
  const HPolytope wide = HPolytope::FromBox({Eigen::Vector3d(-5, -2, -5), Eigen::Vector3d(5, 2, 5)});
  EXPECT_FALSE(CheckCorridorBridgeFeasibility(from, to, T, limits, {{0.0, T, &wide}}, d_safe).impossible);
  // The thin slab over the first 5 ms only: too short a window to force the swing out.
  EXPECT_FALSE(CheckCorridorBridgeFeasibility(from, to, T, limits, {{0.0, 0.005, &thin}}, d_safe).impossible);
  // An end outside its window's polytope is reported as such.
  to(1, 0) = 0.2;
  const BridgeFeasibilityResult outside =
      CheckCorridorBridgeFeasibility(from, to, T, limits, {{0.9, T, &thin}}, d_safe);
  EXPECT_TRUE(outside.impossible);
  EXPECT_TRUE(outside.boundary_outside_zone);
}

TEST(CorridorBridgeFeasibility, InvalidInputIsReportedNotDecided) {
  const VehicleLimits limits;
  const Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  const HPolytope box = HPolytope::FromBox({Eigen::Vector3d(-5, -5, -5), Eigen::Vector3d(5, 5, 5)});
  const std::vector<PolytopeWindow> ok{{0.0, 1.0, &box}};
  EXPECT_EQ(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, ok, 0.3).status, Status::kSuccess);
  EXPECT_FALSE(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, ok, 0.3).impossible);  // hovering
  EXPECT_EQ(CheckCorridorBridgeFeasibility(s, s, 0.0, limits, ok, 0.3).status, Status::kInvalidInput);
  const BridgeFeasibilityResult null_window = CheckCorridorBridgeFeasibility(s, s, 1.0, limits, {{0.0, 1.0, nullptr}}, 0.3);
  EXPECT_EQ(null_window.status, Status::kInvalidInput);
  EXPECT_FALSE(null_window.impossible);
  EXPECT_NE(null_window.message.find("polytope"), std::string::npos);
  EXPECT_EQ(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, {{0.5, 0.2, &box}}, 0.3).status, Status::kInvalidInput);
  EXPECT_EQ(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, ok, -0.1).status, Status::kInvalidInput);
  EXPECT_EQ(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, ok, std::numeric_limits<double>::quiet_NaN()).status,
            Status::kInvalidInput);
  BridgeFeasibilityOptions o;
  o.window_time_slack_s = -1.0;
  EXPECT_NE(CheckCorridorBridgeFeasibility(s, s, 1.0, limits, ok, 0.3, o).message.find("window_time_slack_s"),
            std::string::npos);
}

// The thin slab again, as refinement sees it: a position-only segment of 0.4 s at -10 m/s^2 in
// y between attitude-aware ones at +5, entering it at 2 m/s across a slab polytope that holds
// the searched segment with d_safe and 2 cm to spare. A C2 span must ramp its acceleration
// down from +5 (j_max 60: 1/4 s to -10), so it overshoots the slab; given time (retiming) the
// limits alone let it lose its 4 m/s, the corridor does not at any scale.
TEST(CountForcedJumps, TheCorridorProvesWhatTheLimitsCannot) {
  RefineOptions o;
  const Trajectory searched = refine_test::SandwichedSegment(Eigen::Vector3d(3, 1.5, 0), Eigen::Vector3d(0, 5, 0),
                                                             Eigen::Vector3d(0, -10, 0), 0.4, Eigen::Vector3d(0, 5, 0));
  Corridor corridor = refine_test::RoomyCorridor();
  Eigen::AlignedBox3d slab = refine_test::ExactBounds(searched.segment(1));
  slab.min().array() -= o.d_safe_m + 0.02;
  slab.max().array() += o.d_safe_m + 0.02;
  slab.min().x() = slab.min().z() = -50.0;
  slab.max().x() = slab.max().z() = 50.0;
  corridor.polytopes[1].polytope = HPolytope::FromBox(slab);
  const RefineResult r = RefineTrajectory(searched, corridor, o);
  ASSERT_EQ(r.stats.runs_fallback, 1u) << r.message;
  const ForcedJumpCount count = CountForcedJumps(searched, r.trajectory, r.source_segment, corridor, o);
  EXPECT_EQ(count.discontinuous_runs, 1u);
  EXPECT_EQ(count.forced_runs, 0u);
  EXPECT_EQ(count.forced_with_corridor_runs, 1u);
  EXPECT_EQ(count.boundary_outside_zone_runs, 0u);
  EXPECT_EQ(count.solver_failures, 0u);
}

}  // namespace
}  // namespace needle
