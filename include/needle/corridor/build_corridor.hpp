#pragma once
// Stage 2 entry point: spatial-scale safe flight corridors along a guide path (paper
// sec. 3.2.1, Fig. 3B).
//
// 1. The guide path is densified and every sample q_k is typed by the bounding-sphere test
//    (Eq. 23), with obstacle points standing for voxels: chi_k = 1 iff the ball of radius
//    r_s = body.bounding_radius() about q_k meets some obstacle VOXEL (a cube of edge
//    `resolution` about the point), decided exactly (KD-tree radius query with
//    r_s + sqrt(3)/2 res, then the point-to-cube distance). Consecutive chi = 1 samples
//    form an attitude-aware interval; its entrance is the first sample with chi = 1 after
//    chi = 0 and its exit the last one before chi = 0 again.
// 1b. Guide re-centring (CorridorOptions::recentre_guide, docs/design.md#guide-recentring):
//    every attitude-aware sample is pushed across the guide (perpendicular to its local
//    direction), away from its nearest obstacle voxel or map face, with accepted steps only
//    where that distance grows, until its voxel clearance reaches r_s + recentre_margin_m or
//    it moved recentre_max_shift_m. The moved samples are simplified (Douglas-Peucker,
//    recentre_tolerance_m, split further wherever a chord is closer than
//    recentre_clearance_m to a voxel) and the corridor is built, once, for that path
//    (guide_samples and guide_types describe it). Any chord closer than
//    min_seed_clearance_m keeps the guide as given.
// 2. Seeds: each attitude-aware interval, extended by att_seed_extension_m on both sides,
//    gives one Att seed (a straight chord; split at guide turning points only if the chord
//    would not be free); the remaining position-only intervals are split at guide turning
//    points into straight seeds of at most max_seed_length_m. A Pos seed and the Att seed
//    next to it overlap along the extension, so the Att-SFC bridges the passage and
//    overlaps its neighbours instead of two polytopes meeting at the opening (Fig. 3A).
// 3. One convex polytope per seed, bounded by a local box (seed bounds + box margin, within
//    the map). Obstacles are whole voxels: every plane's offset is the voxel's exact support
//    (shifted by (res/2) |n|_1 from its centre), so it keeps out the whole cube.
//    * Att seeds: FIRI, Wang et al., "Fast Iterative Region Inflation for Computing Large
//      2-D/3-D Convex Regions of Obstacle-Free Space", IEEE T-RO 2025 (needle/corridor/
//      firi.hpp; our own implementation from the paper, including the maximum-volume
//      inscribed ellipsoid solver): restrictive inflation (per voxel, nearest in the
//      ellipsoid metric first, the separating plane farthest from the ellipsoid's centre
//      that keeps the whole voxel out and the seed in; voxels beyond it dropped) alternated
//      with the MVIE of the polytope, until the volume grows by less than
//      firi_min_volume_growth; then one more restrictive inflation in the MVIE's metric
//      with its two long semi-axes stretched by firi_final_stretch, which turns faces along
//      the passage (docs/design.md#firi-final-stretch).
//    * Pos seeds: the ellipsoid-based decomposition of Liu et al., "Planning dynamically
//      feasible trajectories for quadrotors using safe flight corridors in 3-D complex
//      environments", RA-L 2017: an ellipsoid is shrunk around the seed until no obstacle
//      is inside, then, repeatedly, the obstacle nearest in the ellipsoid metric gets a
//      separating plane tangent to the scaled ellipsoid and every obstacle beyond it is
//      dropped; where the tangent plane would cut the seed, the plane through the closest
//      points of the seed and the voxel is used. For body room (below), a Pos seed is first
//      split at the points where its clearance to the voxels crosses d_safe (exact
//      point-to-cube distances, bisection on each nearby voxel's convex distance): on a
//      "wide" piece (clearance >= d_safe throughout) a tangent plane closer than d_safe to
//      the piece is replaced by the closest-point plane, which is |v - s| >= d_safe from
//      every point of the piece; "narrow" pieces in between use the plain rule. Each piece
//      is its own Pos-SFC (consecutive pieces share an endpoint), unless the whole seed,
//      grown with the wide rule, already leaves every face >= d_safe from both ends of
//      every wide piece (then it stays one Pos-SFC; the guarantee below holds either way).
//
// Safety guarantee the search can rely on (paper sec. 2.2), for any polytope P of the
// corridor: P contains no point of any obstacle voxel's interior (every obstacle voxel
// within the local box lies entirely beyond one of P's faces, and outside the box is
// outside P). Hence
//   * Pos-SFC (Eq. 11): a centre p with A p - b + d_safe <= 0, i.e. FaceClearance(p) >=
//     d_safe, has the ball of radius d_safe about p inside P; with d_safe >= r_s the whole
//     body is collision-free at ANY attitude (the body lies in its bounding sphere).
//   * Att-SFC (Eq. 14): the body (a convex polyhedron) at position p and attitude R is
//     inside P iff all its vertices R q_i + p are inside P, and then it is collision-free.
// Pos body room: every point x of a Pos-SFC's seed whose clearance to every obstacle voxel
// (cube of a map point inside the map bounds) is >= d_safe + 1e-4 m and which is at least
// d_safe inside the map bounds has FaceClearance(x) >= d_safe in that Pos-SFC (so a start
// or goal with the body's clearance is a valid Pos state of its first or last Pos-SFC).
// Proof sketch: x lies on a wide piece; every face of its polytope is a box face (>= the
// margin, raised to d_safe, from the seed, or a map bound) or a plane made for a voxel at
// distance >= d_safe from the piece, tangent only when it is >= d_safe from both piece
// endpoints (distance to a plane is affine along the piece) and otherwise through the
// closest points (n^T (v - x) >= |v - s| for every x of the piece by the optimality of s).
// Consecutive polytopes intersect; at a Pos/Att junction their intersection contains a
// point with d_safe clearance from the Pos-SFC's faces, and at an Att/Att junction a ball of
// the body's smallest half-extent (a cuboid body; checked, see CheckJunctions). When
// a junction lacks that room, the corridor is rebuilt with the Att seed extended, or with
// the attitude-aware interval merged into its neighbour (or run to the guide's end); any
// junction still failing is counted in stats.junction_failures, an Att/Att junction without
// the body's ball (extensions cannot widen it) in stats.att_junctions_without_room; both are
// named in `message`.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/segment_type.hpp"
#include "needle/core/status.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

