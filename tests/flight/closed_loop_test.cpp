// Closed-loop flights of the DF-MPC in the MuJoCo simulator: tracking in free space and on
// the sec. 5.3 reference, contacts found by the engine, the log and its CSV.
#include "needle/flight/closed_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/plan_scenario.hpp"
#include "needle/flight/waypoint_trajectory.hpp"
#include "needle/scenario/generators.hpp"

#include "reference_trajectories.hpp"

namespace needle {
namespace {

using reference::MinimumJerk;

Trajectory Gentle() { return reference::GentleTwoLegs(); }

Scenario FreeSpace() {
  Scenario s;
  s.name = "free";
  s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-20, -20, 0), Eigen::Vector3d(20, 20, 10));
  return s;
}

TEST(ClosedLoopTest, TracksAGentleTrajectoryInFreeSpace) {
  const FlightResult r = FlyScenario(FreeSpace(), Gentle(), 0.0);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_TRUE(r.contact_free());
  EXPECT_EQ(r.obstacle_geoms, 1u);  // the ground plane only
  // Measured: position RMSE 1.5 cm, max 3.8 cm, velocity RMSE 0.03 m/s.
  EXPECT_LT(r.tracking.position_rmse_m, 0.05);
  EXPECT_LT(r.tracking.position_max_m, 0.10);
  EXPECT_LT(r.tracking.velocity_rmse_mps, 0.10);
  EXPECT_LT(r.tracking.final_position_error_m, 0.02);  // settled on the goal
  EXPECT_EQ(r.slack_active_steps, 0u);
  // 7.5 s + 2 s settle at 100 Hz.
  EXPECT_EQ(r.log.size(), 950u);
  EXPECT_NEAR(r.simulated_s, 9.5, 1e-9);
  EXPECT_EQ(r.tracking.samples, 751u);  // t = 0 .. 7.5 s inclusive
}

// Metrics recomputed from the log, independently of ComputeMetrics.
TEST(ClosedLoopTest, MetricsAgreeWithTheLog) {
  const Trajectory reference = Gentle();
  const FlightResult r = FlyScenario(FreeSpace(), reference, 0.0);
  ASSERT_EQ(r.status, Status::kSuccess);
  double sum = 0.0, max = 0.0;
  std::size_t n = 0;
  for (const FlightSample& s : r.log) {
    if (s.time_s > reference.duration() + 1e-9) continue;
    // The logged reference is the trajectory at the log's time.
    EXPECT_LT((s.reference_position_m - reference.Evaluate(s.time_s)).norm(), 1e-9);
    const double e = (s.position_m - s.reference_position_m).norm();
    sum += e * e;
    max = std::max(max, e);
    ++n;
  }
  EXPECT_EQ(n, r.tracking.samples);
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(n)), r.tracking.position_rmse_m, 1e-12);
  EXPECT_DOUBLE_EQ(max, r.tracking.position_max_m);
  EXPECT_LE(r.solve_time.p50_us, r.solve_time.p99_us);
  EXPECT_LE(r.solve_time.p99_us, r.solve_time.max_us);
  EXPECT_GT(r.solve_time.p50_us, 0.0);
}

// Paper sec. 5.3 / Fig. 11: the aggressive reference (peaks ~9 m/s, ~9 m/s^2) flown in the
// aggressive scene. Measured: position RMSE 6.1 cm, max 9.7 cm; velocity RMSE 0.09 m/s;
// acceleration RMSE 0.26 m/s^2; no contact.
TEST(ClosedLoopTest, FliesTheAggressiveReferenceWithoutContact) {
  const WaypointTrajectoryResult reference = AggressiveReference();
  ASSERT_EQ(reference.status, Status::kSuccess);
  const Scenario scene = GenerateScenario("aggressive");
  const FlightResult r = FlyScenario(scene, reference.trajectory, 0.0);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_GT(r.obstacle_geoms, 10u);
  EXPECT_TRUE(r.contact_free()) << "first contact at " << r.first_contact_time_s.value_or(-1);
  EXPECT_LT(r.tracking.position_rmse_m, 0.15);
  EXPECT_LT(r.tracking.position_max_m, 0.30);
  EXPECT_LT(r.tracking.velocity_rmse_mps, 0.30);
  EXPECT_LT(r.tracking.acceleration_rmse_mps2, 0.80);
  EXPECT_LT(r.tracking.final_position_error_m, 0.05);
  EXPECT_EQ(r.qp_timeouts, 0u);
}

