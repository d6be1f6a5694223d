#pragma once
// Quadrotor flight simulation (data): rigid-body physics and contacts by MuJoCo, and around
// it the onboard loop at rate_controller.rate_hz (1 kHz by default):
//
//   command (c, w_cmd) --latency--> rate loop: tau = J K (w_cmd - w_gyro) + w x J w,
//   T = m c --> mixer (roll/pitch > collective > yaw) --> rotor speed commands
//   --> first-order rotor speed lag (exact) --> thrust k_f w^2 and drag torque k_m w^2
//   --> MuJoCo actuators at the rotor sites; rotor and body drag (with wind) as external
//   forces, updated every physics step.
//
// An outer controller (e.g. an MPC at 100 Hz) calls Step(command, period) and reads
// estimate() (the truth plus the configured noise) or state() (the truth).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/sim/sim_model.hpp"

struct mjData_;  // MuJoCo's per-run data

namespace needle {

// What the vehicle's flight controller accepts: mass-normalised collective thrust and body
// rates (paper Eq. 32-33).
struct BodyRateCommand {
  double thrust_acc_mps2 = kGravity;                         // c, m/s^2
  Eigen::Vector3d body_rates_radps = Eigen::Vector3d::Zero();  // omega, body frame
};

struct SimState {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        // of the centre of mass, world
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();      // world
  // p'' in the world frame (gravity not included, like State::acceleration): the measured
  // specific force rotated to the world, plus gravity.
  Eigen::Vector3d acceleration_mps2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // world from body
  Eigen::Vector3d body_rates_radps = Eigen::Vector3d::Zero();    // body frame
  Eigen::Vector4d rotor_speeds_radps = Eigen::Vector4d::Zero();
  Eigen::Vector4d rotor_thrusts_n = Eigen::Vector4d::Zero();
  Eigen::Vector3d wind_mps = Eigen::Vector3d::Zero();            // air velocity at the vehicle

  Eigen::Matrix3d rotation() const { return attitude.toRotationMatrix(); }
  double yaw() const;  // heading of body x, as in the flatness attitude construction
  State AsState() const;  // position, velocity, acceleration, yaw (jerk 0)
};

// The onset of a touch between the vehicle hull and one obstacle geom, as MuJoCo found it.
struct ContactEvent {
  double time_s = 0.0;
  SimObstacleRef obstacle;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // contact point, world
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();      // MuJoCo contact normal, world
  double penetration_m = 0.0;                            // >= 0 at onset
};

// Run summary (since the last Reset).
struct SimResult {
  Status status = Status::kSuccess;
  std::string message;
  double simulated_time_s = 0.0;
  std::int64_t physics_steps = 0;
  std::int64_t rate_loop_ticks = 0;
  std::size_t contact_count = 0;       // contact onsets (vehicle hull x obstacle geom)
  std::size_t contact_steps = 0;       // physics steps with any contact
  std::optional<double> first_contact_time_s;
  double max_penetration_m = 0.0;
  std::int64_t yaw_reduced_ticks = 0;         // mixer dropped part of the yaw torque
  std::int64_t collective_shifted_ticks = 0;  // mixer moved the collective thrust
  std::int64_t roll_pitch_reduced_ticks = 0;  // even roll/pitch torque did not fit
};

class QuadrotorSim {
 public:
  // Throws std::invalid_argument for a null model. Starts at rest at the origin in hover trim.
  explicit QuadrotorSim(std::shared_ptr<const SimModel> model);
  ~QuadrotorSim();
  QuadrotorSim(const QuadrotorSim&) = delete;
  QuadrotorSim& operator=(const QuadrotorSim&) = delete;

  // Time 0 at the given flat state, in trim: attitude and body rates from flatness (yaw =
  // initial.yaw, yaw rate as given), rotor speeds producing the thrust and torques needed,
  // the same command active (also during the latency). Below the minimum thrust (e.g. free
  // fall, a = -g e3) the attitude is level at the yaw. Clears contacts and statistics, and
  // reseeds noise and wind. Throws std::invalid_argument when the initial thrust exceeds the
  // vehicle's maximum or a field is not finite.
  void Reset(const State& initial, double yaw_rate_radps = 0.0);

  // Issues `command` now (it acts after the command latency) and advances by duration_s.
  void Step(const BodyRateCommand& command, double duration_s);
  // Advances to time_s with the commands issued so far (rounded to whole rate-loop ticks).
  void StepTo(double time_s);
  // Issues a command at the current time without advancing.
  void Issue(const BodyRateCommand& command);

  double time() const { return state_.time_s; }
  const SimState& state() const { return state_; }        // truth
  const SimState& estimate() const { return estimate_; }  // truth + estimate noise
  const std::vector<ContactEvent>& contacts() const { return contacts_; }
  SimResult result() const;
  const SimModel& model() const { return *model_; }

 private:
  struct TimedCommand {
    double effective_time_s = 0.0;
    BodyRateCommand command;
  };
  void RateLoopTick();
  void PhysicsStep();
  void RecordContacts(double time_s);
  void UpdateState();

  std::shared_ptr<const SimModel> model_;
  mjData_* data_ = nullptr;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  // Commands waiting for their latency: a ring buffer that only grows (no allocation once
  // it has reached the number of commands in flight).
  std::vector<TimedCommand> pending_;
  std::size_t pending_head_ = 0;
  std::size_t pending_size_ = 0;
  BodyRateCommand active_;
  Eigen::Vector4d rotor_speed_ = Eigen::Vector4d::Zero();
  Eigen::Vector4d rotor_speed_command_ = Eigen::Vector4d::Zero();
  Eigen::Vector4d applied_thrust_ = Eigen::Vector4d::Zero();
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  std::int64_t ticks_ = 0;

  SimState state_;
  SimState estimate_;
  SimResult stats_;
  std::vector<ContactEvent> contacts_;
  std::vector<char> touching_;      // by geom id: in contact in the previous step
  std::vector<int> touching_ids_;   // geoms set in touching_
  std::vector<int> current_ids_;    // scratch: geoms in contact in this step
};

}  // namespace needle
