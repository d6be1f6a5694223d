#pragma once
// Reference sampling for the DF-MPC (paper sec. 4): the planned trajectory sampled at the
// controller's prediction instants t + k dt, k = 0..N, with the trajectory's yaw.
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "needle/core/state.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {

// One reference instant: p, v, a, j and yaw (State), plus the yaw rate for Eq. 33.
struct ReferenceSample {
  State state;
  double yaw_rate_radps = 0.0;
};

struct ReferenceOptions {
  int horizon_steps = 16;              // N (paper sec. 5.3); N + 1 samples are produced
  double step_s = 0.15;                // dt between samples (paper sec. 5.3)
  double min_heading_speed_mps = 0.1;  // below this horizontal speed the yaw is held
  // The yaw is taken modulo this period, at the value nearest the previous sample's: the
  // body is a cuboid, which occupies the same space after a half turn about its z axis, so
  // the heading yaw psi and psi + pi are equally safe, and a velocity that reverses (its
  // heading turns by pi, e.g. a refined run that backs up before it leaves) does not ask
  // the vehicle for a half turn. 2 pi: the heading itself. Must divide 2 pi
  // (docs/design.md#yaw-symmetry).
  double yaw_symmetry_period_rad = std::numbers::pi;

  std::string Validate() const;
};

// Samples a trajectory (copied at construction; the sampler is a reusable workspace whose
// Sample() allocates nothing).
class ReferenceSampler {
 public:
  // Throws std::invalid_argument for invalid options or an empty trajectory.
  ReferenceSampler(Trajectory trajectory, const ReferenceOptions& options = {});

  // Samples at time_s + k * step_s, k = 0..N. Past the trajectory's end the final position
  // is held with zero velocity, acceleration and jerk. A trajectory that carries its yaw
  // (every segment's PolynomialSegment::yaw) gives it, with its rate, taken modulo
  // yaw_symmetry_period_rad nearest the previous sample (sample 0: nearest the anchor);
  // otherwise the yaw follows the horizontal
  // heading atan2(v_y, v_x) (YawFollowingHeading, with its rate) and is unwrapped so that
  // sample 0 lies within half a yaw_symmetry_period_rad of `anchor_yaw_rad` (e.g. the
  // vehicle's current yaw) and each sample within half a period of the previous one; where the heading is undefined (slow, hovering,
  // after the end) the previous yaw (for sample 0: the anchor) is held with zero rate.
  // The span stays valid until the next call.
  std::span<const ReferenceSample> Sample(double time_s, double anchor_yaw_rad);

  const Trajectory& trajectory() const { return trajectory_; }
  const ReferenceOptions& options() const { return options_; }

 private:
  Trajectory trajectory_;
  ReferenceOptions options_;
  bool has_yaw_ = false;  // the trajectory carries its yaw: the reference uses it
  std::vector<ReferenceSample> samples_;
};

// The angle equal to `angle` modulo `period` (default 2 pi) that lies within period / 2 of
// `reference`.
double UnwrapNear(double angle, double reference, double period = 2.0 * std::numbers::pi);

}  // namespace needle
