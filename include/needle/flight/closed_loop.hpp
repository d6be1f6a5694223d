#pragma once
// Closed-loop flight (paper sec. 4 and 5.3): the DF-MPC at control_rate_hz on the simulator's
// state estimate, its optimum mapped to collective thrust and body rates (Eq. 32-33,
// ComputeVehicleCommand) and handed to the simulated vehicle's rate loop (BodyRateCommand),
// then the final state held for settle_s after the reference ends. The result carries the
// state log, tracking metrics over the reference's duration, MPC solve-time statistics and
// the contacts MuJoCo detected between the hull and the obstacles.
//
// This header names the simulator only by forward declaration, so that its users do not
// compile MuJoCo's model types.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "needle/control/df_mpc.hpp"
#include "needle/control/reference.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/scenario/scenario.hpp"
#include "needle/sim/vehicle_params.hpp"

namespace needle {

class SimModel;  // needle/sim/sim_model.hpp

// Which acceleration is the MPC's initial state a_0 (p_0 and v_0 are always the estimate's;
// docs/design.md#mpc-acceleration-feedback).
enum class AccelerationFeedback {
  // The MPC's own prediction for this instant, a_0 = a_prev + j_prev T (default).
  kPredicted,
  // The acceleration the commanded thrust produces along the estimated body z, c R e3 - g e3,
  // plus the modelled drag when it is fed forward (what a vehicle knows without filtering
  // its accelerometer).
  kThrustDirection,
  // The estimate's acceleration (the simulated accelerometer, drag included).
  kMeasured,
};

// What the acceleration-disturbance observer compares the measured acceleration with.
enum class DisturbanceReference {
  // The MPC's predicted acceleration (default): d also absorbs the lag of the vehicle's
  // attitude and rotors, which halves the nominal tracking error, but with twice the rotor
  // lag and 15 ms of latency it feeds the lag back until the flight oscillates
  // (docs/design.md#disturbance-observer).
  kPrediction,
  // The acceleration the commanded thrust gives along the attitude the vehicle has, with the
  // drag it was asked to cancel (AccelerationFeedback::kThrustDirection's): d is what the
  // world adds (wind, drag not modelled, a mass error), not the vehicle's own lag. Robust to
  // a slower or later vehicle, at twice the nominal error.
  kCommandedThrust,
};

// The DF-MPC's prediction in flight: dt = 0.05 s, N = 30 (a 1.5 s horizon). Departure from
// the paper's dt = 0.15 s, N = 16 (sec. 5.3): the roll into a passage takes 0.15-0.25 s, which a
// 0.15 s step cannot represent, so the MPC cut the corner and the body met the slot's edge.
// Measured with `needle fly` on the default vehicle (0.15 x 16 -> 0.05 x 30): gap 0.65 m 55 -> 0
// contacts, aggressive reference position RMSE 0.032 -> 0.026 m.
inline constexpr double kFlightMpcStep_s = 0.05;
inline constexpr int kFlightMpcHorizonSteps = 30;
inline MpcOptions FlightMpcOptions() {
  MpcOptions o;
  o.step_s = kFlightMpcStep_s;
  o.horizon_steps = kFlightMpcHorizonSteps;
  return o;
}
inline ReferenceOptions FlightReferenceOptions() {
  ReferenceOptions o;
  o.step_s = kFlightMpcStep_s;
  o.horizon_steps = kFlightMpcHorizonSteps;
  return o;
}

struct FlightOptions {
  double control_rate_hz = 100.0;  // MPC rate, Hz; must divide the 1 kHz rate loop
  double settle_s = 2.0;           // flown after the reference ends, holding its final state
  // The vehicle starts hovering at rest at the reference's first position (and yaw), so that a
  // plan's first acceleration is flown, not given; false: it starts in the reference's first
  // state (p, v, a), as a flight handed over in mid-air.
  bool start_at_rest = true;
  // Validate's bound on settle_s: ten minutes of hover (60 000 log samples at 100 Hz).
  static constexpr double kMaxSettleS = 600.0;
  // FlyTrajectory reserves the log for at most this many samples up front (~30 MB).
  static constexpr std::size_t kMaxReservedLogSamples = 100000;
  MpcOptions mpc = FlightMpcOptions();
  ReferenceOptions reference = FlightReferenceOptions();  // must use the MPC's N and dt
  AccelerationFeedback acceleration_feedback = AccelerationFeedback::kPredicted;
  // Thrust asked for a - F_drag(v) / m (rotor and body drag of the VehicleParams; Faessler et
  // al., RA-L 2018) instead of a (docs/design.md#drag-feedforward).
  bool drag_feedforward = true;
  // K of the rate command R^T R_d omega_ff + K e_R, per body axis, 1/s; 0 = the paper's
  // flatness rates alone (docs/design.md#attitude-feedback).
  Eigen::Vector3d attitude_gain_per_s{8.0, 8.0, 4.0};
  // Time constant (s) of the acceleration-disturbance observer: d = a_measured - a_expected
  // low-pass filtered, the thrust asked for a - d; 0 = off, the paper's MPC
  // (docs/design.md#disturbance-observer).
  double disturbance_observer_time_constant_s = 0.2;
  DisturbanceReference disturbance_reference = DisturbanceReference::kPrediction;
  // The flight is aborted (status kNoPath, "diverged") when the position error exceeds this.
  double divergence_error_m = 20.0;

