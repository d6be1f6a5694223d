#include "needle/sim/quadrotor_sim.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "needle/core/flatness.hpp"

namespace needle {
namespace {

// A command issued at t acts from the first rate-loop tick at or after t + latency; this
// tolerance keeps "at" robust to the rounding of t.
constexpr double kTickTimeTolerance = 1e-9;
constexpr std::size_t kInitialCommandSlots = 16;

bool AllFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

Eigen::Quaterniond SmallRotation(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0.0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation_vector / angle));
}

}  // namespace

double SimState::yaw() const {
  const Eigen::Matrix3d R = rotation();
  return std::atan2(R(1, 0), R(0, 0));
}

State SimState::AsState() const {
  State s;
  s.position = position_m;
  s.velocity = velocity_mps;
  s.acceleration = acceleration_mps2;
  s.yaw = yaw();
  return s;
}

QuadrotorSim::QuadrotorSim(std::shared_ptr<const SimModel> model) : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("QuadrotorSim: model is null");
  data_ = mj_makeData(model_->mujoco());
  if (data_ == nullptr) throw std::runtime_error("QuadrotorSim: MuJoCo could not allocate data");
  const auto ngeom = static_cast<std::size_t>(model_->mujoco()->ngeom);
  touching_.assign(ngeom, 0);
  // At most one entry per contact MuJoCo can report: never reallocates in the loop.
  const auto max_contacts = static_cast<std::size_t>(model_->mujoco()->nconmax);
  touching_ids_.reserve(max_contacts);
  current_ids_.reserve(max_contacts);
  contacts_.reserve(model_->options().max_recorded_contacts);
  Reset(State{});
}

QuadrotorSim::~QuadrotorSim() { mj_deleteData(data_); }

