#pragma once
// The maximal runs of position-only segments, their fixed boundary states (Eq. 22-25d) and
// the Pos-SFC each stretch of a searched segment is held in (Eq. 25f), shared by the
// refinement and by the proof of which of its jumps are forced. Private to the refine stage.
#include <cstddef>
#include <vector>

#include "needle/core/trajectory.hpp"
#include "needle/corridor/corridor.hpp"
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

// The retiming schedule (Eq. 20-21: the searched durations are the initial allocation):
// 1, g, g^2, ... below max_retime_scale, then max_retime_scale itself (1 alone when retiming
// is off).
std::vector<double> RetimeSchedule(const RefineOptions& options);

// How many sub-intervals (and QP samples) a piece of `duration` gets: at least
// samples_per_piece, and none longer than max_interval_s.
int SampleCount(double duration, int samples_per_piece, double max_interval_s);

// The Pos-SFCs a position-only segment k of `searched` may occupy: the search attributes
// samples in corridor order, from the polytope the previous segment ended in up to the one
// this segment ends in (its corridor_index), so a segment crossing a polytope boundary lies in
// their union.
std::vector<std::size_t> CandidatePolytopes(const Trajectory& searched, const Corridor& corridor,
                                            std::size_t k);

// Eq. 25f made precise for pieces that cross polytopes: the piece's duration is split into
// `intervals` equal parts and each part gets the polytope that holds the searched segment
// there (exactly, with d_safe; the latest in corridor order if several, the least violated
// if none). A segment wholly inside its own corridor_index polytope keeps that one throughout.
std::vector<std::size_t> IntervalPolytopes(const PolynomialSegment& seg, const Corridor& corridor,
                                           const std::vector<std::size_t>& candidates,
                                           int intervals, double d_safe);

}  // namespace needle::refine_internal
