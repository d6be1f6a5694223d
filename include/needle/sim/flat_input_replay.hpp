#pragma once
// Open-loop commands from a planned trajectory: the flat inputs (collective thrust and body
// rates, paper Eq. 32-33 via ComputeFlatState) at time t, yaw following the heading (sec.
// 3.1). For open-loop tests of the simulator and as feed-forward for a controller.
//
// Optionally the vehicle's drag is fed forward: the thrust must also cancel the drag, so the
// flat map is applied to a_eff = a - F_drag(v)/m (and its derivative for the jerk), with the
// rotor drag taken in the plane normal to the drag-free thrust direction — a first-order
// form of the drag-aware flatness of Faessler et al. 2018 (exact for a level vehicle).
#include <Eigen/Core>

#include "needle/core/state.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/sim/quadrotor_sim.hpp"
#include "needle/sim/vehicle_params.hpp"

namespace needle {

struct FlatInputReplayOptions {
  // Mass-normalised drag to feed forward (0: none). FromVehicle fills them from a vehicle.
  double rotor_drag_per_s = 0.0;       // k_h / m, in the rotor plane
  double body_drag_per_m = 0.0;        // c / m of the quadratic body drag
  double fallback_yaw_rad = 0.0;       // yaw while hovering (no heading)
  double min_heading_speed_mps = 0.1;  // below this horizontal speed, yaw is held

  static FlatInputReplayOptions FromVehicle(const VehicleParams& vehicle);
  std::string Validate() const;  // empty when valid
};

class FlatInputReplay {
 public:
  // Throws std::invalid_argument for an empty trajectory or invalid options.
  FlatInputReplay(Trajectory trajectory, const FlatInputReplayOptions& options = {});

  // The command for time t (clamped to the trajectory; the final state is held after it).
  BodyRateCommand CommandAt(double t) const;
  // Reference flat state at t, yaw included (for Reset and error measurement).
  State ReferenceAt(double t) const;
  double YawRateAt(double t) const;
  // The reference at t with the acceleration and jerk the thrust must produce (drag fed
  // forward), for QuadrotorSim::Reset(TrimStateAt(t), YawRateAt(t)): open
  // loop, the commands only rotate the vehicle, so it must start at the attitude they assume.
  State TrimStateAt(double t) const;

  const Trajectory& trajectory() const { return trajectory_; }

 private:
  Trajectory trajectory_;
  FlatInputReplayOptions options_;
};

}  // namespace needle
