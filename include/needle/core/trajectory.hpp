#pragma once
// Piecewise polynomial translational trajectories, the common currency of the
// pipeline: the search produces one, refinement rewrites parts of it, the verifier
// and the controller consume it.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "needle/core/segment_type.hpp"
#include "needle/core/state.hpp"

namespace needle {

// One polynomial piece p(t) = sum_k c_k t^k on local time t in [0, duration],
// any degree. Column k of `coefficients` is c_k.
class PolynomialSegment {
 public:
  // Throws std::invalid_argument for a non-positive or non-finite duration, an empty
  // or non-finite coefficient matrix.
  PolynomialSegment(Eigen::Matrix3Xd coefficients, double duration_s,
                    SegmentType type = SegmentType::kPositionOnly,
                    std::optional<std::size_t> corridor_index = std::nullopt);

  // Segment of constant input u of an s-th order integrator (paper Eq. 15-16) from the
  // state (p, v, a): s = 2 uses (p, v) and u = acceleration, s = 3 uses (p, v, a) and
  // u = jerk.
  static PolynomialSegment FromConstantInput(const State& start, const Eigen::Vector3d& input,
                                             int integrator_order, double duration_s,
                                             SegmentType type = SegmentType::kPositionOnly,
                                             std::optional<std::size_t> corridor_index = std::nullopt);

  // d-th derivative at local time t (t is clamped to [0, duration]).
  Eigen::Vector3d Evaluate(double t, int derivative = 0) const;
  State StateAt(double t) const;  // p, v, a, j and the yaw (0 where none is set)

  // Exact integral of ||d^3 p / dt^3||^2 over the segment.
  double JerkCost() const;

  // The same motion on [t0, t1] (0 <= t0 < t1 <= duration), as a segment of its own on local
  // time [0, t1 - t0]; type, corridor index and yaw are kept. Throws
  // std::invalid_argument for an empty or out-of-range interval.
  PolynomialSegment Part(double t0, double t1) const;

  int degree() const { return static_cast<int>(coefficients_.cols()) - 1; }
  double duration() const { return duration_; }
  SegmentType type() const { return type_; }
  std::optional<std::size_t> corridor_index() const { return corridor_index_; }
  const Eigen::Matrix3Xd& coefficients() const { return coefficients_; }

  // The yaw flown along the segment: psi(t) = sum_k y_k t^k, a cubic in local time (rad),
  // the fourth flat output of sec. 2.1. Unset until a stage chooses it (a passage crossing
  // holds one value, yaw/plan_yaw.hpp plans the rest); every planned trajectory has it.
  const std::optional<Eigen::Vector4d>& yaw() const { return yaw_; }
  void set_yaw(std::optional<Eigen::Vector4d> coefficients);
  // d-th derivative of the yaw at local time t (clamped); 0 when no yaw is set.
  double Yaw(double t, int derivative = 0) const;
  // The cubic with yaw0, rate0 at t = 0 and yaw1, rate1 at t = duration (cubic Hermite).
  static Eigen::Vector4d HermiteYaw(double yaw0, double rate0, double yaw1, double rate1, double duration_s);

 private:
  Eigen::Matrix3Xd coefficients_;
  double duration_;
  SegmentType type_;
  std::optional<std::size_t> corridor_index_;
  std::optional<Eigen::Vector4d> yaw_;
};

// A time-ordered sequence of segments joined end to start. Continuity is the
// producer's responsibility; `MaxJunctionJump` measures it.
class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<PolynomialSegment> segments);

  void Append(PolynomialSegment segment);

  bool empty() const { return segments_.empty(); }
  std::size_t size() const { return segments_.size(); }
  const PolynomialSegment& segment(std::size_t i) const { return segments_.at(i); }
  const std::vector<PolynomialSegment>& segments() const { return segments_; }

  double duration() const;
  double StartTime(std::size_t segment_index) const;  // global start of a segment

  // Index of the segment that holds global time t, and t local to it (t clamped).
  struct Location {
    std::size_t segment_index;
    double local_time;
  };
  Location Locate(double t) const;

  Eigen::Vector3d Evaluate(double t, int derivative = 0) const;
  State StateAt(double t) const;  // with the segment's yaw (0 where none is set)
  double Yaw(double t, int derivative = 0) const;
  // Every segment has its yaw set.
  bool has_yaw() const;

  double JerkCost() const;  // sum of the segments' exact jerk integrals

  // Largest jump of the given derivative across the junctions (0 for a single segment).
  double MaxJunctionJump(int derivative) const;

 private:
  std::vector<PolynomialSegment> segments_;
};

}  // namespace needle
