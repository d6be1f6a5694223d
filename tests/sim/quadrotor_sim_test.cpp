// Validation of the simulator against physics with known answers: hover, free fall, the
// rotor lag, step-size convergence, open-loop flat-input replay, contacts, latency, noise.
#include "needle/sim/quadrotor_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "needle/sim/flat_input_replay.hpp"
#include "sim/sim_test_util.hpp"

namespace needle {
namespace {

constexpr double kControlPeriodS = 0.01;  // the outer controller at 100 Hz

VehicleParams NoDrag() {
  VehicleParams p;
  p.aero.rotor_drag_horizontal_nspm = 0.0;
  p.aero.rotor_drag_vertical_nspm = 0.0;
  p.aero.body_drag_ns2pm2 = 0.0;
  return p;
}

std::shared_ptr<const SimModel> Model(const VehicleParams& vehicle, const SimObstacles& obstacles = {},
                                      const SimOptions& options = {}) {
  SimModelResult built = BuildSimModel(vehicle, obstacles, options);
  EXPECT_EQ(built.status, Status::kSuccess) << built.message;
  return built.model;
}

State Hovering(const Eigen::Vector3d& position, double yaw = 0.0) {
  State s;
  s.position = position;
  s.yaw = yaw;
  return s;
}

// Open-loop replay at 100 Hz from the reference's own start state; max position error.
double ReplayError(QuadrotorSim& sim, const FlatInputReplay& replay, double duration_s,
                   std::vector<Eigen::Vector3d>* positions = nullptr) {
  sim.Reset(replay.TrimStateAt(0.0), replay.YawRateAt(0.0));
  double worst = 0.0;
  const int steps = static_cast<int>(std::lround(duration_s / kControlPeriodS));
  for (int k = 0; k < steps; ++k) {
    sim.Step(replay.CommandAt(sim.time()), kControlPeriodS);
    const double e = (sim.state().position_m - replay.ReferenceAt(sim.time()).position).norm();
    worst = std::max(worst, e);
    if (positions) positions->push_back(sim.state().position_m);
  }
  return worst;
}

TEST(QuadrotorSim, HoverHoldsAtTheComputedThrust) {
  for (const double yaw : {0.0, 1.0, -2.5}) {
    QuadrotorSim sim(Model(VehicleParams{}));
    const Eigen::Vector3d start(1.0, -2.0, 3.0);
    sim.Reset(Hovering(start, yaw));
    for (int k = 0; k < 500; ++k) sim.Step(BodyRateCommand{kGravity, Eigen::Vector3d::Zero()}, 0.01);
    EXPECT_NEAR(sim.time(), 5.0, 1e-12);
    EXPECT_LT((sim.state().position_m - start).norm(), 0.01);
    EXPECT_LT((sim.state().position_m - start).norm(), 1e-6);  // in fact exact to round-off
    EXPECT_LT(sim.state().acceleration_mps2.norm(), 1e-6);
    EXPECT_NEAR(sim.state().yaw(), yaw, 1e-6);
    const double hover = VehicleParams{}.HoverRotorSpeedRadps();
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(sim.state().rotor_speeds_radps(i), hover, 1e-6);
    EXPECT_EQ(sim.result().contact_count, 0u);
  }
}

TEST(QuadrotorSim, RotorStepReaches63PercentAtTheTimeConstant) {
  for (const double tau : {0.02, 0.03, 0.05}) {
    VehicleParams p = NoDrag();
    p.rotor.time_constant_s = tau;
    QuadrotorSim sim(Model(p));
    sim.Reset(Hovering({0, 0, 0}));
    const double w0 = p.HoverRotorSpeedRadps();
    const double c = 1.8 * kGravity;
    const double w_final = std::sqrt(p.mass_kg * c / (4 * p.rotor.thrust_coefficient_n_per_radps2));
    sim.Issue(BodyRateCommand{c, Eigen::Vector3d::Zero()});
    sim.StepTo(0.5 * tau);
    const double half = (sim.state().rotor_speeds_radps(0) - w0) / (w_final - w0);
    EXPECT_NEAR(half, 1.0 - std::exp(-0.5), 0.05 * (1.0 - std::exp(-0.5)));
    sim.StepTo(tau);
    for (int i = 0; i < 4; ++i) {
      const double fraction = (sim.state().rotor_speeds_radps(i) - w0) / (w_final - w0);
      EXPECT_NEAR(fraction, 1.0 - std::exp(-1.0), 0.05 * (1.0 - std::exp(-1.0)));
    }
    // Long after the step: the commanded thrust, and the accelerometer sees it.
    sim.StepTo(20 * tau);
    EXPECT_NEAR(sim.state().rotor_speeds_radps(0), w_final, 1e-3 * w_final);
    EXPECT_NEAR(sim.state().acceleration_mps2.z(), c - kGravity, 1e-3 * c);
  }
}

TEST(QuadrotorSim, FullThrottleGivesTheThrustToWeight) {
  // A command beyond the rotors' range saturates them at max speed: the vertical
  // acceleration is then (T/W - 1) g, about 2 g for the default vehicle.
  const VehicleParams p = NoDrag();
  QuadrotorSim sim(Model(p));
  sim.Reset(Hovering({0, 0, 0}));
  sim.Step(BodyRateCommand{50.0, Eigen::Vector3d::Zero()}, 0.5);
  EXPECT_NEAR(sim.state().acceleration_mps2.z(), (p.ThrustToWeight() - 1.0) * kGravity, 1e-3);
  EXPECT_NEAR(sim.state().rotor_speeds_radps.minCoeff(), p.rotor.max_speed_radps, 1e-3);
  EXPECT_GT(sim.result().collective_shifted_ticks, 400);
  EXPECT_EQ(sim.result().roll_pitch_reduced_ticks, 0);
}

TEST(QuadrotorSim, FreeFallMatchesGravity) {
  QuadrotorSim sim(Model(NoDrag()));
  State falling = Hovering({0, 0, 10});
  falling.acceleration = Eigen::Vector3d(0, 0, -kGravity);  // zero thrust from the start
  falling.velocity = Eigen::Vector3d(0.5, -0.2, 0);
  sim.Reset(falling);
  EXPECT_EQ(sim.state().rotor_thrusts_n.norm(), 0.0);
  for (int k = 0; k < 100; ++k) sim.Step(BodyRateCommand{0.0, Eigen::Vector3d::Zero()}, 0.01);
  const double t = 1.0;
  const Eigen::Vector3d expected(0.5 * t, -0.2 * t, 10.0 - 0.5 * kGravity * t * t);
  EXPECT_LT((sim.state().position_m - expected).norm(), 1e-3);
  EXPECT_LT((sim.state().position_m - expected).norm(), 1e-9);  // RK4 is exact for a parabola
  EXPECT_NEAR(sim.state().velocity_mps.z(), -kGravity * t, 1e-9);
  EXPECT_NEAR(sim.state().acceleration_mps2.z(), -kGravity, 1e-9);
}

TEST(QuadrotorSim, DragSlowsAFreeFall) {
  // The same fall with drag on: lower speed than g t, and the air-relative drag of a wind
  // pushes the vehicle downwind.
  VehicleParams p;
  p.wind.mean_mps = Eigen::Vector3d(3.0, 0, 0);
  QuadrotorSim sim(Model(p));
  State falling = Hovering({0, 0, 10});
  falling.acceleration = Eigen::Vector3d(0, 0, -kGravity);
  sim.Reset(falling);
  for (int k = 0; k < 100; ++k) sim.Step(BodyRateCommand{0.0, Eigen::Vector3d::Zero()}, 0.01);
  EXPECT_GT(sim.state().velocity_mps.z(), -kGravity + 0.05);
  EXPECT_GT(sim.state().velocity_mps.x(), 0.1);
}

TEST(QuadrotorSim, HalvingThePhysicsStepChangesA5sFlightByUnderOneMillimetre) {
  const VehicleParams vehicle;
  const FlatInputReplay replay(test::Circle(2.0, 2.0, 1.0, 5.0),
                               FlatInputReplayOptions::FromVehicle(vehicle));
  SimOptions coarse, fine;
  coarse.physics_step_s = 1e-3;
  fine.physics_step_s = 0.5e-3;
  QuadrotorSim a(Model(vehicle, {}, coarse)), b(Model(vehicle, {}, fine));
  std::vector<Eigen::Vector3d> pa, pb;
  ReplayError(a, replay, 5.0, &pa);
  ReplayError(b, replay, 5.0, &pb);
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < pa.size(); ++k) worst = std::max(worst, (pa[k] - pb[k]).norm());
  EXPECT_LT(worst, 1e-3);
  RecordProperty("max_difference_m", std::to_string(worst));
  // The flight really moved (not a trivial hover).
  EXPECT_GT((pa.back() - pa.front()).norm(), 1.0);
}

TEST(QuadrotorSim, OpenLoopFlatReplayOfASlowCircleStaysClose) {
  // 1 m/s on a 1.5 m circle, yaw following the heading, with the default (dragged) vehicle
  // and the drag fed forward: only the rate loop's own feedback, no position feedback.
  const VehicleParams vehicle;
  FlatInputReplayOptions options = FlatInputReplayOptions::FromVehicle(vehicle);
  const FlatInputReplay replay(test::Circle(1.5, 1.0, 1.0, 3.5), options);
  QuadrotorSim sim(Model(vehicle));
  const double error = ReplayError(sim, replay, 3.0);
  EXPECT_LT(error, 0.05);  // measured 0.020 m
  RecordProperty("max_error_m", std::to_string(error));
  // Without the drag feed-forward the same replay drifts much further: the test can fail.
  options.rotor_drag_per_s = 0.0;
  options.body_drag_per_m = 0.0;
  const double uncompensated = ReplayError(sim, FlatInputReplay(replay.trajectory(), options), 3.0);
  EXPECT_GT(uncompensated, 10 * error);
  // And a drag-free vehicle replays the circle exactly (steady state of the rate loop).
  QuadrotorSim ideal(Model(NoDrag()));
  EXPECT_LT(ReplayError(ideal, FlatInputReplay(replay.trajectory(), options), 3.0), 1e-3);
}

TEST(QuadrotorSim, OpenLoopFlatReplayOfARestToRestMoveStaysClose) {
  // A C3 rest-to-rest move of (3, 1, 0.5) m in 3 s (peak 2.3 m/s, 2.7 m/s^2): the transients
  // pass through the rotor lag and the first-order rate loop.
  const double T = 3.0;
  const Eigen::Vector3d delta(3.0, 1.0, 0.5);
  const double smoothstep[8] = {0, 0, 0, 0, 35, -84, 70, -20};  // septic, C3 at both ends
  Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 8);
  c.col(0) = Eigen::Vector3d(0, 0, 1);
  for (int k = 4; k < 8; ++k) c.col(k) = delta * smoothstep[k] / std::pow(T, k);
  const VehicleParams vehicle;
  FlatInputReplayOptions options = FlatInputReplayOptions::FromVehicle(vehicle);
  options.fallback_yaw_rad = std::atan2(delta.y(), delta.x());  // heading of the move
  const FlatInputReplay replay(Trajectory({PolynomialSegment(c, T)}), options);
  QuadrotorSim sim(Model(vehicle));
  const double error = ReplayError(sim, replay, T);
  EXPECT_LT(error, 0.2);  // measured 0.12 m
  RecordProperty("max_error_m", std::to_string(error));
}