// Without the drag feed-forward the unmodelled drag (~2.5 m/s^2 at 9 m/s) costs tracking:
// the assertion that the default is better can fail if the feed-forward is wrong.
TEST(ClosedLoopTest, DragFeedForwardImprovesAggressiveTracking) {
  const Trajectory reference = AggressiveReference().trajectory;
  const Scenario scene = GenerateScenario("aggressive");
  ScenarioFlightOptions without;
  without.flight.drag_feedforward = false;
  const FlightResult a = FlyScenario(scene, reference, 0.0);
  const FlightResult b = FlyScenario(scene, reference, 0.0, without);
  ASSERT_EQ(a.status, Status::kSuccess);
  ASSERT_EQ(b.status, Status::kSuccess);
  EXPECT_LT(a.tracking.position_rmse_m, 0.5 * b.tracking.position_rmse_m);
}

// The acceleration-disturbance observer (FlightOptions::disturbance_observer_time_constant_s)
// removes what the MPC's triple integrator leaves out: on the aggressive reference, in still
// air and in a steady 3 m/s wind, the default (observer on) tracks with less than 0.7 times
// the position RMSE of the observer off (measured: 0.032 vs 0.061 m, 0.090 vs 0.173 m).
TEST(ClosedLoopTest, DisturbanceObserverCutsTrackingErrorInStillAirAndWind) {
  const Trajectory reference = AggressiveReference().trajectory;
  const Scenario scene = GenerateScenario("aggressive");
  for (const double wind_mps : {0.0, 3.0}) {
    ScenarioFlightOptions on, off;
    on.vehicle.wind.mean_mps = off.vehicle.wind.mean_mps = Eigen::Vector3d(wind_mps, 0.0, 0.0);
    off.flight.disturbance_observer_time_constant_s = 0.0;
    const FlightResult a = FlyScenario(scene, reference, 0.0, on);
    const FlightResult b = FlyScenario(scene, reference, 0.0, off);
    ASSERT_EQ(a.status, Status::kSuccess) << a.message;
    ASSERT_EQ(b.status, Status::kSuccess) << b.message;
    EXPECT_TRUE(a.contact_free()) << "wind " << wind_mps;
    EXPECT_LT(a.tracking.position_rmse_m, 0.7 * b.tracking.position_rmse_m) << "wind " << wind_mps;
    EXPECT_LT(a.tracking.position_max_m, 0.7 * b.tracking.position_max_m) << "wind " << wind_mps;
  }
}

// On a vehicle slower and later than the nominal (rotor lag x2, 15 ms of command latency)
// the prediction-referenced observer feeds the lag back until the aggressive flight
// oscillates; the thrust-referenced one sees only what the world adds and tracks it as on the
// nominal vehicle (measured: 0.90 m against 0.048 m RMSE).
TEST(ClosedLoopTest, TheThrustReferencedObserverToleratesASlowerLaterVehicle) {
  const Trajectory reference = AggressiveReference().trajectory;
  const Scenario scene = GenerateScenario("aggressive");
  ScenarioFlightOptions prediction, thrust;
  for (ScenarioFlightOptions* o : {&prediction, &thrust}) {
    o->vehicle.rotor.time_constant_s *= 2.0;
    o->vehicle.command_latency_s = 0.015;
  }
  thrust.flight.disturbance_reference = DisturbanceReference::kCommandedThrust;
  const FlightResult a = FlyScenario(scene, reference, 0.0, thrust);
  const FlightResult b = FlyScenario(scene, reference, 0.0, prediction);
  ASSERT_EQ(a.status, Status::kSuccess) << a.message;
  EXPECT_TRUE(a.contact_free());
  EXPECT_LT(a.tracking.position_rmse_m, 0.1);
  EXPECT_LT(a.tracking.position_rmse_m, 0.25 * b.tracking.position_rmse_m);
}

