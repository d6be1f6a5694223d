#include "refine/position_only_runs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "needle/refine/polynomial_bounds.hpp"

namespace needle::refine_internal {
namespace {

// Relative slack when comparing retiming scales (the schedule ends exactly at the maximum).
constexpr double kScaleEps = 1e-9;

}  // namespace

JunctionState StateOf(const PolynomialSegment& segment, double t) {
  JunctionState s;
  for (int d = 0; d < 3; ++d) s.col(d) = segment.Evaluate(t, d);
  return s;
}

std::vector<Run> PositionOnlyRuns(const Trajectory& searched) {
  const std::size_t M = searched.size();
  std::vector<Run> runs;
  for (std::size_t i = 0; i < M;) {
    if (searched.segment(i).type() != SegmentType::kPositionOnly) {
      ++i;
      continue;
    }
    Run run{i, i};
    while (run.end < M && searched.segment(run.end).type() == SegmentType::kPositionOnly) ++run.end;
    runs.push_back(run);
    i = run.end;
  }
  return runs;
}

RunEnds RunBoundaryStates(const Trajectory& searched, const Run& run, const RefineOptions& options) {
  const std::size_t M = searched.size();
  RunEnds ends;
  if (run.begin == 0) {
    ends.start = StateOf(searched.segment(0), 0.0);
    if (options.start_acceleration == BoundaryAcceleration::kZero) ends.start.col(2).setZero();
    if (options.start_acceleration == BoundaryAcceleration::kGiven) {
      ends.start.col(2) = options.given_start_acceleration_mps2;
    }
  } else {
    const PolynomialSegment& prev = searched.segment(run.begin - 1);
    ends.start = StateOf(prev, prev.duration());
  }
  if (run.end == M) {
    const PolynomialSegment& last = searched.segment(M - 1);
    ends.goal = StateOf(last, last.duration());
    if (options.goal_acceleration == BoundaryAcceleration::kZero) ends.goal.col(2).setZero();
    if (options.goal_acceleration == BoundaryAcceleration::kGiven) {
      ends.goal.col(2) = options.given_goal_acceleration_mps2;
    }
  } else {
    ends.goal = StateOf(searched.segment(run.end), 0.0);
  }
  return ends;
}

std::vector<double> RetimeSchedule(const RefineOptions& options) {
  std::vector<double> scales{1.0};
  if (options.retime_enabled) {
    for (double s = options.retime_scale_growth; s < options.max_retime_scale * (1.0 - kScaleEps);
         s *= options.retime_scale_growth) {
      scales.push_back(s);
    }
    if (options.max_retime_scale > 1.0) scales.push_back(options.max_retime_scale);
  }
  return scales;
}

int SampleCount(double duration, int samples_per_piece, double max_interval_s) {
  return std::max(samples_per_piece, static_cast<int>(std::ceil(duration / max_interval_s)));
}

std::vector<std::size_t> CandidatePolytopes(const Trajectory& searched, const Corridor& corridor,
                                            std::size_t k) {
  const std::size_t hi = *searched.segment(k).corridor_index();
  std::size_t lo = k == 0 ? 0 : searched.segment(k - 1).corridor_index().value_or(hi);
  lo = std::min(lo, hi);
  std::vector<std::size_t> out;
  for (std::size_t i = lo; i <= hi; ++i) {
    if (corridor.polytopes[i].type == SegmentType::kPositionOnly) out.push_back(i);
  }
  if (out.empty()) out.push_back(hi);
  return out;
}

std::vector<std::size_t> IntervalPolytopes(const PolynomialSegment& seg, const Corridor& corridor,
                                           const std::vector<std::size_t>& candidates,
                                           int intervals, double d_safe) {
  const std::size_t own = *seg.corridor_index();
  if (candidates.size() == 1 ||
      IsContained(seg, corridor.polytopes[own].polytope, d_safe, 0.0, seg.duration(), 0.0)) {
    return std::vector<std::size_t>(intervals, own);
  }
  std::vector<std::size_t> out(intervals);
  for (int j = 0; j < intervals; ++j) {
    const double t0 = seg.duration() * j / intervals;
    const double t1 = std::min(seg.duration(), seg.duration() * (j + 1) / intervals);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t c : candidates) {
      const double v = CertifyContainment(seg, corridor.polytopes[c].polytope, d_safe, t0, t1).max_violation_m;
      if (v <= 0.0 || v < best) {
        best = std::min(best, v);
        out[j] = c;
      }
    }
  }
  return out;
}

}  // namespace needle::refine_internal
