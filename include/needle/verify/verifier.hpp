#pragma once
// The independent safety verifier: the oracle every test and benchmark trusts. It shares
// no code with the planner's collision checks (no HPolytope, corridor, collision/ or map/
// code): the body is an fcl::Convex, the world the scenario's ground-truth primitives in
// an FCL broadphase, and the attitude comes from the vehicle model of core/flatness.hpp with
// the yaw the trajectory carries (docs/design.md#verifier).
//
// Continuity: at every junction p, v, a and the yaw and its rate must agree to
// continuity_tolerance; the first junction that does not is named. A jump in p or v fails
// ok(); a jump in a or the yaw fails flyable(). Where the attitude jumps, the rotation
// between the two poses is swept and checked for collision like any other pose.
//
// Collision and clearance (sampling in time, with a proven bound on body motion)
// ---------------------------------------------------------------------------------
// A body point b (|b| <= r_s, r_s = BodyShape::bounding_radius) is at x(t) = p(t) + R(t) b,
// so |x'| = |v + R [omega]_x b| <= |v| + |omega| r_s and over a step [t0, t1], h = t1 - t0,
//   displacement <= h (V + r_s W),
// with bounds over the step (A, J: the segment's exact max |a|, |j|):
//   V = (|v(t0)| + |v(t1)| + A h) / 2                       (|v| is A-Lipschitz)
//   c >= c_lo = (c(t0) + c(t1) - J h) / 2                   (c = |a + g e3| is J-Lipschitz)
//   |omega_xy| <= J / c_lo = Omega                         (Eq. 33)
//   |psi'| <= Psi, the yaw's exact rate maximum over the step
//   |x_c . z_b| <= s = max over t0, t1 + (Omega + Psi) h / 2
//   |omega_z| <= (Psi + s Omega) / sqrt(1 - s^2),   W = Omega + |omega_z| bound
// (flatness.hpp's omega_z). Every accepted step also has the largest vertex displacement
// between the poses at t0 and t1 within the same target. Steps never cross a segment end.
//
// The step target is chosen by conservative advancement: with d_k the signed clearance at
// sample k and m the smallest clearance seen so far (seeded by a coarse pass at
// kSeedStepFactor * max_step_m), the next sample is placed where no body point can have
// moved more than
//   D_k = max(max_step_m, d_k - max(m, 0)).
// Hence on every step the clearance stays >= min(d_k - max_step_m, max(m, 0)), so the true
// minimum clearance c* over the whole trajectory satisfies
//   min_clearance_m - max_step_m <= c* <= min_clearance_m
// (the upper bound because each sample is an exact FCL distance), a penetration deeper
// than max_step_m is never missed, and the first colliding sample lies within one
// max_step_m of body motion after the true entry. Far from obstacles the steps grow with
// the clearance, which is what makes the verifier fast.
//
// Clearance is the signed distance between the body and the nearest primitive, from FCL's
// own GJK (distance) and EPA (penetration depth, negative) in GJKSolver_indep; libccd is
// avoided (its distance overestimates for face-aligned boxes, its EPA can hang). The EPA
// depth is exact for shallow penetrations and may understate deep ones. For a voxel map
// (GroundTruthFromCloud) a negative value is the depth into one box of merged voxels, a
// lower bound on the depth into the union. Touching (d <= 0) counts as a collision.
//
// Limits (exact at polynomial extrema, not sampled)
// --------------------------------------------------
// Per segment: per-axis |v_i|, |a_i|, |j_i| at the segment's end points and at the real
// roots of their derivatives; thrust c = |a + g e3| from the roots of d/dt c^2 = 2 (a+g e3).j;
// tilt atan2(|a_xy|, a_z + g) (= TiltAngle of the flatness attitude) at the roots of
// (a_z + g)(a_xy . j_xy) - |a_xy|^2 j_z, where d tilt/dt changes sign; the yaw rate at the
// roots of the cubic yaw's second derivative. The reported norm maxima (speed,
// acceleration, jerk) come the same way from |q|^2. The body rate |omega| is sampled every
// rate_sample_step_s (it is not polynomial); it and the yaw rate are judged against the limits
// only for a trajectory that carries its yaw. A thrust below min_thrust_acc_mps2 (including
// the singular c ~ 0 where flatness has no attitude) is a "thrust_min" violation; NaN is
// never produced. One violation is reported per segment and quantity (at the segment's worst
// time), at most max_violations_per_quantity each.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/scenario/scenario.hpp"

namespace needle {

struct VerifyOptions {
  // Largest motion of any body point between consecutive samples where the clearance is
  // near its minimum: the accuracy of min_clearance_m (see the header comment), m.
  double max_step_m = 0.01;
  // A trajectory whose min clearance is below this fails (clearance_ok), m. 0 = no contact.
  double min_clearance_required_m = 0.0;
  VehicleLimits limits;
  // Relative tolerance on every limit: value > limit * (1 + limit_tolerance) violates.
  double limit_tolerance = 1e-6;
  bool check_limits = true;  // false: skip the limit checks (limits_ok stays true)
  // Continuity: junctions whose p, v, a (per axis) or yaw, yaw rate differ by more than
  // continuity_tolerance are discontinuous (VerifyResult::continuous, flyable()).
  double continuity_tolerance = 1e-6;
  // Sweep the rotation at a junction where the attitude jumps (header comment); false: only
  // the poses on both sides are checked, as the paper's model takes the flip (the search's
  // own output, checked as a stage of the pipeline).
  bool sweep_attitude_jumps = true;
  double rate_sample_step_s = 0.005;  // body-rate and attitude-change samples
  // Yaw of a trajectory that carries none (every segment without PolynomialSegment::yaw):
  // follow the horizontal heading of the velocity (paper sec. 3.1), falling back to
  // yaw_fallback_rad below heading_min_speed_mps; or hold yaw_fallback_rad throughout.
  bool yaw_follows_heading = true;
  double yaw_fallback_rad = 0.0;
  double heading_min_speed_mps = 0.1;
  std::size_t max_violations_per_quantity = 8;  // >= 1
  // Safety cap on the number of collision samples; exceeding it is reported as an
  // invalid input (the trajectory is not verified), never silently truncated.
  std::size_t max_samples = 10'000'000;

