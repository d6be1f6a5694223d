// Load a point cloud, plan through it, verify the plan, save it.
//   plan_from_cloud map.pcd x0,y0,z0 x1,y1,z1 trajectory.json
#include <cstdio>

#include "needle/needle.hpp"

int main(int argc, char** argv) {
  using namespace needle;
  Eigen::Vector3d start, goal;
  if (argc != 5 || std::sscanf(argv[2], "%lf,%lf,%lf", &start.x(), &start.y(), &start.z()) != 3 ||
      std::sscanf(argv[3], "%lf,%lf,%lf", &goal.x(), &goal.y(), &goal.z()) != 3) {
    std::fprintf(stderr, "usage: plan_from_cloud map.pcd x0,y0,z0 x1,y1,z1 trajectory.json\n");
    return 2;
  }
  constexpr double kVoxelM = 0.1;
  const std::vector<Eigen::Vector3d> cloud = ReadPointCloud(argv[1]);
  const Eigen::AlignedBox3d bounds = CloudBounds(cloud, {start, goal}, kVoxelM);
  const BodyShape body;        // the paper's 0.70 x 0.70 x 0.15 m cuboid
  const VehicleLimits limits;  // 10 m/s, 10 m/s^2, 60 m/s^3 per axis
  const PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  const PlanningMap map(ObstacleMap(cloud, bounds, kVoxelM), options.guide, body);
  State from, to;  // at rest
  from.position = start;
  to.position = goal;
  const PlanResult plan = PlanTrajectory(map, from, to, body, limits, options);
  if (plan.status != Status::kSuccess) {
    std::fprintf(stderr, "%s: %s\n", ToString(plan.status).data(), plan.message.c_str());
    return 1;
  }
  VerifyOptions check;
  check.limits = limits;
  const VerifyResult verdict =
      VerifyTrajectory(plan.trajectory, body, GroundTruthFromCloud(cloud, kVoxelM), check);
  WriteTrajectoryFile(argv[4], plan.trajectory, plan.start_yaw_rad);
  std::printf("%.2f s planned in %.1f ms, %s, min clearance %.3f m\n", plan.trajectory.duration(),
              plan.timing.total_ms, verdict.ok() ? "verified safe" : "UNSAFE", verdict.min_clearance_m);
  return verdict.ok() ? 0 : 3;
}
