#include "refine/position_only_runs.hpp"

namespace needle::refine_internal {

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

}  // namespace needle::refine_internal