void QuadrotorSim::Reset(const State& initial, double yaw_rate_radps) {
  if (!AllFinite(initial.position) || !AllFinite(initial.velocity) ||
      !AllFinite(initial.acceleration) || !AllFinite(initial.jerk) || !std::isfinite(initial.yaw) ||
      !std::isfinite(yaw_rate_radps)) {
    throw std::invalid_argument("QuadrotorSim::Reset: initial state must be finite");
  }
  const VehicleParams& vehicle = model_->vehicle();
  const mjModel* m = model_->mujoco();
  mj_resetData(m, data_);

  const FlatState flat =
      ComputeFlatState({initial.acceleration, initial.jerk, initial.yaw, yaw_rate_radps});
  Eigen::Matrix3d rotation;
  Eigen::Vector3d rates;
  double thrust_acc = (initial.acceleration + kGravity * Eigen::Vector3d::UnitZ()).norm();
  if (flat.status == FlatnessStatus::kOk) {
    rotation = flat.rotation;
    rates = flat.body_rates;
    thrust_acc = flat.thrust_acc;
  } else {
    // No thrust direction (free fall) or no heading: level at the yaw, turning at its rate.
    rotation = Eigen::AngleAxisd(initial.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    rates = Eigen::Vector3d(0.0, 0.0, yaw_rate_radps);
  }
  if (thrust_acc > vehicle.MaxThrustAccMps2()) {
    throw std::invalid_argument("QuadrotorSim::Reset: initial thrust exceeds the vehicle maximum");
  }
  const Eigen::Quaterniond q(rotation);
  for (int i = 0; i < 3; ++i) {
    data_->qpos[i] = initial.position(i);
    data_->qvel[i] = initial.velocity(i);
    data_->qvel[3 + i] = rates(i);
  }
  data_->qpos[3] = q.w();
  data_->qpos[4] = q.x();
  data_->qpos[5] = q.y();
  data_->qpos[6] = q.z();

  // Trim: the rotors already give the thrust and the gyroscopic torque of steady rotation.
  const Eigen::Vector3d J = vehicle.inertia_kgm2;
  const Eigen::Vector3d torque = rates.cross(J.cwiseProduct(rates));
  const MixerOutput mix = model_->mixer().Mix(vehicle.mass_kg * thrust_acc, torque);
  const double kf = vehicle.rotor.thrust_coefficient_n_per_radps2;
  rotor_speed_ = (mix.rotor_thrust_n / kf).cwiseSqrt();
  rotor_speed_command_ = rotor_speed_;
  applied_thrust_ = mix.rotor_thrust_n;
  for (int i = 0; i < 4; ++i) data_->ctrl[i] = applied_thrust_(i);

  active_ = BodyRateCommand{thrust_acc, rates};
  pending_head_ = 0;
  pending_size_ = 0;
  ticks_ = 0;
  rng_.seed(model_->options().random_seed);
  normal_.reset();
  gust_ = Eigen::Vector3d::Zero();
  if (vehicle.wind.gust_std_mps > 0.0) {
    // Start the gust in its stationary distribution.
    for (int i = 0; i < 3; ++i) gust_(i) = vehicle.wind.gust_std_mps * normal_(rng_);
  }
  stats_ = SimResult{};
  contacts_.clear();
  for (int id : touching_ids_) touching_[static_cast<std::size_t>(id)] = 0;
  touching_ids_.clear();
  UpdateState();
}

void QuadrotorSim::Issue(const BodyRateCommand& command) {
  if (!std::isfinite(command.thrust_acc_mps2) || !AllFinite(command.body_rates_radps)) {
    throw std::invalid_argument("QuadrotorSim: command must be finite");
  }
  if (pending_size_ == pending_.size()) {
    // Full: unroll into a larger buffer, oldest first.
    std::vector<TimedCommand> grown;
    grown.reserve(std::max<std::size_t>(kInitialCommandSlots, 2 * pending_.size()));
    for (std::size_t i = 0; i < pending_size_; ++i) {
      grown.push_back(pending_[(pending_head_ + i) % pending_.size()]);
    }
    grown.resize(grown.capacity());
    pending_ = std::move(grown);
    pending_head_ = 0;
  }
  pending_[(pending_head_ + pending_size_) % pending_.size()] = {
      time() + model_->vehicle().command_latency_s, command};
  ++pending_size_;
}

void QuadrotorSim::Step(const BodyRateCommand& command, double duration_s) {
  if (!std::isfinite(duration_s) || duration_s < 0.0) {
    throw std::invalid_argument("QuadrotorSim::Step: duration_s must be finite and >= 0");
  }
  Issue(command);
  StepTo(time() + duration_s);
}

void QuadrotorSim::StepTo(double time_s) {
  if (!std::isfinite(time_s)) throw std::invalid_argument("QuadrotorSim::StepTo: time not finite");
  const double tick_s = 1.0 / model_->vehicle().rate_controller.rate_hz;
  const std::int64_t target = std::llround(time_s / tick_s);
  while (ticks_ < target) RateLoopTick();
  UpdateState();
}

void QuadrotorSim::RateLoopTick() {
  const VehicleParams& vehicle = model_->vehicle();
  const double tick_s = 1.0 / vehicle.rate_controller.rate_hz;
  const double now = static_cast<double>(ticks_) * tick_s;
  while (pending_size_ > 0 &&
         pending_[pending_head_].effective_time_s <= now + kTickTimeTolerance) {
    active_ = pending_[pending_head_].command;
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_size_;
  }

  // Body-rate loop: P on the rate error scaled by the inertia, plus the gyroscopic term as
  // feed-forward, so the closed rate loop is diag(K) first-order up to the rotor lag.
  Eigen::Vector3d gyro(data_->qvel[3], data_->qvel[4], data_->qvel[5]);
  const double gyro_std = vehicle.estimate_noise.body_rate_std_radps;
  if (gyro_std > 0.0) {
    for (int i = 0; i < 3; ++i) gyro(i) += gyro_std * normal_(rng_);
  }
  const Eigen::Vector3d& J = vehicle.inertia_kgm2;
  const Eigen::Vector3d torque =
      J.cwiseProduct(vehicle.rate_controller.gain_per_s.cwiseProduct(active_.body_rates_radps - gyro)) +
      gyro.cross(J.cwiseProduct(gyro));
  const double collective = vehicle.mass_kg * std::max(active_.thrust_acc_mps2, 0.0);
  const MixerOutput mix = model_->mixer().Mix(collective, torque);
  stats_.yaw_reduced_ticks += mix.yaw_reduced ? 1 : 0;
  stats_.collective_shifted_ticks += mix.collective_shifted ? 1 : 0;
  stats_.roll_pitch_reduced_ticks += mix.roll_pitch_reduced ? 1 : 0;
  rotor_speed_command_ =
      (mix.rotor_thrust_n / vehicle.rotor.thrust_coefficient_n_per_radps2)
          .cwiseSqrt()
          .cwiseMax(vehicle.rotor.min_speed_radps)
          .cwiseMin(vehicle.rotor.max_speed_radps);

  // Ornstein-Uhlenbeck gust, exact discretisation over one tick.
  const double gust_std = vehicle.wind.gust_std_mps;
  if (gust_std > 0.0) {
    const double decay = std::exp(-tick_s / vehicle.wind.gust_time_constant_s);
    const double drive = gust_std * std::sqrt(1.0 - decay * decay);
    for (int i = 0; i < 3; ++i) gust_(i) = decay * gust_(i) + drive * normal_(rng_);
  }

  for (int s = 0; s < model_->physics_steps_per_tick(); ++s) PhysicsStep();
  ++ticks_;
  ++stats_.rate_loop_ticks;
}

void QuadrotorSim::PhysicsStep() {
  const VehicleParams& vehicle = model_->vehicle();
  const mjModel* m = model_->mujoco();
  const double h = model_->options().physics_step_s;
  const double tau = vehicle.rotor.time_constant_s;
  const double kf = vehicle.rotor.thrust_coefficient_n_per_radps2;

  // Rotor speed w' = (w_c - w) / tau, solved exactly over the step; the actuators get the
  // step's mean thrust k_f <w^2>, so the thrust impulse is exact whatever the step size:
  // with e = w0 - w_c, <w^2> = w_c^2 + 2 w_c e tau (1 - d) / h + e^2 tau (1 - d^2) / (2 h).
  const double decay = std::exp(-h / tau);
  for (int i = 0; i < 4; ++i) {
    const double wc = rotor_speed_command_(i);
    const double e = rotor_speed_(i) - wc;
    const double mean_sq = wc * wc + 2.0 * wc * e * tau * (1.0 - decay) / h +
                           e * e * tau * (1.0 - decay * decay) / (2.0 * h);
    applied_thrust_(i) = kf * mean_sq;
    data_->ctrl[i] = applied_thrust_(i);
    rotor_speed_(i) = wc + e * decay;
  }

  // Aerodynamics on the air-relative velocity, held over the step: rotor drag
  // -R D R^T v_r (Faessler et al. 2018) and quadratic body drag, at the centre of mass.
  const Eigen::Quaterniond q(data_->qpos[3], data_->qpos[4], data_->qpos[5], data_->qpos[6]);
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  const Eigen::Vector3d velocity(data_->qvel[0], data_->qvel[1], data_->qvel[2]);
  const Eigen::Vector3d air = velocity - (vehicle.wind.mean_mps + gust_);
  const Eigen::Vector3d drag_coeff(vehicle.aero.rotor_drag_horizontal_nspm,
                                   vehicle.aero.rotor_drag_horizontal_nspm,
                                   vehicle.aero.rotor_drag_vertical_nspm);
  const Eigen::Vector3d force = -R * drag_coeff.cwiseProduct(R.transpose() * air) -
                                vehicle.aero.body_drag_ns2pm2 * air.norm() * air;
  mjtNum* wrench = data_->xfrc_applied + 6 * model_->body_id();
  for (int i = 0; i < 3; ++i) {
    wrench[i] = force(i);
    wrench[3 + i] = 0.0;
  }

  const double step_start_s =
      static_cast<double>(ticks_) / vehicle.rate_controller.rate_hz +
      static_cast<double>(stats_.physics_steps % model_->physics_steps_per_tick()) * h;
  mj_step(m, data_);
  // mj_step detects contacts at the state it starts from.
  RecordContacts(step_start_s);
  ++stats_.physics_steps;
}

void QuadrotorSim::RecordContacts(double time_s) {
  constexpr char kPrevious = 1;
  constexpr char kCurrent = 2;
  const int hull = model_->hull_geom_id();
  current_ids_.clear();
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    const int other = c.geom1 == hull ? c.geom2 : (c.geom2 == hull ? c.geom1 : -1);
    if (other < 0) continue;
    const std::optional<SimObstacleRef> obstacle = model_->obstacle_of_geom(other);
    if (!obstacle) continue;
    const double penetration = std::max(0.0, -c.dist);
    stats_.max_penetration_m = std::max(stats_.max_penetration_m, penetration);
    char& flag = touching_[static_cast<std::size_t>(other)];
    if (flag == kCurrent) continue;
    if (flag != kPrevious) {  // onset
      ++stats_.contact_count;
      if (!stats_.first_contact_time_s) stats_.first_contact_time_s = time_s;
      if (contacts_.size() < model_->options().max_recorded_contacts) {
        ContactEvent event;
        event.time_s = time_s;
        event.obstacle = *obstacle;
        event.position_m = Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
        event.normal = Eigen::Vector3d(c.frame[0], c.frame[1], c.frame[2]);
        event.penetration_m = penetration;
        contacts_.push_back(event);
      }
    }
    flag = kCurrent;
    current_ids_.push_back(other);
  }
  for (int id : touching_ids_) {
    char& flag = touching_[static_cast<std::size_t>(id)];
    if (flag == kPrevious) flag = 0;  // the touch ended
  }
  for (int id : current_ids_) touching_[static_cast<std::size_t>(id)] = kPrevious;
  std::swap(touching_ids_, current_ids_);
  if (!touching_ids_.empty()) ++stats_.contact_steps;
}

