#pragma once
// The fixed description of a simulation (model): the vehicle as a MuJoCo free rigid body and
// the world's obstacles as static MuJoCo geoms, compiled once from a generated MJCF string.
// Per-run state (mjData, rotor speeds, command queue, noise) lives in QuadrotorSim, so several
// simulations can share one SimModel.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/scenario/scenario.hpp"
#include "needle/sim/rotor_mixer.hpp"
#include "needle/sim/vehicle_params.hpp"

struct mjModel_;  // MuJoCo's model type, kept out of the public interface

namespace needle {

enum class SimIntegrator {
  // Classic 4th-order Runge-Kutta (MuJoCo "RK4"), the default: free flight is smooth, so
  // its own error is negligible at 1 ms; what remains comes from holding the drag and rotor
  // forces over a step (first order in h). 4 force evaluations per step (bench/sim_bench).
  kRungeKutta4,
  // MuJoCo's semi-implicit Euler: ~3x faster, first order.
  kSemiImplicitEuler,
};

struct SimOptions {
  double physics_step_s = 1e-3;  // must divide the rate-loop period (1 ms at 1 kHz)
  SimIntegrator integrator = SimIntegrator::kRungeKutta4;
  // A ground plane at this height (an obstacle like any other); none by default, because a
  // scenario's ground truth carries its own floor when it has one.
  std::optional<double> ground_z_m;
  std::uint64_t random_seed = 1;  // estimate noise and wind gusts
  // Contact onsets beyond this many are counted but not stored (bounded memory).
  std::size_t max_recorded_contacts = 1000;

  std::string Validate() const;  // empty when valid
};

// Obstacles to put in the world: the scenario's exact solids, and/or occupied voxels
// modelled as axis-aligned cubes of edge voxel_size_m centred on the given points (merged
// into boxes of the same union by MergeVoxels, scenario/voxel_boxes.hpp, one geom each).
struct SimObstacles {
  GroundTruth ground_truth;
  std::vector<Eigen::Vector3d> voxel_centers;
  double voxel_size_m = 0.1;
  std::size_t voxels_culled = 0;  // cloud points dropped by ObstaclesFromScenario
};

// The scenario's ground truth when it has one. A point-cloud-only scenario becomes voxels;
// there may be 1e5 of them, so only those within `keep_within_m` of some point of `keep_near`
// (e.g. samples of the reference path) are kept — a body that stays near its reference cannot
// touch the others. An empty `keep_near` keeps every voxel.
SimObstacles ObstaclesFromScenario(const Scenario& scenario,
                                   const std::vector<Eigen::Vector3d>& keep_near,
                                   double keep_within_m);
// Same, keeping the voxels near the reference trajectory (sampled every sample_step_s).
SimObstacles ObstaclesFromScenario(const Scenario& scenario, const Trajectory& reference,
                                   double keep_within_m, double sample_step_s = 0.05);

enum class ObstacleKind { kBox, kCylinder, kVoxel, kGround };
// Which obstacle a MuJoCo geom stands for: index into ground_truth.boxes, .cylinders or
// the boxes MergeVoxels(voxel_centers, voxel_size_m) makes (0 for the ground).
struct SimObstacleRef {
  ObstacleKind kind = ObstacleKind::kBox;
  std::size_t index = 0;
};

class SimModel {
 public:
  struct MjModelDeleter {
    void operator()(mjModel_* model) const;
  };

  const VehicleParams& vehicle() const { return vehicle_; }
  const SimOptions& options() const { return options_; }
  const RotorMixer& mixer() const { return mixer_; }
  std::size_t obstacle_geom_count() const { return obstacles_.size(); }
  // The obstacle behind a MuJoCo geom id; nullopt for the vehicle's own geom.
  std::optional<SimObstacleRef> obstacle_of_geom(int geom_id) const;
  int physics_steps_per_tick() const { return steps_per_tick_; }

  // MuJoCo handles, for QuadrotorSim.
  const mjModel_* mujoco() const { return model_.get(); }
  int body_id() const { return body_id_; }
  int hull_geom_id() const { return hull_geom_id_; }
  int accelerometer_adr() const { return accelerometer_adr_; }

 private:
  friend struct SimModelBuilder;
  SimModel(const VehicleParams& vehicle, const SimOptions& options)
      : vehicle_(vehicle), options_(options), mixer_(vehicle) {}

  VehicleParams vehicle_;
  SimOptions options_;
  RotorMixer mixer_;
  std::unique_ptr<mjModel_, MjModelDeleter> model_;
  std::vector<SimObstacleRef> obstacles_;  // by geom id, for ids < obstacle count
  int steps_per_tick_ = 1;
  int body_id_ = -1;
  int hull_geom_id_ = -1;
  int accelerometer_adr_ = 0;
};

struct SimModelResult {
  Status status = Status::kInvalidInput;
  std::string message;
  std::shared_ptr<const SimModel> model;  // set on success
  std::size_t obstacle_geoms = 0;
  double build_time_s = 0.0;
};

// Entry point: compile the MuJoCo model. Invalid params/options or a MuJoCo compile error
// give kInvalidInput with the reason.
SimModelResult BuildSimModel(const VehicleParams& vehicle, const SimObstacles& obstacles,
                             const SimOptions& options = {});

// The generated MJCF (for inspection and the tests).
std::string SimModelXml(const VehicleParams& vehicle, const SimObstacles& obstacles,
                        const SimOptions& options);

}  // namespace needle
