#pragma once
#include <Eigen/Core>

namespace needle {

// Flat state of the vehicle: position and its derivatives, the yaw and its rate.
struct State {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2 (without gravity)
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          // m/s^3
  double yaw = 0.0;                                        // rad
  double yaw_rate = 0.0;                                   // rad/s

  // Moving or turning (a re-plan's start), as opposed to at rest.
  bool InFlight() const { return velocity.squaredNorm() > 0.0 || yaw_rate != 0.0; }
};

}  // namespace needle
