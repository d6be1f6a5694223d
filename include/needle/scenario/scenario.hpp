#pragma once
// Scenarios: a world with its ground-truth geometry (for the verifier and the
// simulator), the obstacle cloud sampled from it (for the planner), start and goal.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace needle {

// A solid box: world point x is inside iff |R^T (x - center)| <= half_extents per axis.
struct GroundTruthBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world from box
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

// A solid vertical cylinder, z from base_z to base_z + height.
struct GroundTruthCylinder {
  Eigen::Vector2d center_xy = Eigen::Vector2d::Zero();
  double base_z = 0.0;
  double radius = 0.0;
  double height = 0.0;
};

struct GroundTruth {
  std::vector<GroundTruthBox> boxes;
  std::vector<GroundTruthCylinder> cylinders;
  bool empty() const { return boxes.empty() && cylinders.empty(); }
};

struct Scenario {
  std::string name;
  Eigen::AlignedBox3d bounds;
  double resolution_m = 0.1;
  GroundTruth ground_truth;
  std::vector<Eigen::Vector3d> cloud;  // obstacle points, one per occupied voxel
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
};

}  // namespace needle