TEST(QuadrotorSim, FlightIntoAWallRegistersContactAtTheRightTime) {
  // Wall face at x = 2; hull half-length 0.35; cruise at 1 m/s: touch at t = 1.65 s.
  SimObstacles obstacles;
  GroundTruthBox wall;
  wall.center = Eigen::Vector3d(2.5, 0, 1);
  wall.half_extents = Eigen::Vector3d(0.5, 5, 5);
  obstacles.ground_truth.boxes.push_back(wall);
  GroundTruthCylinder pole;  // off the flight path: never touched
  pole.center_xy = Eigen::Vector2d(0, 3);
  pole.radius = 0.2;
  pole.height = 3;
  obstacles.ground_truth.cylinders.push_back(pole);
  QuadrotorSim sim(Model(NoDrag(), obstacles));
  State cruise = Hovering({0, 0, 1});
  cruise.velocity = Eigen::Vector3d(1, 0, 0);
  sim.Reset(cruise);
  for (int k = 0; k < 160; ++k) {
    sim.Step(BodyRateCommand{}, 0.01);
    ASSERT_EQ(sim.result().contact_count, 0u) << "at t = " << sim.time();
  }
  for (int k = 0; k < 40; ++k) sim.Step(BodyRateCommand{}, 0.01);
  const SimResult result = sim.result();
  ASSERT_GE(result.contact_count, 1u);
  ASSERT_TRUE(result.first_contact_time_s.has_value());
  EXPECT_NEAR(*result.first_contact_time_s, 1.65, 2e-3);
  ASSERT_FALSE(sim.contacts().empty());
  const ContactEvent& first = sim.contacts().front();
  EXPECT_EQ(first.obstacle.kind, ObstacleKind::kBox);
  EXPECT_EQ(first.obstacle.index, 0u);
  EXPECT_NEAR(std::abs(first.normal.x()), 1.0, 1e-6);
  EXPECT_NEAR(first.position_m.x(), 2.0, 0.01);
  // The engine stops the body at the wall: it never passes through.
  EXPECT_LT(sim.state().position_m.x(), 2.0 - 0.35 + 0.02);
}

