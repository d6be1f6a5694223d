#pragma once
// The maximal runs of position-only segments and their fixed boundary states (Eq. 22-25d),
// shared by the refinement and by the proof of which of its jumps are forced. Private to the
// refine stage.
#include <cstddef>
#include <vector>

#include "needle/core/trajectory.hpp"
#include "needle/refine/refine.hpp"
#include "refine/min_jerk_run.hpp"

namespace needle::refine_internal {

struct Run {
  std::size_t begin = 0;  // first segment
  std::size_t end = 0;    // one past the last
};

// (p, v, a) of a segment at local time t.
JunctionState StateOf(const PolynomialSegment& segment, double t);

// The maximal runs of position-only segments (the index set P of Eq. 22, split by A).
std::vector<Run> PositionOnlyRuns(const Trajectory& searched);

// Eq. 25b-d: a run's ends are the global start/goal (with the acceleration `options` imposes
// there) or the fixed attitude-aware segments' boundary states.
struct RunEnds {
  JunctionState start = JunctionState::Zero();
  JunctionState goal = JunctionState::Zero();
};
RunEnds RunBoundaryStates(const Trajectory& searched, const Run& run, const RefineOptions& options);

}  // namespace needle::refine_internal