  // Empty when valid; otherwise names the offending field and the broken constraint.
  std::string Validate() const;
};

struct LimitViolation {
  // "velocity", "acceleration", "jerk" (per axis), "thrust_min", "thrust_max", "tilt",
  // "yaw_rate", "body_rate".
  std::string quantity;
  double time_s = 0.0;  // global trajectory time of the segment's worst value
  double value = 0.0;   // |component| for per-axis quantities, m/s^x; thrust m/s^2; tilt rad
  double limit = 0.0;
};

// Which ground-truth primitive a clearance refers to.
struct ObstacleRef {
  enum class Kind { kBox, kCylinder };
  Kind kind = Kind::kBox;
  std::size_t index = 0;  // into GroundTruth::boxes or ::cylinders
};

struct VerifyResult {
  // kSuccess when the verification ran (the verdict is in ok()); kInvalidInput for invalid
  // options or too many samples, with the reason in message.
  Status status = Status::kSuccess;
  std::string message;

  bool collision_free = true;
  bool clearance_ok = true;  // min_clearance_m >= min_clearance_required_m
  // Signed, m: negative = penetration depth. +infinity when the ground truth is empty.
  double min_clearance_m = 0.0;
  double min_clearance_time_s = 0.0;
  Eigen::Vector3d min_clearance_position = Eigen::Vector3d::Zero();  // body origin then
  std::optional<ObstacleRef> min_clearance_obstacle;
  std::optional<double> first_collision_time_s;  // first sample with clearance <= 0

  bool limits_ok = true;
  std::vector<LimitViolation> violations;
  double max_speed_mps = 0.0;    // max |v| (norm), exact
  double max_acc_mps2 = 0.0;     // max |a| (norm, without gravity), exact
  double max_jerk_mps3 = 0.0;    // max |j| (norm), exact
  double max_tilt_rad = 0.0;     // exact
  double min_thrust_acc_mps2 = 0.0;  // min |a + g e3|, exact
  double max_thrust_acc_mps2 = 0.0;  // max |a + g e3|, exact
  // Largest |a(t+) - a(t-)| at a junction of segments: an acceleration step is an attitude
  // step the vehicle cannot fly (an acceleration-controlled search produces them by design,
  // sec. 3.2.3).
  double max_acceleration_jump_mps2 = 0.0;
  double max_acceleration_jump_time_s = 0.0;
  // Continuity (header comment): the first discontinuity, named, when there is one.
  // motion_continuous: p and v agree at every junction (a jump there is no motion at all);
  // continuous: p, v, a, the yaw and its rate agree (the vehicle can fly it).
  bool motion_continuous = true;
  bool continuous = true;
  std::string discontinuity;
  std::size_t swept_junctions = 0;  // junctions whose attitude jump was swept
  bool starts_at_rest = false;      // v = a = 0 at t = 0 (to continuity_tolerance)
  bool ends_at_rest = false;        // and at the end
  double max_body_rate_radps = 0.0;     // |omega|, sampled (rate_sample_step_s)
  double max_yaw_rate_radps = 0.0;      // exact
  double max_attitude_change_per_10ms_rad = 0.0;  // angle of R(t)^T R(t + 10 ms), sampled; at
                                                  // a jump, the jump itself
  bool yaw_given = false;  // the trajectory carried its yaw

  std::size_t samples = 0;  // collision samples (distance queries), seed pass included
  // Steps accepted at the minimum time step because the pose jumps there (an attitude
  // discontinuity, e.g. the yaw switching from its fallback to the heading at
  // heading_min_speed_mps); both sides of such a jump are checked.
  std::size_t attitude_discontinuities = 0;
  // Poses where flatness has no attitude (thrust ~ 0, or body z along the heading): the
  // last attitude is held there, and a thrust_min or tilt violation is reported.
  std::size_t singular_attitude_samples = 0;
  double time_ms = 0.0;  // wall time of VerifyTrajectory

  // ok (safe): no contact (attitude jumps swept), the clearance and the limits held, and p, v
  // continuous. flyable: ok and continuous in a and the yaw too, so a jerk-limited vehicle can
  // follow it.
  bool ok() const {
    return status == Status::kSuccess && collision_free && clearance_ok && limits_ok && motion_continuous;
  }
  bool flyable() const { return ok() && continuous; }
};

// Throws std::invalid_argument for an empty trajectory. Invalid options are returned as
// status kInvalidInput with the reason in message.
VerifyResult VerifyTrajectory(const Trajectory& trajectory, const BodyShape& body,
                              const GroundTruth& ground_truth, const VerifyOptions& options);

// A ground truth for maps that only have a point cloud: each point is the centre of an
// occupied voxel, an axis-aligned box of edge resolution_m; the voxels are deduplicated and
// merged into larger boxes of the same union (MergeVoxels, scenario/voxel_boxes.hpp). Throws
// std::invalid_argument for a non-positive or non-finite resolution, a non-finite point or a
// coordinate beyond +-kMaxVoxelCoordinateM (1e9 m).
GroundTruth GroundTruthFromCloud(const std::vector<Eigen::Vector3d>& points, double resolution_m);

}  // namespace needle