TEST(QuadrotorSim, RotatedBoxesAndCylindersCollideWhereTheyAre) {
  // A thin slab rotated 90 deg about z: long along x after rotation, so it blocks a flight
  // along y at y = 2; unrotated it would be far from the path.
  SimObstacles obstacles;
  GroundTruthBox slab;
  slab.center = Eigen::Vector3d(0, 2.1, 1);
  slab.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // The rotation maps box x -> world y and box y -> world -x: thin along world y, 6 m long
  // along world x (unrotated it would lie along the flight path and hold the start).
  slab.half_extents = Eigen::Vector3d(0.1, 3.0, 3.0);
  obstacles.ground_truth.boxes.push_back(slab);
  GroundTruthCylinder pole;
  pole.center_xy = Eigen::Vector2d(-3.0, 0.0);
  pole.radius = 0.25;
  pole.base_z = 0.0;
  pole.height = 2.0;
  obstacles.ground_truth.cylinders.push_back(pole);
  {
    QuadrotorSim sim(Model(NoDrag(), obstacles));
    State cruise = Hovering({0, 0, 1});
    cruise.velocity = Eigen::Vector3d(0, 1, 0);
    sim.Reset(cruise);
    sim.StepTo(3.0);
    ASSERT_TRUE(sim.result().first_contact_time_s.has_value());
    // Slab face at y = 2.0, hull half-width 0.35: touch at 1.65 s.
    EXPECT_NEAR(*sim.result().first_contact_time_s, 1.65, 2e-3);
    EXPECT_EQ(sim.contacts().front().obstacle.kind, ObstacleKind::kBox);
  }
  {
    QuadrotorSim sim(Model(NoDrag(), obstacles));
    State cruise = Hovering({0, 0, 1});
    cruise.velocity = Eigen::Vector3d(-1, 0, 0);
    sim.Reset(cruise);
    sim.StepTo(3.0);
    ASSERT_TRUE(sim.result().first_contact_time_s.has_value());
    // Pole surface at x = -2.75, hull front at x - 0.35: touch at 2.4 s.
    EXPECT_NEAR(*sim.result().first_contact_time_s, 2.4, 2e-3);
    EXPECT_EQ(sim.contacts().front().obstacle.kind, ObstacleKind::kCylinder);
  }
  {
    // Above the 2 m pole: no contact.
    QuadrotorSim sim(Model(NoDrag(), obstacles));
    State cruise = Hovering({0, 0, 2.2});
    cruise.velocity = Eigen::Vector3d(-1, 0, 0);
    sim.Reset(cruise);
    sim.StepTo(5.0);
    EXPECT_EQ(sim.result().contact_count, 0u);
  }
}

