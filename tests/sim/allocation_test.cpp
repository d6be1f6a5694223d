// The simulation loop allocates nothing once warmed up (style rule: hot loops do not
// allocate). Counts every operator new of this binary (common/counting_operator_new.hpp).
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "common/counting_operator_new.hpp"
#include "needle/sim/flat_input_replay.hpp"
#include "needle/sim/quadrotor_sim.hpp"
#include "sim/sim_test_util.hpp"

namespace needle {
namespace {

TEST(QuadrotorSimAllocation, StepAllocatesNothingAfterWarmUp) {
  VehicleParams vehicle;
  vehicle.command_latency_s = 0.03;  // commands wait in the queue
  vehicle.estimate_noise.position_std_m = 0.01;
  vehicle.estimate_noise.body_rate_std_radps = 0.01;
  vehicle.wind.gust_std_mps = 0.5;
  SimObstacles obstacles;
  GroundTruthBox wall;  // touched during the run: contact bookkeeping is exercised too
  wall.center = Eigen::Vector3d(0, 2.6, 1);  // face at y = 2.1: the hull (2 + 0.35) hits it
  wall.half_extents = Eigen::Vector3d(5, 0.5, 5);
  obstacles.ground_truth.boxes.push_back(wall);
  SimModelResult built = BuildSimModel(vehicle, obstacles, {});
  ASSERT_EQ(built.status, Status::kSuccess) << built.message;
  QuadrotorSim sim(built.model);
  const FlatInputReplay replay(test::Circle(2.0, 1.5, 1.0, 6.0),
                               FlatInputReplayOptions::FromVehicle(vehicle));
  std::vector<BodyRateCommand> commands;
  for (int k = 0; k < 600; ++k) commands.push_back(replay.CommandAt(0.01 * k));
  sim.Reset(replay.TrimStateAt(0.0), replay.YawRateAt(0.0));
  for (int k = 0; k < 100; ++k) sim.Step(commands[k], 0.01);
  // The counter works: one allocation is seen.
  std::uint64_t before = test::OperatorNewCount();
  auto probe = std::make_unique<std::vector<int>>(10);
  EXPECT_GE(test::OperatorNewCount() - before, 1u);
  before = test::OperatorNewCount();
  for (int k = 100; k < 600; ++k) sim.Step(commands[k], 0.01);
  EXPECT_EQ(test::OperatorNewCount() - before, 0u);
  EXPECT_GT(sim.result().rate_loop_ticks, 5000);
  EXPECT_GT(sim.result().contact_count, 0u);
}

}  // namespace
}  // namespace needle
