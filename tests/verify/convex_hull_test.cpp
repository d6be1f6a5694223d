#include "../../src/verify/convex_hull.hpp"  // private to the stage

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <stdexcept>

#include "needle/core/body_shape.hpp"
#include <Eigen/Geometry>

namespace needle::verify_detail {
namespace {

// Every face is planar with its outward normal, all points lie inside every face plane,
// and V - E + F = 2 (a closed convex polyhedron).
void ExpectValidHull(const ConvexHull& hull, const std::vector<Eigen::Vector3d>& points) {
  std::set<std::pair<int, int>> edges;
  for (std::size_t f = 0; f < hull.faces.size(); ++f) {
    const auto& face = hull.faces[f];
    ASSERT_GE(face.size(), 3u);
    const Eigen::Vector3d& n = hull.normals[f];
    const double offset = n.dot(hull.vertices[face[0]]);
    for (int v : face) EXPECT_NEAR(n.dot(hull.vertices[v]), offset, 1e-9);
    for (const auto& p : points) EXPECT_LE(n.dot(p), offset + 1e-9);
    // Counter-clockwise seen from outside: the polygon's area vector is along n.
    Eigen::Vector3d area = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < face.size(); ++i) {
      area += hull.vertices[face[i]].cross(hull.vertices[face[(i + 1) % face.size()]]);
      const int a = face[i], b = face[(i + 1) % face.size()];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
    EXPECT_GT(area.dot(n), 0.0);
  }
  const int V = static_cast<int>(hull.vertices.size());
  const int E = static_cast<int>(edges.size());
  const int F = static_cast<int>(hull.faces.size());
  EXPECT_EQ(V - E + F, 2);
}

TEST(ConvexHullTest, CuboidHasSixQuadFaces) {
  const BodyShape body = BodyShape::Cuboid(0.35, 0.3, 0.075);
  const ConvexHull hull = ComputeConvexHull(body.vertices());
  EXPECT_EQ(hull.vertices.size(), 8u);
  ASSERT_EQ(hull.faces.size(), 6u);
  for (const auto& f : hull.faces) EXPECT_EQ(f.size(), 4u);
  ExpectValidHull(hull, body.vertices());
}

TEST(ConvexHullTest, RandomPointSetsGiveValidHullsAndDropInteriorPoints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 30; ++i) points.emplace_back(u(rng), u(rng), 0.3 * u(rng));
    points.push_back(Eigen::Vector3d::Zero());  // strictly inside: never a hull vertex
    const ConvexHull hull = ComputeConvexHull(points);
    ExpectValidHull(hull, points);
    for (const auto& v : hull.vertices) EXPECT_GT(v.norm(), 0.0);
  }
}

TEST(ConvexHullTest, PointsOnEdgesAndFacesAreNotCorners) {
  std::vector<Eigen::Vector3d> points = BodyShape::Cuboid(1, 1, 1).vertices();
  points.emplace_back(1.0, 0.0, 1.0);  // on an edge
  points.emplace_back(0.0, 0.2, 1.0);  // inside a face
  const ConvexHull hull = ComputeConvexHull(points);
  EXPECT_EQ(hull.vertices.size(), 8u);
  EXPECT_EQ(hull.faces.size(), 6u);
  ExpectValidHull(hull, points);
}

TEST(ConvexHullTest, FlatSetsAreRejected) {
  std::vector<Eigen::Vector3d> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_THROW(ComputeConvexHull(flat), std::invalid_argument);
}

}  // namespace
}  // namespace needle::verify_detail
