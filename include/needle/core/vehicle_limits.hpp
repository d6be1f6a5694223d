#pragma once
// Dynamic limits shared by the planners, the controller and the verifier.
#include <string>

namespace needle {

struct VehicleLimits {
  double max_velocity_mps = 10.0;        // per axis (paper sec. 5.2)
  double max_acceleration_mps2 = 10.0;   // per axis, without gravity
  double max_jerk_mps3 = 60.0;           // per axis
  // Mass-normalised collective thrust |a + g e3| must stay in [min, max]; the lower bound
  // also keeps (a + g e3) pointing upward: a quadrotor cannot pull negative thrust (m/s^2;
  // docs/design.md#thrust-limit).
  double min_thrust_acc_mps2 = 2.0;
  double max_thrust_acc_mps2 = 30.0;
  double max_tilt_rad = 1.4;  // angle between body z and world z (about 80 deg)
  // Body rate |omega| (Eq. 7) the trajectory may ask for, rad/s: 20 rad/s (1150 deg/s). The
  // paper's per-axis j_max already asks for up to |j_perp| / c = 10.6 rad/s at hover thrust
  // (more at low thrust); the default vehicle's torque (vehicles/default.yaml: ~1150 rad/s^2 of
  // roll acceleration) reaches 20 rad/s in 17 ms.
  double max_body_rate_radps = 20.0;
  // Yaw rate psi', rad/s.
  double max_yaw_rate_radps = 3.0;

  // Empty when valid; otherwise names the offending field and the broken constraint.
  std::string Validate() const;
  bool operator==(const VehicleLimits&) const = default;
};

}  // namespace needle