// The planner's forest plans (guide, corridors, search with bounded acceleration steps,
// refinement) fly closed loop without contact. With the paper's lattice (steps up to 2 a_max,
// `needle bench flight`) seed 5 of these hits a tree and diverges, and 3 and 4 graze one.
TEST(ClosedLoopTest, PlannedForestFliesWithoutContact) {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  // Independent of the machine's speed: a sanitizer build is ~3x slower, and the bounded
  // search hands over to the paper's lattice by its expansion count, not by this budget.
  options.search.time_budget_ms = 60000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    ScenarioParameters p;
    p.seed = seed;
    const testing_support::Planned planned = testing_support::PlanScenario("forest", p, options);
    ASSERT_EQ(planned.plan.status, Status::kSuccess) << "seed " << seed << ": " << planned.plan.message;
    EXPECT_TRUE(planned.verify.ok()) << "seed " << seed;
    const FlightResult f = FlyScenario(planned.scenario, planned.plan.trajectory, planned.plan.start_yaw_rad);
    ASSERT_EQ(f.status, Status::kSuccess) << "seed " << seed << ": " << f.message;
    EXPECT_EQ(f.contact_count, 0u) << "seed " << seed << ", first contact at " << f.first_contact_time_s.value_or(-1.0);
    EXPECT_LT(f.tracking.position_max_m, 0.5) << "seed " << seed;
  }
}

// The narrow passages planned and flown from rest: the 0.50 m and 0.65 m gaps (the body spans
// 0.70 m; through the 0.50 m gap it rolls about 76 deg at 2.5 m/s^2 of thrust) and the 40 and
// 45 deg windows are verified flyable (C2, the yaw within its rate) and flown without contact.
TEST(ClosedLoopTest, PlannedNarrowPassagesFlyWithoutContact) {
  const PlannerOptions options =
      testing_support::WithLoadIndependentGuideAndCorridor(PlannerOptions::ForMethod(PlannerMethod::kNeedle));
  struct Passage {
    const char* scenario;
    double gap_width_m;
    double window_angle_deg;
  };
  for (const Passage& passage : {Passage{"gap", 0.50, 0.0}, Passage{"gap", 0.65, 0.0}, Passage{"window", 0.0, 40.0},
                                 Passage{"window", 0.0, 45.0}}) {
    ScenarioParameters p;
    if (passage.gap_width_m > 0.0) p.gap_width_m = passage.gap_width_m;
    if (passage.window_angle_deg > 0.0) p.window_angle_deg = passage.window_angle_deg;
    const std::string what = std::string(passage.scenario) + " " +
                             std::to_string(passage.gap_width_m > 0.0 ? passage.gap_width_m : passage.window_angle_deg);
    const testing_support::Planned planned = testing_support::PlanScenario(passage.scenario, p, options);
    ASSERT_EQ(planned.plan.status, Status::kSuccess) << what << ": " << planned.plan.message;
    EXPECT_TRUE(planned.verify.ok()) << what << ": " << planned.verify.message;
    EXPECT_TRUE(planned.verify.flyable()) << what << ": " << planned.verify.message;
    const FlightResult f = FlyScenario(planned.scenario, planned.plan.trajectory, planned.plan.start_yaw_rad);
    ASSERT_EQ(f.status, Status::kSuccess) << what << ": " << f.message;
    EXPECT_EQ(f.contact_count, 0u) << what << ", first contact at " << f.first_contact_time_s.value_or(-1.0);
    EXPECT_LT(f.tracking.position_max_m, 0.15) << what;
  }
}