void QuadrotorSim::UpdateState() {
  const VehicleParams& vehicle = model_->vehicle();
  const mjModel* m = model_->mujoco();
  // Recompute the derived quantities (the accelerometer) at the current state and inputs.
  mj_forward(m, data_);
  SimState& s = state_;
  s.time_s = static_cast<double>(ticks_) / vehicle.rate_controller.rate_hz;
  s.position_m = Eigen::Vector3d(data_->qpos[0], data_->qpos[1], data_->qpos[2]);
  s.velocity_mps = Eigen::Vector3d(data_->qvel[0], data_->qvel[1], data_->qvel[2]);
  s.attitude =
      Eigen::Quaterniond(data_->qpos[3], data_->qpos[4], data_->qpos[5], data_->qpos[6]).normalized();
  s.body_rates_radps = Eigen::Vector3d(data_->qvel[3], data_->qvel[4], data_->qvel[5]);
  const mjtNum* acc = data_->sensordata + model_->accelerometer_adr();
  const Eigen::Vector3d specific_force(acc[0], acc[1], acc[2]);  // body frame
  s.acceleration_mps2 = s.attitude * specific_force - kGravity * Eigen::Vector3d::UnitZ();
  s.rotor_speeds_radps = rotor_speed_;
  s.rotor_thrusts_n = vehicle.rotor.thrust_coefficient_n_per_radps2 * rotor_speed_.cwiseAbs2();
  s.wind_mps = vehicle.wind.mean_mps + gust_;
  stats_.simulated_time_s = s.time_s;

  estimate_ = state_;
  const EstimateNoiseParams& noise = vehicle.estimate_noise;
  const auto draw = [&](double std_dev) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    if (std_dev > 0.0) {
      for (int i = 0; i < 3; ++i) v(i) = std_dev * normal_(rng_);
    }
    return v;
  };
  estimate_.position_m += draw(noise.position_std_m);
  estimate_.velocity_mps += draw(noise.velocity_std_mps);
  estimate_.attitude = (estimate_.attitude * SmallRotation(draw(noise.attitude_std_rad))).normalized();
  estimate_.body_rates_radps += draw(noise.body_rate_std_radps);
  // What the vehicle knows of its acceleration: the accelerometer in its estimated attitude
  // (the truth's when neither is noisy).
  if (noise.attitude_std_rad > 0.0 || noise.accelerometer_std_mps2 > 0.0) {
    estimate_.acceleration_mps2 =
        estimate_.attitude * (specific_force + draw(noise.accelerometer_std_mps2)) -
        kGravity * Eigen::Vector3d::UnitZ();
  }
}

SimResult QuadrotorSim::result() const { return stats_; }

}  // namespace needle
