#pragma once
// Control allocation of the X quadrotor: rotor thrusts <-> (collective thrust, body torques),
// with saturation handling that keeps the roll and pitch torques first, the collective thrust
// second and the yaw torque last — the priorities of Faessler, Falanga and Scaramuzza,
// "Thrust mixing, saturation, and body-rate control for accurate aggressive quadrotor flight",
// RA-L 2017: roll and pitch decide where the thrust points, so they matter most for position
// tracking; the yaw torque of a quadrotor is weak (drag torques only) and least important.
#include <Eigen/Core>

#include "needle/sim/vehicle_params.hpp"

namespace needle {

struct MixerOutput {
  Eigen::Vector4d rotor_thrust_n = Eigen::Vector4d::Zero();  // each in [min, max]
  bool yaw_reduced = false;         // the yaw torque was scaled down to fit
  bool collective_shifted = false;  // the collective thrust was moved to keep roll/pitch
  bool roll_pitch_reduced = false;  // even roll/pitch did not fit: scaled down
};

class RotorMixer {
 public:
  explicit RotorMixer(const VehicleParams& params);

  // Wrench [collective N, tau_x, tau_y, tau_z N m] = A f for rotor thrusts f.
  Eigen::Vector4d Wrench(const Eigen::Vector4d& rotor_thrust_n) const {
    return allocation_ * rotor_thrust_n;
  }
  // Rotor thrusts within [min, max] for the wanted collective thrust and body torques.
  MixerOutput Mix(double collective_n, const Eigen::Vector3d& torque_nm) const;

  const Eigen::Matrix4d& allocation() const { return allocation_; }
  // Rotor i's body-frame position and spin sign (see vehicle_params.hpp).
  const Eigen::Vector3d& rotor_position(int i) const { return positions_[i]; }
  double spin(int i) const { return spin_(i); }

 private:
  Eigen::Matrix4d allocation_;
  Eigen::Matrix4d inverse_;
  Eigen::Vector3d positions_[4];
  Eigen::Vector4d spin_;
  double min_thrust_n_;
  double max_thrust_n_;
};

}  // namespace needle
