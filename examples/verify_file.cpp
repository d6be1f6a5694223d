// The independent verifier on a trajectory file, against a point cloud's voxels or a
// scenario file's world (its body and limits too).
//   verify_file trajectory.json map.pcd|scenario.yaml
#include <cstdio>
#include <string>

#include "needle/needle.hpp"

int main(int argc, char** argv) {
  using namespace needle;
  if (argc != 3) {
    std::fprintf(stderr, "usage: verify_file trajectory.json map.pcd|scenario.yaml\n");
    return 2;
  }
  try {
    const TrajectoryFile file = ReadTrajectoryFile(argv[1]);
    const std::string world = argv[2];
    GroundTruth ground_truth;
    BodyShape body;
    VerifyOptions check;
    if (world.ends_with(".yaml") || world.ends_with(".yml")) {
      const ScenarioSpec spec = LoadScenarioFile(world);
      const Scenario scenario = MaterialiseScenario(spec);
      ground_truth = std::holds_alternative<CloudSource>(spec.source)
                         ? GroundTruthFromCloud(scenario.cloud, scenario.resolution_m)
                         : scenario.ground_truth;
      body = spec.body;
      check.limits = spec.limits;
    } else {
      ground_truth = GroundTruthFromCloud(ReadPointCloud(world), 0.1);
    }
    check.yaw_fallback_rad = file.start_yaw_rad;
    const VerifyResult v = VerifyTrajectory(file.trajectory, body, ground_truth, check);
    std::printf("%s: %s, min clearance %.3f m at t = %.2f s, limits %s, max tilt %.0f deg\n", argv[1],
                v.ok() ? "safe" : (v.collision_free ? "limits exceeded" : "COLLISION"), v.min_clearance_m,
                v.min_clearance_time_s, v.limits_ok ? "held" : "EXCEEDED", v.max_tilt_rad * 57.29577951308232);
    return v.ok() ? 0 : 3;
  } catch (const IoError& e) {  // an unreadable or malformed file, named in the message
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
