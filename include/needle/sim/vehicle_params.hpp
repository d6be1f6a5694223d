#pragma once
// The simulated vehicle: rigid body, rotors, aerodynamics, the onboard body-rate controller,
// command latency, estimate noise and wind. One YAML vehicle file holds every field
// (vehicles/default.yaml); the defaults below are that file's values.
//
// Rotor layout (X configuration, body frame x forward, y left, z up): rotor i sits at
// arm_length_m * (cos t_i, sin t_i, 0) with t_i = 45, 135, 225, 315 deg, and spins about +z
// with sign s_i = -1, +1, -1, +1 (diagonal pairs spin alike, so the yaw reaction cancels in
// hover).
#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace needle {

struct RotorParams {
  double arm_length_m = 0.30;  // hub centre to rotor axis, along the diagonal
  // Thrust f = k_f w^2 and drag torque q = k_m w^2 about the rotor axis, k_m = ratio * k_f.
  double thrust_coefficient_n_per_radps2 = 3.2e-6;
  double drag_torque_ratio_m = 0.016;
  double min_speed_radps = 0.0;     // idle speed; rotors cannot reverse
  double max_speed_radps = 1500.0;  // with k_f above: 7.2 N per rotor, thrust-to-weight ~3
  // First-order lag of the rotor speed towards its command: w' = (w_cmd - w) / tau.
  double time_constant_s = 0.03;

  bool operator==(const RotorParams&) const = default;
};

// Aerodynamic forces, both on the air-relative velocity v_r = v - wind.
struct AeroParams {
  // Rotor drag (blade flapping and induced drag), linear in the velocity component in the
  // rotor plane: F = -R diag(k_h, k_h, k_v) R^T v_r, as modelled by Faessler, Franchi and
  // Scaramuzza, "Differential flatness of quadrotor dynamics subject to rotor drag for
  // accurate tracking of high-speed trajectories", RA-L 2018 (their D matrix, here in N s/m).
  double rotor_drag_horizontal_nspm = 0.2;  // k_h, in the rotor plane (body x and y)
  double rotor_drag_vertical_nspm = 0.0;    // k_v, along the rotor axis (body z)
  // Parasitic body drag, quadratic: F = -c |v_r| v_r (c = rho Cd A / 2).
  double body_drag_ns2pm2 = 0.01;

  bool operator==(const AeroParams&) const = default;
};

// Onboard body-rate loop: tau = J K (w_cmd - w_meas) + w x J w (P on the rate error with
// inertia scaling, plus the gyroscopic term as feed-forward), then the mixer.
struct RateControllerParams {
  double rate_hz = 1000.0;
  Eigen::Vector3d gain_per_s{20.0, 20.0, 10.0};  // K = diag(roll, pitch, yaw)

  bool operator==(const RateControllerParams&) const = default;
};

// Gaussian noise on the state estimate handed to the outer controller; the body-rate noise
// is also on the gyro the rate loop reads. All zero: perfect estimates.
struct EstimateNoiseParams {
  double position_std_m = 0.0;
  double velocity_std_mps = 0.0;
  double attitude_std_rad = 0.0;  // per axis, a small rotation applied to the true attitude
  double body_rate_std_radps = 0.0;
  // On the accelerometer (specific force, per body axis); the estimate's acceleration is that
  // specific force rotated by the estimated (noisy) attitude, gravity removed.
  double accelerometer_std_mps2 = 0.0;

  bool operator==(const EstimateNoiseParams&) const = default;
};

// Wind: a constant mean plus a per-axis Ornstein-Uhlenbeck gust (stationary standard
// deviation gust_std_mps, correlation time gust_time_constant_s). Zero: still air.
struct WindParams {
  Eigen::Vector3d mean_mps = Eigen::Vector3d::Zero();
  double gust_std_mps = 0.0;
  double gust_time_constant_s = 2.0;

  bool operator==(const WindParams&) const = default;
};

struct VehicleParams {
  double mass_kg = 0.98;
  Eigen::Vector3d inertia_kgm2{2.64e-3, 2.64e-3, 4.96e-3};  // principal, about the body axes
  Eigen::Vector3d body_half_extents_m{0.35, 0.35, 0.075};   // collision cuboid (BodyShape)
  RotorParams rotor;
  AeroParams aero;
  RateControllerParams rate_controller;
  // Time from issuing a command to the rate loop acting on it.
  double command_latency_s = 0.0;
  EstimateNoiseParams estimate_noise;
  WindParams wind;

  // Empty when valid; otherwise names the field (as in the YAML file) and the constraint.
  std::string Validate() const;

  double MaxRotorThrustN() const;          // k_f w_max^2
  double MinRotorThrustN() const;          // k_f w_min^2
  double ThrustToWeight() const;           // 4 max rotor thrust / (m g)
  double HoverRotorSpeedRadps() const;     // sqrt(m g / (4 k_f))
  double MaxThrustAccMps2() const;         // 4 max rotor thrust / m
  double RotorPositionOffsetM() const;     // arm / sqrt(2): |x| and |y| of each rotor

  bool operator==(const VehicleParams&) const = default;
};

// YAML vehicle files. Every key must be present (no silent defaults from a typo) and no
// unknown key may appear. Parse/Load throw std::runtime_error naming the key for a missing,
// unknown or non-numeric entry, and std::invalid_argument with the Validate() message for a
// value out of range (negative mass, NaN, ...).
VehicleParams ParseVehicleParams(const std::string& yaml_text);
VehicleParams LoadVehicleParams(const std::filesystem::path& path);
// Full-precision YAML: ParseVehicleParams(VehicleParamsToYaml(p)) == p.
std::string VehicleParamsToYaml(const VehicleParams& params);

}  // namespace needle