TEST(QuadrotorSim, GroundContactOfAFreeFall) {
  SimOptions options;
  options.ground_z_m = 0.0;
  QuadrotorSim sim(Model(NoDrag(), {}, options));
  State falling = Hovering({0, 0, 1});
  falling.acceleration = Eigen::Vector3d(0, 0, -kGravity);
  sim.Reset(falling);
  sim.StepTo(1.0);
  ASSERT_TRUE(sim.result().first_contact_time_s.has_value());
  EXPECT_NEAR(*sim.result().first_contact_time_s, std::sqrt(2 * (1.0 - 0.075) / kGravity), 2e-3);
  EXPECT_EQ(sim.contacts().front().obstacle.kind, ObstacleKind::kGround);
  EXPECT_GT(sim.state().position_m.z(), 0.075 - 0.02);  // resting on the ground, not through it
}

TEST(QuadrotorSim, CommandLatencyDelaysTheResponse) {
  for (const double latency : {0.0, 0.02, 0.05}) {
    VehicleParams p = NoDrag();
    p.command_latency_s = latency;
    QuadrotorSim sim(Model(p));
    sim.Reset(Hovering({0, 0, 1}));
    const double w0 = p.HoverRotorSpeedRadps();
    sim.Issue(BodyRateCommand{1.5 * kGravity, Eigen::Vector3d::Zero()});
    if (latency > 0.0) {
      sim.StepTo(latency - 0.002);
      EXPECT_NEAR(sim.state().rotor_speeds_radps(0), w0, 1e-9);
    }
    sim.StepTo(latency + 0.005);
    EXPECT_GT(sim.state().rotor_speeds_radps(0), w0 + 1.0);
  }
}