struct CorridorOptions {
  // Clearance of Eq. 11 for Pos-SFCs, m. Unset: the body's bounding radius r_s, which makes
  // the Pos-SFC guarantee hold at any attitude; a smaller value voids that guarantee.
  std::optional<double> d_safe_m;
  double sample_spacing_m = 0.05;       // densified guide: at most this between samples
  double max_seed_length_m = 2.0;       // longest Pos seed
  double pos_box_margin_m = 1.0;        // local box around a Pos seed
  double att_box_margin_m = 1.0;        // local box around an Att seed (>= r_s: room to turn)
  double att_seed_extension_m = 0.5;    // Att seed beyond the entrance and the exit
  double max_att_seed_extension_m = 2.0;  // limit when junction repair extends the seed
  double min_seed_clearance_m = 0.01;   // a seed chord must keep this from obstacle voxels
  int firi_max_iterations = 8;          // FIRI rounds (RsI + MVIE) for an Att-SFC
  double firi_min_volume_growth = 0.02; // FIRI stops when the ellipsoid grows less (ratio)
  // Final RsI of an Att-SFC in the last MVIE's metric with its two long semi-axes scaled by
  // this (FiriOptions::final_stretch); 1 = plain FIRI (docs/design.md#firi-final-stretch).
  double firi_final_stretch = 3.0;
  // An Att seed whose chord is more than this (deg) off the plane normal to its polytope's
  // thin axis is laid again across the passage and its polytope grown again; 180 = off
  // (docs/design.md#att-seed-alignment).
  double att_seed_align_min_skew_deg = 3.0;
  // Guide re-centring (step 1b above; docs/design.md#guide-recentring); false: the guide as
  // given. Margin, largest shift, simplification tolerance and chord clearance, m.
  bool recentre_guide = true;
  double recentre_margin_m = 0.05;
  double recentre_max_shift_m = 1.0;
  double recentre_tolerance_m = 0.05;
  double recentre_clearance_m = 0.1;
  double time_budget_ms = 200.0;
  std::string Validate() const;  // "" or the field and the broken constraint
};

