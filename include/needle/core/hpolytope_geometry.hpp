#pragma once
// Geometry on H-polytopes {x | A x <= b} (paper Eq. 8): vertex enumeration, a Chebyshev
// centre (largest inscribed ball, a 4-variable LP), an intersection test with clearance,
// and a triangulated boundary for viewers. Everything here is exact up to a tolerance and
// handles redundant and repeated planes.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "needle/core/hpolytope.hpp"

namespace needle {

// Default absolute tolerance, metres: a point is on a face when |a_i^T x - b_i| <= it.
inline constexpr double kPolytopeTolerance = 1e-9;

// The vertices of a bounded polytope, each once. Brute force over plane triples
// (O(m^4), meant for m up to ~100 faces): every non-degenerate triple intersection that
// satisfies all half-spaces within `tolerance` is a vertex; vertices closer than
// 1000 * tolerance are merged, so repeated/redundant planes and degenerate vertices
// (more than three planes through a point) yield one vertex. Empty for an empty or
// lower-dimensional polytope. For an unbounded polytope only its finite vertices are
// returned (possibly none). Throws std::invalid_argument for tolerance <= 0.
std::vector<Eigen::Vector3d> PolytopeVertices(const HPolytope& polytope,
                                              double tolerance = kPolytopeTolerance);

// Chebyshev centre: the centre of the largest ball inside the polytope, found by the LP
//   max r  s.t.  a_i^T x + r <= b_i  (rows are unit norm, so r is a true distance).
// Writes the ball radius to *radius when radius != nullptr. Returns nullopt when the
// polytope is empty (the best r < -tolerance). For an unbounded polytope with room for
// arbitrarily large balls, the radius is capped at kChebyshevRadiusCap.
inline constexpr double kChebyshevRadiusCap = 1e6;
std::optional<Eigen::Vector3d> ChebyshevCenter(const HPolytope& polytope, double* radius = nullptr,
                                               double tolerance = kPolytopeTolerance);

// The polytope made of the faces of both (their intersection).
HPolytope IntersectPolytopes(const HPolytope& first, const HPolytope& second);

// True iff some point lies at distance >= margin inside every face of both polytopes,
// i.e. the Chebyshev radius of the intersection is >= margin - tolerance. With margin 0,
// touching polytopes intersect; a negative margin tolerates a gap of |margin|.
bool Intersects(const HPolytope& first, const HPolytope& second, double margin = 0.0,
                double tolerance = kPolytopeTolerance);

// Triangulated boundary of a bounded polytope. Triangles index `vertices` and are
// wound counter-clockwise seen from outside (their normals point out of the polytope).
// Redundant planes and planes touching the polytope in an edge or a vertex produce no
// triangles. Empty for an empty or flat polytope.
struct PolytopeMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};
PolytopeMesh PolytopeSurface(const HPolytope& polytope, double tolerance = kPolytopeTolerance);

}  // namespace needle