TEST(QuadrotorSim, RateLoopTracksACommandedRate) {
  // Roll, pitch and yaw rate steps at hover thrust: the rate loop settles on the command.
  for (int axis = 0; axis < 3; ++axis) {
    QuadrotorSim sim(Model(NoDrag()));
    sim.Reset(Hovering({0, 0, 10}));
    Eigen::Vector3d rates = Eigen::Vector3d::Zero();
    rates(axis) = 0.5;
    sim.Step(BodyRateCommand{kGravity, rates}, 0.4);
    EXPECT_NEAR(sim.state().body_rates_radps(axis), 0.5, 0.02) << axis;
    EXPECT_LT((sim.state().body_rates_radps - rates).norm(), 0.03) << axis;
  }
}

TEST(QuadrotorSim, NoiseAndWindAreSeededAndShaped) {
  VehicleParams p;
  p.estimate_noise.position_std_m = 0.05;
  p.estimate_noise.velocity_std_mps = 0.1;
  p.estimate_noise.attitude_std_rad = 0.01;
  p.estimate_noise.body_rate_std_radps = 0.02;
  p.wind.gust_std_mps = 1.0;
  p.wind.gust_time_constant_s = 0.05;
  SimOptions same_seed, other_seed;
  other_seed.random_seed = 2;
  QuadrotorSim a(Model(p, {}, same_seed)), b(Model(p, {}, same_seed)), c(Model(p, {}, other_seed));
  double sum_sq = 0.0, gust_sq = 0.0;
  const int steps = 1000;
  for (QuadrotorSim* sim : {&a, &b, &c}) sim->Reset(Hovering({0, 0, 5}));
  for (int k = 0; k < steps; ++k) {
    for (QuadrotorSim* sim : {&a, &b, &c}) sim->Step(BodyRateCommand{}, 0.01);
    EXPECT_EQ(a.estimate().position_m, b.estimate().position_m);
    EXPECT_EQ(a.state().wind_mps, b.state().wind_mps);
    sum_sq += (a.estimate().position_m - a.state().position_m).squaredNorm();
    gust_sq += a.state().wind_mps.squaredNorm();
  }
  EXPECT_NE(a.state().position_m, c.state().position_m);
  // Sample variances near the configured ones (3 axes, 1000 samples; loose bounds).
  EXPECT_NEAR(std::sqrt(sum_sq / (3 * steps)), 0.05, 0.005);
  EXPECT_NEAR(std::sqrt(gust_sq / (3 * steps)), 1.0, 0.15);
  // The truth is unaffected by the estimate's position noise but moved by the gusts.
  EXPECT_GT((a.state().position_m - Eigen::Vector3d(0, 0, 5)).norm(), 0.01);
}

