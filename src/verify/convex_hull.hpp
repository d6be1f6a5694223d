#pragma once
// Convex hull of a small point set (a BodyShape's vertices) as polygonal faces, for
// building an fcl::Convex. Brute force: every triple of points spans a candidate
// plane; it is a face plane when all points lie on one side of it. O(n^4), so meant for
// the few vertices (8 for the paper's cuboid, <= kMaxHullPoints) a body has. Chosen over
// qhull to keep the verifier free of another dependency for a 8-point problem, and
// because coplanar points (the cuboid's square faces) come out as one polygon, not two
// triangles. Private to the verify stage.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

namespace needle::verify_detail {

inline constexpr std::size_t kMaxHullPoints = 128;

struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices;   // the hull's corners (points inside are dropped)
  std::vector<std::vector<int>> faces;     // indices into vertices, counter-clockwise seen
                                           // from outside (right-hand normal points out)
  std::vector<Eigen::Vector3d> normals;    // outward unit normal of each face
};

// Throws std::invalid_argument for fewer than 4 points, more than kMaxHullPoints, or a
// point set without volume (all points (nearly) coplanar).
ConvexHull ComputeConvexHull(const std::vector<Eigen::Vector3d>& points);

}  // namespace needle::verify_detail