// Overlap of corridor polytopes i and i + 1.
struct JunctionCheck {
  std::size_t first = 0;    // i
  bool intersects = false;  // P_i and P_{i+1} share a point
  // Pos/Att junctions: the intersection holds a point with FaceClearance >= d_safe in the
  // Pos-SFC; Att/Att junctions: it holds a ball of radius att_room_m (see CheckJunctions);
  // Pos/Pos junctions: equal to `intersects`.
  bool body_room = false;
  Eigen::Vector3d witness = Eigen::Vector3d::Zero();  // a point of the (shrunk) intersection
  double witness_margin_m = 0.0;  // its Chebyshev radius in that intersection
};

struct CorridorResult {
  Status status = Status::kInvalidInput;
  std::string message;
  Corridor corridor;
  std::vector<Eigen::Vector3d> guide_samples;  // densified guide path
  std::vector<SegmentType> guide_types;        // chi_k of each sample (Eq. 23)
  std::vector<JunctionCheck> junctions;        // one per consecutive pair
  double d_safe_m = 0.0;                       // the clearance actually used
  struct Stats {
    double classify_ms = 0.0;
    double polytope_ms = 0.0;
    // Parts of polytope_ms in the last build (repair rounds rebuild): voxel gathering, FIRI
    // (Att-SFCs), the Pos body-room split.
    double gather_ms = 0.0;
    double firi_ms = 0.0;
    double pos_split_ms = 0.0;
    double total_ms = 0.0;
    std::size_t guide_points = 0;
    std::size_t attitude_points = 0;
    std::size_t pos_count = 0;
    std::size_t att_count = 0;
    std::size_t junction_failures = 0;   // after repair (0 on success), Pos/Att and Pos/Pos
    // Att/Att junctions without the body's ball (not repaired: a longer seed does not widen
    // them; the search's passage check turns one into no_path at once).
    std::size_t att_junctions_without_room = 0;
    std::size_t repair_rounds = 0;       // seed extensions needed for body room
    std::size_t pos_seeds_with_clearance = 0;  // Pos seeds with d_safe face clearance
    std::size_t fallback_planes = 0;     // planes through closest points, not tangent
    std::size_t firi_iterations = 0;     // FIRI rounds over all Att-SFCs (last build)
    std::size_t firi_newton_steps = 0;   // their MVIE Newton steps (last build)
    std::size_t pos_seed_splits = 0;     // extra Pos pieces from body-room splits (last build)
    std::size_t recentred_samples = 0;   // guide samples moved by re-centring (0: guide as given)
    std::size_t aligned_att_seeds = 0;   // Att seeds laid again across the passage (last build)
    double recentre_ms = 0.0;            // re-centring the guide (part of total_ms)
  } stats;
};

// Throws nothing for bad input: an empty/one-point/non-finite guide path or invalid options
// give kInvalidInput, a guide segment through an obstacle voxel kInvalidInput with the
// segment named, the time budget kTimeout.
CorridorResult BuildCorridor(const ObstacleMap& map, const std::vector<Eigen::Vector3d>& guide_path,
                             const BodyShape& body, const CorridorOptions& options = {});

// Overlap check of consecutive polytopes (see JunctionCheck). att_room_m: the ball an
// Att/Att junction's intersection must hold (BuildCorridor: the body's smallest half-extent
// for a cuboid body, the ball every pose covers; 0: non-empty is enough).
std::vector<JunctionCheck> CheckJunctions(const Corridor& corridor, double d_safe_m,
                                          double att_room_m = 0.0);

}  // namespace needle
