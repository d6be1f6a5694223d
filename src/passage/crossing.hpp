#pragma once
// The crossing of one Att-SFC (passage.hpp): a constant-acceleration primitive at a constant
// attitude, designed by a small QP for each candidate (a_p, T). Private to the passage stage.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/core/trajectory.hpp"

namespace needle::passage_detail {

struct Crossing {
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // a_p
  Eigen::Vector3d mid_position = Eigen::Vector3d::Zero();  // p_m at t = 0
  Eigen::Vector3d mid_velocity = Eigen::Vector3d::Zero();  // v_m
  double duration_s = 0.0;                                 // T
  double yaw_rad = 0.0;                                    // psi_p
  double margin_m = 0.0;  // exact least room between the body and an Att-SFC face

  Eigen::Vector3d StartPosition() const;
  Eigen::Vector3d StartVelocity() const;
  Eigen::Vector3d EndPosition() const;
  Eigen::Vector3d EndVelocity() const;
  // On local time [0, T]: kAttitudeAware, the passage's corridor index, the constant yaw.
  PolynomialSegment Segment(std::size_t corridor_index) const;
};

// The regions a crossing of one duration lives in: the Att-SFC, and the Pos-SFCs (shrunk by
// d_safe + entry margin) it starts and ends in. Holds the QP for that duration, whose rows
// do not depend on a_p, so that every acceleration candidate is one solve.
class CrossingDesigner {
 public:
  CrossingDesigner(const HPolytope& passage, const HPolytope& entry, const HPolytope& exit,
                   double entry_clearance_m, double duration_s, int face_samples);
  ~CrossingDesigner();
  CrossingDesigner(const CrossingDesigner&) = delete;
  CrossingDesigner& operator=(const CrossingDesigner&) = delete;

  // The crossing for acceleration a_p and yaw psi_p that leaves the most room (up to
  // target_margin_m) with its velocity nearest reference_velocity; nullopt when the QP is
  // infeasible or the exact room is below min_margin_m. max_speed_mps bounds every
  // velocity component along the crossing.
  // recovery_drop_m: the vertical room the motion before and after the crossing needs below
  // (a_p,z < 0: the crossing starts rising and ends falling) or above (a_p,z > 0) its ends,
  // beyond the clearance (RecoveryDrop).
  std::optional<Crossing> Design(const Eigen::Vector3d& acceleration, double yaw_rad,
                                 const BodyShape& body, const Eigen::Vector3d& reference_position,
                                 const Eigen::Vector3d& reference_velocity, double max_speed_mps,
                                 double target_margin_m, double min_margin_m, double recovery_drop_m);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The height a vehicle moving vertically at speed w with vertical acceleration a_z loses (or
// gains) before it moves the other way, when its acceleration turns, at jerk j, to
// recovery_acceleration the other way: the ramp time (|a_z| + recovery) / j at up to w, then
// braking w^2 / (2 recovery). An estimate (a straight ramp), used as room to leave.
double RecoveryDrop(double speed_mps, double vertical_acceleration_mps2, double recovery_acceleration_mps2,
                    double jerk_mps3);

// Least room over t in [-T/2, T/2] between the body (rotation R) and the faces of `polytope`,
// exact: per face the maximum of the quadratic n^T p(t) + h_f - b_f.
double CrossingRoom(const Crossing& crossing, const Eigen::Matrix3d& rotation, const BodyShape& body,
                    const HPolytope& polytope);

// The least and greatest d^T p over `polytope` shrunk by `clearance_m` (both nullopt when
// that region is empty).
std::optional<std::pair<double, double>> ExtentAlong(const HPolytope& polytope, double clearance_m,
                                                     const Eigen::Vector3d& direction);

}  // namespace needle::passage_detail
