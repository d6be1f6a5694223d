# needle default vehicle: a ~1 kg quadrotor in X configuration (see
# include/needle/sim/vehicle_params.hpp for the model and the rotor layout).
# Every key is required; unknown keys are rejected.
mass_kg: 0.98
inertia_kgm2: [2.64e-3, 2.64e-3, 4.96e-3]   # principal moments about body x, y, z
body_half_extents_m: [0.35, 0.35, 0.075]     # collision cuboid (the paper's 0.70 m x 0.15 m body)
rotor:
  arm_length_m: 0.30                         # hub centre to rotor axis
  thrust_coefficient_n_per_radps2: 3.2e-6    # f = k_f w^2
  drag_torque_ratio_m: 0.016                 # k_m / k_f
  min_speed_radps: 0.0
  max_speed_radps: 1500.0                    # 7.2 N per rotor: thrust-to-weight 3.0
  time_constant_s: 0.03                      # first-order rotor speed lag
aero:
  rotor_drag_horizontal_nspm: 0.2            # Faessler et al. 2018 rotor drag, rotor plane
  rotor_drag_vertical_nspm: 0.0              # along the rotor axis
  body_drag_ns2pm2: 0.01                     # quadratic parasitic drag, F = -c |v| v
rate_controller:
  rate_hz: 1000.0
  gain_per_s: [20.0, 20.0, 10.0]             # P gains on the body-rate error (roll, pitch, yaw)
command_latency_s: 0.0
estimate_noise:                              # Gaussian, standard deviations; 0 = perfect
  position_std_m: 0.0
  velocity_std_mps: 0.0
  attitude_std_rad: 0.0
  body_rate_std_radps: 0.0
  accelerometer_std_mps2: 0.0
wind:
  mean_mps: [0.0, 0.0, 0.0]
  gust_std_mps: 0.0                          # Ornstein-Uhlenbeck gust, stationary std
  gust_time_constant_s: 2.0
