// Simulator speed: simulated seconds per wall-clock second (counter "x_realtime") for 10 s
// flights among ~50 obstacles, with the outer controller at 100 Hz and the rate loop at 1 kHz.
//   cmake -S . -B build-sim -DNEEDLE_BUILD_BENCH=ON && cmake --build build-sim --target sim_bench
//   build-sim/bench/sim_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "needle/scenario/generators.hpp"
#include "needle/sim/flat_input_replay.hpp"
#include "needle/sim/quadrotor_sim.hpp"

namespace needle {
namespace {

constexpr double kFlightS = 10.0;
constexpr double kControlPeriodS = 0.01;

// 50 obstacles (boxes, some rotated, and pillars) around a 10 m x 10 m flight area, kept
// clear of the flight path below.
SimObstacles FiftyObstacles() {
  SimObstacles obstacles;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const double angle = 2.0 * M_PI * i / 50.0;
    const double radius = 6.0 + 2.0 * u(rng);
    const Eigen::Vector2d xy(radius * std::cos(angle), radius * std::sin(angle));
    if (i % 2 == 0) {
      GroundTruthBox box;
      box.center = Eigen::Vector3d(xy.x(), xy.y(), 1.5);
      box.rotation = Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      box.half_extents = Eigen::Vector3d(0.3, 0.5, 1.5);
      obstacles.ground_truth.boxes.push_back(box);
    } else {
      GroundTruthCylinder pole;
      pole.center_xy = xy;
      pole.radius = 0.25;
      pole.height = 4.0;
      obstacles.ground_truth.cylinders.push_back(pole);
    }
  }
  return obstacles;
}

// A C3 rest-to-rest move of `delta` in kFlightS (septic smoothstep).
Trajectory Move(const Eigen::Vector3d& start, const Eigen::Vector3d& delta) {
  const double smoothstep[8] = {0, 0, 0, 0, 35, -84, 70, -20};
  Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 8);
  c.col(0) = start;
  for (int k = 4; k < 8; ++k) c.col(k) = delta * smoothstep[k] / std::pow(kFlightS, k);
  return Trajectory({PolynomialSegment(c, kFlightS)});
}

std::shared_ptr<const SimModel> Build(const SimObstacles& obstacles, const SimOptions& options) {
  SimModelResult built = BuildSimModel(VehicleParams{}, obstacles, options);
  if (built.status != Status::kSuccess) throw std::runtime_error(built.message);
  return built.model;
}

void Fly(benchmark::State& state, const std::shared_ptr<const SimModel>& model,
         const FlatInputReplay* replay, const Eigen::Vector3d& hover_at) {
  QuadrotorSim sim(model);
  const int steps = static_cast<int>(std::lround(kFlightS / kControlPeriodS));
  for (auto _ : state) {
    State start;
    start.position = hover_at;
    if (replay) {
      sim.Reset(replay->TrimStateAt(0.0));
    } else {
      sim.Reset(start);
    }
    for (int k = 0; k < steps; ++k) {
      const BodyRateCommand command = replay ? replay->CommandAt(sim.time()) : BodyRateCommand{};
      sim.Step(command, kControlPeriodS);
    }
    benchmark::DoNotOptimize(sim.state().position_m);
  }
  state.counters["x_realtime"] =
      benchmark::Counter(kFlightS * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["obstacles"] = static_cast<double>(model->obstacle_geom_count());
  state.counters["contacts"] = static_cast<double>(sim.result().contact_count);
}

void BM_Hover50Obstacles(benchmark::State& state) {
  Fly(state, Build(FiftyObstacles(), {}), nullptr, Eigen::Vector3d(0, 0, 1));
}
BENCHMARK(BM_Hover50Obstacles)->Unit(benchmark::kMillisecond);

void BM_Flight50Obstacles(benchmark::State& state) {
  SimOptions options;
  options.physics_step_s = state.range(0) == 0 ? 1e-3 : 0.5e-3;
  options.integrator =
      state.range(1) == 0 ? SimIntegrator::kRungeKutta4 : SimIntegrator::kSemiImplicitEuler;
  const FlatInputReplay replay(Move(Eigen::Vector3d(-2, -2, 1), Eigen::Vector3d(4, 4, 1)),
                               FlatInputReplayOptions::FromVehicle(VehicleParams{}));
  Fly(state, Build(FiftyObstacles(), options), &replay, Eigen::Vector3d::Zero());
}
// (step: 0 = 1 ms, 1 = 0.5 ms) x (integrator: 0 = RK4, 1 = Euler)
BENCHMARK(BM_Flight50Obstacles)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);

void BM_FlightAggressiveScene(benchmark::State& state) {
  const Scenario scenario = GenerateScenario("aggressive");
  // Straight down the corridor's start region; the timing does not depend on hitting things.
  const Trajectory reference = Move(scenario.start, Eigen::Vector3d(0, 8, 0));
  const SimObstacles obstacles = ObstaclesFromScenario(scenario, reference, 2.0);
  const FlatInputReplay replay(reference, FlatInputReplayOptions::FromVehicle(VehicleParams{}));
  Fly(state, Build(obstacles, {}), &replay, Eigen::Vector3d::Zero());
}
BENCHMARK(BM_FlightAggressiveScene)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