  std::string Validate() const;
};

// One control step: the reference and the true state when the command was computed.
struct FlightSample {
  double time_s = 0.0;
  Eigen::Vector3d reference_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d reference_velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d reference_acceleration_mps2 = Eigen::Vector3d::Zero();
  double reference_yaw_rad = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // truth
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_mps2 = Eigen::Vector3d::Zero();   // gravity not included
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // world from body
  Eigen::Vector3d body_rates_radps = Eigen::Vector3d::Zero();
  double thrust_command_mps2 = 0.0;  // mass-normalised collective thrust (Eq. 32)
  Eigen::Vector3d rate_command_radps = Eigen::Vector3d::Zero();  // Eq. 33
  double solve_us = 0.0;  // DfMpc::Solve wall time (steady_clock)
  bool slack_active = false;
};

// Errors of the true state against the reference, over the control steps with
// t <= reference duration (norms of the 3-D error vectors).
struct TrackingMetrics {
  std::size_t samples = 0;
  double position_rmse_m = 0.0;
  double position_max_m = 0.0;
  double velocity_rmse_mps = 0.0;
  double velocity_max_mps = 0.0;
  double acceleration_rmse_mps2 = 0.0;
  double acceleration_max_mps2 = 0.0;
  Eigen::Vector3d position_axis_rmse_m = Eigen::Vector3d::Zero();  // per axis x, y, z
  Eigen::Vector3d velocity_axis_rmse_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_axis_rmse_mps2 = Eigen::Vector3d::Zero();
  double final_position_error_m = 0.0;  // at the end of the settle time
};

struct SolveTimeStats {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
};

// A contact onset as the simulator's engine (MuJoCo) reported it.
struct FlightContact {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double penetration_m = 0.0;
};

struct FlightResult {
  // kSuccess when the whole reference plus settle time was flown (contacts or not: see
  // contact_count); kNoPath when the vehicle diverged; kInvalidInput for invalid options,
  // an empty reference or a start the vehicle cannot hold.
  Status status = Status::kInvalidInput;
  std::string message;
  std::vector<FlightSample> log;  // one per control step
  TrackingMetrics tracking;
  SolveTimeStats solve_time;
  std::size_t slack_active_steps = 0;
  std::size_t qp_timeouts = 0;  // MPC solves that hit the QP iteration limit
  std::size_t contact_count = 0;
  std::optional<double> first_contact_time_s;
  double max_penetration_m = 0.0;
  std::vector<FlightContact> contacts;  // the recorded onsets (bounded by the sim)
  std::size_t obstacle_geoms = 0;       // obstacle geoms in the MuJoCo model
  double simulated_s = 0.0;
  double wall_s = 0.0;
  double real_time_factor = 0.0;  // simulated_s / wall_s

  bool contact_free() const { return contact_count == 0; }
};

// In-flight reference changes, for receding-horizon replanning (explore/): called before
// every control step with the flight time and the state estimate; a returned trajectory
// replaces the reference from that step on. Reference time is flight time throughout, so a
// new reference holds the part already flown too (the caller stitches: flown part, then the
// new plan); it must start where the old one did and agree with it at the current time in
// p, v and a to kReferenceSwitchTolerance, or the flight stops with kInvalidInput. The flight
// lasts until the last reference's end plus settle_s.
using ReferenceUpdater = std::function<std::optional<Trajectory>(double time_s, const State& estimate)>;
inline constexpr double kReferenceSwitchTolerance = 1e-6;  // m, m/s, m/s^2

// Flies `reference` (from rest at its first position, FlightOptions::start_at_rest; yaw: the
// reference's own, or start_yaw_rad when it carries none) in `model`'s world.
// The vehicle, its noise and wind and the physics options are the model's. Throws
// std::invalid_argument for a null model.
FlightResult FlyTrajectory(std::shared_ptr<const SimModel> model, const Trajectory& reference,
                           double start_yaw_rad, const FlightOptions& options = {},
                           const ReferenceUpdater& update = {});

// What FlyScenario needs to build the simulated world.
struct ScenarioFlightOptions {
  FlightOptions flight;
  VehicleParams vehicle;          // vehicles/default.yaml's values; noise and wind off
  double physics_step_s = 1e-3;   // SimOptions::physics_step_s
  std::uint64_t random_seed = 1;  // estimate noise and wind gusts
  // A ground plane at the bounds' floor (scenarios carry no floor primitive).
  bool ground_plane = true;
  // Point-cloud-only scenarios: voxels within this of the reference become obstacles.
  double voxel_keep_within_m = 3.0;

  std::string Validate() const;
};

// Builds the MuJoCo world from the scenario's ground truth (ObstaclesFromScenario; the
// occupied voxels when it has none) and flies the reference in it.
// With `update`, the voxels of a point-cloud-only scenario are kept near the first reference
// only: replanned flights need the scenario's ground truth.
FlightResult FlyScenario(const Scenario& scenario, const Trajectory& reference,
                         double start_yaw_rad, const ScenarioFlightOptions& options = {},
                         const ReferenceUpdater& update = {});

// The log as CSV: a header row, then one row per sample (columns in FlightCsvColumns()).
std::string FlightCsv(const FlightResult& result);
std::vector<std::string> FlightCsvColumns();
// FlightCsv to a file; kInvalidInput with the reason when it cannot be written.
struct WriteFlightCsvResult {
  Status status = Status::kSuccess;
  std::string message;
  std::size_t rows = 0;
};
WriteFlightCsvResult WriteFlightCsv(const FlightResult& result, const std::string& path);

}  // namespace needle