// The estimate's acceleration is the accelerometer in the estimated attitude: exact without
// noise, and off by about the configured accelerometer noise with it.
TEST(QuadrotorSim, EstimatedAccelerationIsTheNoisyAccelerometer) {
  VehicleParams p;
  QuadrotorSim clean(Model(p));
  p.estimate_noise.accelerometer_std_mps2 = 0.2;
  QuadrotorSim noisy(Model(p));
  double sum_sq = 0.0;
  const int steps = 500;
  for (QuadrotorSim* sim : {&clean, &noisy}) sim->Reset(Hovering({0, 0, 5}));
  for (int k = 0; k < steps; ++k) {
    for (QuadrotorSim* sim : {&clean, &noisy}) {
      sim->Step(BodyRateCommand{kGravity, Eigen::Vector3d::Zero()}, 0.01);
    }
    EXPECT_EQ(clean.estimate().acceleration_mps2, clean.state().acceleration_mps2);
    sum_sq += (noisy.estimate().acceleration_mps2 - noisy.state().acceleration_mps2).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum_sq / (3 * steps)), 0.2, 0.02);
}

TEST(QuadrotorSim, ResetReproducesARun) {
  const VehicleParams vehicle;
  const FlatInputReplay replay(test::Circle(2.0, 1.5, 1.0, 2.0),
                               FlatInputReplayOptions::FromVehicle(vehicle));
  QuadrotorSim sim(Model(vehicle));
  std::vector<Eigen::Vector3d> first, second;
  ReplayError(sim, replay, 2.0, &first);
  ReplayError(sim, replay, 2.0, &second);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k) EXPECT_EQ(first[k], second[k]);
}

TEST(QuadrotorSim, ResetStartsInTrimOnAMovingReference) {
  // Starting mid-circle with the flat state and rates: the first 0.2 s follow the reference.
  const VehicleParams vehicle = NoDrag();
  const FlatInputReplay replay(test::Circle(1.0, 1.0, 1.0, 1.0));
  QuadrotorSim sim(Model(vehicle));
  EXPECT_LT(ReplayError(sim, replay, 0.2), 5e-3);
  const FlatState flat = ComputeFlatState(
      {replay.ReferenceAt(0).acceleration, replay.ReferenceAt(0).jerk, replay.ReferenceAt(0).yaw,
       replay.YawRateAt(0)});
  sim.Reset(replay.ReferenceAt(0.0), replay.YawRateAt(0.0));
  EXPECT_LT((sim.state().rotation() - flat.rotation).norm(), 1e-9);
  EXPECT_LT((sim.state().body_rates_radps - flat.body_rates).norm(), 1e-9);
}

