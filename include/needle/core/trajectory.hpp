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
  State StateAt(double t) const;  // p, v, a, j; yaw left at 0

  // Exact integral of ||d^3 p / dt^3||^2 over the segment.
  double JerkCost() const;

  int degree() const { return static_cast<int>(coefficients_.cols()) - 1; }
  double duration() const { return duration_; }
  SegmentType type() const { return type_; }
  std::optional<std::size_t> corridor_index() const { return corridor_index_; }
  const Eigen::Matrix3Xd& coefficients() const { return coefficients_; }

 private:
  Eigen::Matrix3Xd coefficients_;
  double duration_;
  SegmentType type_;
  std::optional<std::size_t> corridor_index_;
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
  State StateAt(double t) const;

  double JerkCost() const;  // sum of the segments' exact jerk integrals

  // Largest jump of the given derivative across the junctions (0 for a single segment).
  double MaxJunctionJump(int derivative) const;

 private:
  std::vector<PolynomialSegment> segments_;
};

}  // namespace needle
