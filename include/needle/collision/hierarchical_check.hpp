#pragma once
// Hierarchical collision checking (paper sec. 2.2, 3.2.2): position-only checks of the
// centre in Pos-SFCs (Eq. 11) and attitude-aware checks of every rotated body vertex in
// Att-SFCs (Eq. 13-14), for one sample and for a whole polynomial segment sampled at the
// time resolution `res`.
//
// Every check here returns true when the body (or centre) is collision-free, i.e. inside.
#include <Eigen/Core>
#include <optional>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/body_shape.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/corridor/corridor.hpp"

namespace needle {

// Eq. 11: A p - b + d_safe 1 <= 0 (the rows of A are unit normals).
bool PosCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       double safe_distance_m);

// Eq. 13-14: A (R Q + p 1^T) - b 1^T <= 0 for every body vertex q. Convexity of body and
// polytope makes this equivalent to "the whole body is inside".
bool AttCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation, const BodyShape& body);

struct HierarchicalCheckOptions {
  // res: spacing of the samples along a segment (the paper uses 0.02 and 0.05 s).
  double time_resolution_s = 0.02;
  // d_safe of Eq. 11 for samples attributed to a Pos-SFC. The search defaults it to the
  // body's bounding radius, which makes a position-only check whole-body safe.
  double pos_safe_distance_m = 0.1;
  // A Pos-SFC sample whose centre lacks d_safe is checked with the body's vertices (Eq. 14)
  // against the same polytope instead of rejected; false = the paper's Eq. 11 alone
  // (docs/design.md#pos-vertex-fallback).
  bool pos_vertex_fallback = true;
  // Yaw follows the heading (sec. 3.1); below this horizontal speed the previous yaw holds.
  double min_heading_speed_mps = 0.1;
  FlatnessOptions flatness;
  // Margin (m) inside every face for Eq. 14 between samples: unset, A dt^2 / 8 per sample
  // with A = |a| + r_s kRotationSafetyFactor (|j| / c)^2 the vertex acceleration estimate;
  // set, this fixed margin (docs/design.md#samples-and-seams).
  std::optional<double> vertex_margin_m;
  static constexpr double kRotationSafetyFactor = 2.0;  // for alpha and the yaw rate
  std::string Validate() const;
};

// The type-specific check of one sample against one corridor polytope: Eq. 11 in a
// Pos-SFC, Eq. 14 with R(psi, a) in an Att-SFC. A flatness singularity (no thrust
// direction) fails an attitude-aware check.
bool SampleInPolytope(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                      const HierarchicalCheckOptions& options);

// How a sample passed SampleInPolytope.
enum class SampleCheck {
  kFailed,
  kPosition,  // Eq. 11: the centre has d_safe clearance (a Pos-SFC)
  kVertices,  // Eq. 14: every rotated body vertex is inside (an Att-SFC, or the fallback)
};
SampleCheck ClassifySample(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                           const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                           const HierarchicalCheckOptions& options);

struct CorridorSegmentCheck {
  bool collision_free = false;
  std::size_t first_polytope = 0;  // polytope the first checked sample was attributed to
  std::size_t last_polytope = 0;   // polytope the end sample was attributed to
  // Some sample was attributed to an Att-SFC or passed by the vertex fallback (its centre
  // lacks d_safe): the segment is whole-body checked with its attitude and must be kept
  // as it is (refinement re-optimises only position-only segments with d_safe clearance).
  bool attitude_aware = false;
  double end_yaw = 0.0;            // heading yaw at the end sample (of a passing segment)
  std::size_t samples_checked = 0;
};

// Face order memory of CheckSegmentInCorridor, per corridor polytope j: the face that last
// rejected a sample of Pos-SFC j in its one-pass centre test (the centre outside, or the
// rotated body across a face lacking d_safe; faces[j].outside) and the one a rotated body
// vertex last crossed in the full Eq. 14 test (faces[j].vertex) are tested first: a search's
// candidate primitives from one node mostly miss the same face, so a rejection usually
// costs one product instead of a scan. Only the order changes: a sample passes only after
// every face was tested, so the verdicts are those without hints. Entries out of range
// (another corridor) fall back to face 0.
struct CorridorCheckHints {
  struct Faces {
    Eigen::Index outside = 0;
    Eigen::Index vertex = 0;
  };
  std::vector<Faces> faces;  // one allocation per corridor
  void Reset(std::size_t num_polytopes) { faces.assign(num_polytopes, Faces{}); }
};

// Samples t = res, 2 res, ..., and always the end point t = duration (t = 0 as well when
// `check_start_sample`; the search skips it because it is the parent's checked end).
// Attribution (sec. 3.2.2 restricted to the corridor order): a sample belongs to the
// current polytope until one sample passes the type check of the next polytope; from then
// on the samples belong to that one. The corridor is never walked backwards and never
// beyond `max_polytope`. A sample that passes neither the current nor the next polytope's
// check may skip to a later one, up to `lookahead` polytopes ahead of the current (the
// first whose check it passes; 1 = no skipping); one that passes none rejects the segment.
// Skipping keeps the guarantee: every sample passed the check of the polytope it belongs to. Yaw follows the heading (sec. 3.1) with `fallback_yaw` below
// min_heading_speed_mps, exactly as VerifyTrajectory's yaw model with yaw_fallback_rad
// (pass the trajectory's initial yaw). `end_must_reach_max`: the end sample must be
// attributed to max_polytope (the shot's rule). The end sample is tested first against the
// polytopes it may end in, a cheap rejection of most misses before the sequential pass.
// `hints` (may be null; sized for this corridor by the caller) is read and updated.
CorridorSegmentCheck CheckSegmentInCorridor(const Corridor& corridor,
                                            const SegmentPolynomial& segment,
                                            std::size_t start_polytope, std::size_t max_polytope,
                                            double fallback_yaw, const BodyShape& body,
                                            const HierarchicalCheckOptions& options,
                                            bool check_start_sample = false,
                                            bool end_must_reach_max = false,
                                            std::size_t lookahead = 1,
                                            CorridorCheckHints* hints = nullptr);

// A necessary condition for any segment sequence to cross the corridor under
// CheckSegmentInCorridor's attribution (a sample moves from polytope a on to b, a < b <=
// a + lookahead, only while the previous sample passes the checks of both): some pose must
// pass both checks, so both must hold the ball about the body origin that every pose
// covers, of radius min_half_extent for a cuboid centred on its origin (the paper's Eq. 17
// body; 0, i.e. only non-empty, for other bodies), min(it, d_safe) where a Pos-SFC is one of
// the two (Eq. 11 passes the d_safe ball), tested by the Chebyshev radius of the pair's
// intersection; consecutive Pos-SFCs, whose overlap the corridor builds for d_safe, are
// assumed open. `blocked_after`: with passable false, the furthest
// polytope reachable from the first; the corridor gives the body no way beyond it.
struct CorridorPassage {
  bool passable = true;
  std::size_t blocked_after = 0;
  std::size_t pairs_tested = 0;
};
CorridorPassage CheckCorridorPassage(const Corridor& corridor, const BodyShape& body,
                                     const HierarchicalCheckOptions& options,
                                     std::size_t lookahead = 1);

}  // namespace needle