TEST(QuadrotorSim, PreconditionsThrow) {
  EXPECT_THROW(QuadrotorSim(nullptr), std::invalid_argument);
  QuadrotorSim sim(Model(VehicleParams{}));
  State too_fast = Hovering({0, 0, 0});
  too_fast.acceleration = Eigen::Vector3d(0, 0, 40.0);
  EXPECT_THROW(sim.Reset(too_fast), std::invalid_argument);
  State bad = Hovering({0, 0, 0});
  bad.position.x() = std::nan("");
  EXPECT_THROW(sim.Reset(bad), std::invalid_argument);
  EXPECT_THROW(sim.Step(BodyRateCommand{}, -1.0), std::invalid_argument);
  EXPECT_THROW(sim.Issue(BodyRateCommand{std::nan(""), Eigen::Vector3d::Zero()}),
               std::invalid_argument);
}

TEST(BuildSimModel, InvalidInputsAreReportedAsValues) {
  SimOptions options;
  options.physics_step_s = 0.0007;  // does not divide the 1 ms rate-loop period
  SimModelResult r = BuildSimModel(VehicleParams{}, {}, options);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("physics_step_s"), std::string::npos);
  EXPECT_EQ(r.model, nullptr);
  VehicleParams heavy;
  heavy.mass_kg = -1.0;
  r = BuildSimModel(heavy, {}, {});
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("mass_kg"), std::string::npos);
  options = {};
  options.ground_z_m = std::numeric_limits<double>::infinity();
  r = BuildSimModel(VehicleParams{}, {}, options);
  EXPECT_NE(r.message.find("ground_z_m"), std::string::npos);
}

TEST(ObstaclesFromScenario, VoxelCullingKeepsExactlyTheVoxelsNearThePath) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int trial = 0; trial < 20; ++trial) {
    Scenario scenario;
    scenario.resolution_m = 0.1;
    for (int i = 0; i < 2000; ++i) scenario.cloud.emplace_back(u(rng), u(rng), 0.3 * u(rng));
    std::vector<Eigen::Vector3d> path;
    for (int i = 0; i < 30; ++i) path.emplace_back(u(rng), u(rng), 0.0);
    const double reach = 0.8;
    const SimObstacles kept = ObstaclesFromScenario(scenario, path, reach);
    std::size_t expected = 0;
    for (const Eigen::Vector3d& v : scenario.cloud) {
      bool near = false;
      for (const Eigen::Vector3d& p : path) near = near || (p - v).norm() <= reach;
      expected += near ? 1 : 0;
    }
    EXPECT_EQ(kept.voxel_centers.size(), expected);
    EXPECT_EQ(kept.voxels_culled, scenario.cloud.size() - expected);
    for (const Eigen::Vector3d& v : kept.voxel_centers) {
      double d = 1e9;
      for (const Eigen::Vector3d& p : path) d = std::min(d, (p - v).norm());
      EXPECT_LE(d, reach);
    }
  }
}

TEST(ObstaclesFromScenario, VoxelsCollideAsCubes) {
  // A single voxel column in front of the vehicle.
  Scenario scenario;
  scenario.resolution_m = 0.2;
  for (int k = 0; k < 10; ++k) scenario.cloud.emplace_back(1.5, 0.0, 0.1 + 0.2 * k);
  scenario.cloud.emplace_back(50.0, 50.0, 1.0);  // far away: culled
  const SimObstacles obstacles = ObstaclesFromScenario(scenario, {Eigen::Vector3d(0, 0, 1)}, 3.0);
  EXPECT_EQ(obstacles.voxel_centers.size(), 10u);
  EXPECT_EQ(obstacles.voxels_culled, 1u);
  QuadrotorSim sim(Model(NoDrag(), obstacles));
  State cruise = Hovering({0, 0, 1});
  cruise.velocity = Eigen::Vector3d(1, 0, 0);
  sim.Reset(cruise);
  sim.StepTo(2.0);
  ASSERT_TRUE(sim.result().first_contact_time_s.has_value());
  // Voxel face at x = 1.4, hull front at x + 0.35: touch at 1.05 s.
  EXPECT_NEAR(*sim.result().first_contact_time_s, 1.05, 2e-3);
  EXPECT_EQ(sim.contacts().front().obstacle.kind, ObstacleKind::kVoxel);
}

}  // namespace
}  // namespace needle
