// Plans through a 0.8 m slot in a wall and flies the plan closed loop: the DF-MPC on the
// simulated MuJoCo quadrotor, with the flight log written as CSV.
//   fly_closed_loop [log.csv]
#include <cstdio>

#include "needle/needle.hpp"

int main(int argc, char** argv) {
  using namespace needle;
  ScenarioParameters parameters;
  parameters.gap_width_m = 0.8;
  const Scenario world = GenerateScenario("gap", parameters);

  const BodyShape body;
  const VehicleLimits limits;
  const PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  const PlanningMap map(ObstacleMap(world.cloud, world.bounds, world.resolution_m), options.guide, body);
  State start, goal;
  start.position = world.start;
  goal.position = world.goal;
  const PlanResult plan = PlanTrajectory(map, start, goal, body, limits, options);
  if (plan.status != Status::kSuccess) {
    std::fprintf(stderr, "%s: %s\n", ToString(plan.status).data(), plan.message.c_str());
    return 1;
  }

  ScenarioFlightOptions flight_options;  // the default vehicle; no noise, no wind
  flight_options.vehicle.body_half_extents_m = body.half_extents();
  const FlightResult flight = FlyScenario(world, plan.trajectory, plan.start_yaw_rad, flight_options);
  if (flight.status != Status::kSuccess) {
    std::fprintf(stderr, "flight %s: %s\n", ToString(flight.status).data(), flight.message.c_str());
    return 1;
  }
  std::printf("flown %.2f s: position RMSE %.3f m, max %.3f m, %zu contacts\n", flight.simulated_s,
              flight.tracking.position_rmse_m, flight.tracking.position_max_m, flight.contact_count);
  if (argc > 1) {
    const WriteFlightCsvResult csv = WriteFlightCsv(flight, argv[1]);
    if (csv.status != Status::kSuccess) {
      std::fprintf(stderr, "%s\n", csv.message.c_str());
      return 2;
    }
  }
  return flight.contact_free() ? 0 : 3;
}
