#pragma once
// A small synthetic scene for the viz tests: points on three boxes, one Pos-SFC and one
// Att-SFC box, and a three-piece trajectory (pos, att, pos) of constant-input segments.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "needle/core/hpolytope.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/viz/html_report.hpp"

namespace needle::test {

inline constexpr double kGridStepM = 0.1;

// Points on the surface of an axis-aligned box, on a kGridStepM grid.
inline void AddBoxSurface(const Eigen::AlignedBox3d& box, std::vector<Eigen::Vector3d>* cloud) {
  const Eigen::Vector3d size = box.sizes();
  const Eigen::Vector3i steps = (size / kGridStepM).array().round().cast<int>();
  for (int i = 0; i <= steps.x(); ++i) {
    for (int j = 0; j <= steps.y(); ++j) {
      for (int k = 0; k <= steps.z(); ++k) {
        const bool surface = i == 0 || j == 0 || k == 0 || i == steps.x() || j == steps.y() ||
                             k == steps.z();
        if (!surface) continue;
        cloud->push_back(box.min() + Eigen::Vector3d(i * size.x() / std::max(1, steps.x()),
                                                     j * size.y() / std::max(1, steps.y()),
                                                     k * size.z() / std::max(1, steps.z())));
      }
    }
  }
}

// p(0) = (0, 0, 1) at rest; accelerate along x (pos), swerve in y with tilt (att), brake (pos).
inline Trajectory SyntheticTrajectory() {
  Trajectory trajectory;
  State s;
  s.position = Eigen::Vector3d(0.0, 0.0, 1.0);
  const struct {
    Eigen::Vector3d acceleration;
    double duration_s;
    SegmentType type;
  } pieces[] = {{{2.0, 0.0, 0.0}, 1.0, SegmentType::kPositionOnly},
                {{0.0, 4.0, 0.5}, 0.8, SegmentType::kAttitudeAware},
                {{-1.0, -2.0, -0.2}, 1.0, SegmentType::kPositionOnly}};
  for (const auto& piece : pieces) {
    PolynomialSegment segment = PolynomialSegment::FromConstantInput(
        s, piece.acceleration, /*integrator_order=*/2, piece.duration_s, piece.type);
    s = segment.StateAt(piece.duration_s);
    trajectory.Append(std::move(segment));
  }
  return trajectory;
}

inline VizScene SyntheticScene() {
  VizScene scene;
  scene.title = "synthetic test scene";
  scene.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-1.0, -2.0, 0.0), Eigen::Vector3d(5.0, 3.0, 3.0));
  AddBoxSurface({Eigen::Vector3d(1.0, 1.0, 0.0), Eigen::Vector3d(1.6, 1.6, 2.0)}, &scene.cloud);
  AddBoxSurface({Eigen::Vector3d(2.5, -1.5, 0.0), Eigen::Vector3d(3.0, -0.8, 2.5)}, &scene.cloud);
  AddBoxSurface({Eigen::Vector3d(3.5, 1.5, 0.0), Eigen::Vector3d(4.5, 2.5, 1.0)}, &scene.cloud);
  scene.guide_path = {{0.0, 0.0, 1.0}, {1.0, 0.0, 1.0}, {2.4, 0.6, 1.2}, {3.6, 1.0, 1.2}};
  scene.corridors.push_back({HPolytope::FromBox({Eigen::Vector3d(-0.5, -0.8, 0.3),
                                                 Eigen::Vector3d(1.9, 0.8, 2.0)}),
                             SegmentType::kPositionOnly});
  scene.corridors.push_back({HPolytope::FromBox({Eigen::Vector3d(1.0, -0.6, 0.5),
                                                 Eigen::Vector3d(3.4, 1.5, 2.2)}),
                             SegmentType::kAttitudeAware});
  scene.trajectory = SyntheticTrajectory();
  scene.start = Eigen::Vector3d(0.0, 0.0, 1.0);
  scene.goal = scene.trajectory.Evaluate(scene.trajectory.duration());
  scene.summary_json =
      R"({"status":"success","timing_ms":{"total":12.5,"search":8.25},"nodes_expanded":1234,)"
      R"("duration_s":2.8,"jerk_cost":0.0,"max_tilt_deg":22.4,"verify":{"passed":true}})";
  return scene;
}

}  // namespace needle::test