// A reference straight through a wall: the engine reports the hull touching it.
TEST(ClosedLoopTest, DrivingIntoAWallProducesContacts) {
  Scenario s = FreeSpace();
  GroundTruthBox wall;
  wall.center = Eigen::Vector3d(0, 5, 1.5);
  wall.half_extents = Eigen::Vector3d(3, 0.1, 1.5);
  s.ground_truth.boxes.push_back(wall);
  Trajectory through;
  through.Append(MinimumJerk({0, 0, 1}, {0, 10, 1}, 5.0));
  const FlightResult r = FlyScenario(s, through, 0.0);
  EXPECT_FALSE(r.contact_free());
  ASSERT_TRUE(r.first_contact_time_s.has_value());
  // The hull front (0.35 m ahead of the centre) reaches the wall face y = 4.9 when
  // the centre is near y = 4.55, i.e. at t ~ 2.35 s of the quintic; allow for tracking error.
  EXPECT_GT(*r.first_contact_time_s, 1.8);
  EXPECT_LT(*r.first_contact_time_s, 2.8);
  ASSERT_FALSE(r.contacts.empty());
  EXPECT_NEAR(r.contacts.front().position_m.y(), 4.9, 0.2);
  // The same reference beside the wall touches nothing.
  Trajectory beside;
  beside.Append(MinimumJerk({5, 0, 1}, {5, 10, 1}, 5.0));
  EXPECT_TRUE(FlyScenario(s, beside, 0.0).contact_free());
}

// A reference handed over in flight (ReferenceUpdater) is flown from then on, to its end.
TEST(ClosedLoopTest, AnUpdatedReferenceIsFlownToItsEnd) {
  const Trajectory gentle = Gentle();
  const Eigen::Vector3d end = gentle.Evaluate(gentle.duration());
  Trajectory longer = gentle;
  longer.Append(MinimumJerk(end, end + Eigen::Vector3d(2, 0, 0), 3.0));
  bool handed_over = false;
  const ReferenceUpdater update = [&](double t, const State&) -> std::optional<Trajectory> {
    if (t < 2.0 || handed_over) return std::nullopt;
    handed_over = true;
    return longer;
  };
  const FlightResult r = FlyScenario(FreeSpace(), gentle, 0.0, {}, update);
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_NEAR(r.simulated_s, longer.duration() + 2.0, 1e-9);
  EXPECT_LT((r.log.back().reference_position_m - (end + Eigen::Vector3d(2, 0, 0))).norm(), 1e-9);
  EXPECT_LT(r.tracking.final_position_error_m, 0.02);
  EXPECT_EQ(r.tracking.samples, 1051u);  // t = 0 .. 10.5 s: the metrics span the new reference
}

// An update that rewrites the past (here: the whole reference shifted by 1 cm) stops the
// flight with kInvalidInput instead of jumping the controller's reference.
TEST(ClosedLoopTest, AnUpdateThatChangesTheFlownReferenceIsRefused) {
  const Trajectory gentle = Gentle();
  Trajectory shifted;
  for (const PolynomialSegment& s : gentle.segments()) {
    Eigen::Matrix3Xd c = s.coefficients();
    c.col(0) += Eigen::Vector3d(0.01, 0, 0);
    shifted.Append(PolynomialSegment(c, s.duration(), s.type(), s.corridor_index()));
  }
  const ReferenceUpdater update = [&](double t, const State&) -> std::optional<Trajectory> {
    if (t < 1.0) return std::nullopt;
    return shifted;
  };
  const FlightResult r = FlyScenario(FreeSpace(), gentle, 0.0, {}, update);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("does not continue"), std::string::npos) << r.message;
  const ReferenceUpdater empty = [&](double t, const State&) -> std::optional<Trajectory> {
    if (t < 1.0) return std::nullopt;
    return Trajectory();
  };
  const FlightResult e = FlyScenario(FreeSpace(), gentle, 0.0, {}, empty);
  EXPECT_EQ(e.status, Status::kInvalidInput);
  EXPECT_NE(e.message.find("does not continue"), std::string::npos) << e.message;
}

