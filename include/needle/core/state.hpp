#pragma once
#include <Eigen/Core>

namespace needle {

// Translational flat state of the vehicle: position, its derivatives, and yaw (rad).
struct State {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2 (without gravity)
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          // m/s^3
  double yaw = 0.0;                                        // rad
};

}  // namespace needle