TEST(ClosedLoopTest, CsvHasOneRowPerSampleAndTheDocumentedColumns) {
  const FlightResult r = FlyScenario(FreeSpace(), Gentle(), 0.0);
  const std::string path = std::string(NEEDLE_BINARY_DIR) + "/flight_test_log.csv";
  const WriteFlightCsvResult w = WriteFlightCsv(r, path);
  ASSERT_EQ(w.status, Status::kSuccess) << w.message;
  EXPECT_EQ(w.rows, r.log.size());
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> columns = FlightCsvColumns();
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  EXPECT_EQ(line, header);
  EXPECT_EQ(columns.front(), "t");
  EXPECT_EQ(columns.size(), 33u);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> values;
    while (std::getline(ss, cell, ',')) values.push_back(std::stod(cell));
    ASSERT_EQ(values.size(), columns.size()) << "row " << rows;
    const FlightSample& s = r.log[rows];
    EXPECT_NEAR(values[0], s.time_s, 1e-9);
    EXPECT_NEAR(values[12], s.position_m.y(), 1e-7);  // py
    EXPECT_NEAR(values[20], s.attitude.w(), 1e-7);    // qw
    ++rows;
  }
  EXPECT_EQ(rows, r.log.size());
  EXPECT_EQ(WriteFlightCsv(r, "/nonexistent-dir/x.csv").status, Status::kInvalidInput);
}

// Noise and gusts: seeded, so a flight repeats exactly; and it still tracks.
TEST(ClosedLoopTest, NoisyGustyFlightIsReproducibleAndBounded) {
  ScenarioFlightOptions options;
  options.vehicle.estimate_noise.position_std_m = 0.01;
  options.vehicle.estimate_noise.velocity_std_mps = 0.03;
  options.vehicle.estimate_noise.attitude_std_rad = 0.005;
  options.vehicle.estimate_noise.body_rate_std_radps = 0.02;
  options.vehicle.wind.gust_std_mps = 1.0;
  options.random_seed = 11;
  const FlightResult a = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  const FlightResult b = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  ASSERT_EQ(a.status, Status::kSuccess);
  ASSERT_EQ(a.log.size(), b.log.size());
  for (std::size_t i = 0; i < a.log.size(); ++i) {
    ASSERT_EQ(a.log[i].position_m, b.log[i].position_m) << "sample " << i;
  }
  options.random_seed = 12;
  const FlightResult c = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  EXPECT_NE(a.log.back().position_m, c.log.back().position_m);
  const FlightResult clean = FlyScenario(FreeSpace(), Gentle(), 0.0);
  EXPECT_GT(a.tracking.position_rmse_m, clean.tracking.position_rmse_m);
  EXPECT_LT(a.tracking.position_rmse_m, 0.15);  // measured 5.9 cm (1.5 cm without)
}

TEST(ClosedLoopTest, InvalidOptionsAreReported) {
  ScenarioFlightOptions options;
  options.flight.reference.horizon_steps = 10;  // not the MPC's N
  FlightResult r = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("horizon_steps"), std::string::npos);
  options = {};
  options.flight.control_rate_hz = 300.0;  // does not divide the 1 kHz rate loop
  r = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("control_rate_hz"), std::string::npos);
  options = {};
  options.flight.disturbance_observer_time_constant_s = -0.1;
  r = FlyScenario(FreeSpace(), Gentle(), 0.0, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("disturbance_observer_time_constant_s"), std::string::npos);
  options = {};
  options.flight.control_rate_hz = 50.0;  // does divide it
  EXPECT_EQ(FlyScenario(FreeSpace(), Gentle(), 0.0, options).status, Status::kSuccess);
  EXPECT_EQ(FlyScenario(FreeSpace(), Trajectory{}, 0.0).status, Status::kInvalidInput);
  EXPECT_THROW(FlyTrajectory(nullptr, Gentle(), 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace needle
