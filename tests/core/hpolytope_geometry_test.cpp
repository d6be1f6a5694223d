#include "needle/core/hpolytope_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

namespace needle {
namespace {

constexpr double kTol = 1e-7;

HPolytope UnitCube() {
  return HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()));
}

double MeshVolume(const PolytopeMesh& mesh) {
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    volume += mesh.vertices[t(0)].dot(mesh.vertices[t(1)].cross(mesh.vertices[t(2)])) / 6.0;
  }
  return volume;
}

// Every directed edge must appear once and its reverse once: a closed, consistently
// oriented surface.
void ExpectWatertight(const PolytopeMesh& mesh) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t(k), t((k + 1) % 3)}];
  }
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({edge.second, edge.first}), 1u);
  }
}

// Random bounded polytope: the box [-2, 2]^3 cut by planes tangent-ish to a ball.
HPolytope RandomPolytope(std::mt19937_64& rng, int planes) {
  HPolytope p = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-2.0), Eigen::Vector3d::Constant(2.0)));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> offset(0.3, 1.5);
  for (int i = 0; i < planes; ++i) {
    Eigen::Vector3d a(normal(rng), normal(rng), normal(rng));
    p.AddHalfspace(a.normalized(), offset(rng));
  }
  return p;
}

TEST(PolytopeVertices, UnitCubeHasEightCorners) {
  const auto vertices = PolytopeVertices(UnitCube());
  ASSERT_EQ(vertices.size(), 8u);
  for (const auto& v : vertices) {
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_TRUE(std::abs(v(axis)) < kTol || std::abs(v(axis) - 1.0) < kTol);
    }
  }
}

TEST(PolytopeVertices, RedundantAndDegeneratePlanesChangeNothing) {
  HPolytope cube = UnitCube();
  cube.AddHalfspace(Eigen::Vector3d::UnitX(), 1.0);        // repeated face
  cube.AddHalfspace(2.0 * Eigen::Vector3d::UnitX(), 2.0);  // repeated, scaled
  cube.AddHalfspace(Eigen::Vector3d(1, 1, 1), 3.0);        // touches the corner (1,1,1) only
  cube.AddHalfspace(Eigen::Vector3d(1, 1, 0), 2.0);        // touches an edge only
  cube.AddHalfspace(Eigen::Vector3d(0, 1, 0), 5.0);        // far away
  EXPECT_EQ(PolytopeVertices(cube).size(), 8u);
  const PolytopeMesh mesh = PolytopeSurface(cube);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_NEAR(MeshVolume(mesh), 1.0, kTol);
  ExpectWatertight(mesh);
}

TEST(PolytopeVertices, CutCornerAddsThreeVertices) {
  HPolytope cube = UnitCube();
  cube.AddHalfspace(Eigen::Vector3d(1, 1, 1), 2.5);  // cuts off the corner (1,1,1)
  EXPECT_EQ(PolytopeVertices(cube).size(), 10u);
  // Volume: 1 minus the corner tetrahedron with legs 0.5.
  EXPECT_NEAR(MeshVolume(PolytopeSurface(cube)), 1.0 - 0.125 / 6.0, kTol);
}

TEST(PolytopeVertices, EmptyPolytopeHasNone) {
  HPolytope p = UnitCube();
  p.AddHalfspace(-Eigen::Vector3d::UnitX(), -2.0);  // x >= 2
  EXPECT_TRUE(PolytopeVertices(p).empty());
  EXPECT_TRUE(PolytopeSurface(p).triangles.empty());
}

TEST(PolytopeVertices, RandomPolytopesMatchTheirHalfspaces) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
  for (int trial = 0; trial < 40; ++trial) {
    const HPolytope p = RandomPolytope(rng, 4 + trial % 30);
    const PolytopeMesh mesh = PolytopeSurface(p);
    ASSERT_GE(mesh.vertices.size(), 4u);
    for (const auto& v : mesh.vertices) EXPECT_TRUE(p.Contains(v, -kTol));
    ExpectWatertight(mesh);
    // The hull of the vertices is the polytope: random points are inside the mesh
    // (on the inner side of every triangle) exactly when they satisfy the half-spaces.
    for (int s = 0; s < 300; ++s) {
      const Eigen::Vector3d x(coordinate(rng), coordinate(rng), coordinate(rng));
      const double clearance = p.FaceClearance(x);
      if (std::abs(clearance) < 1e-6) continue;
      bool inside_mesh = true;
      for (const auto& t : mesh.triangles) {
        const Eigen::Vector3d& a = mesh.vertices[t(0)];
        const Eigen::Vector3d n = (mesh.vertices[t(1)] - a).cross(mesh.vertices[t(2)] - a);
        if (n.dot(x - a) > 1e-9) inside_mesh = false;
      }
      EXPECT_EQ(inside_mesh, clearance > 0.0) << "trial " << trial;
    }
  }
}

TEST(ChebyshevCenter, BoxAndSimplex) {
  double radius = 0.0;
  auto centre = ChebyshevCenter(UnitCube(), &radius);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(radius, 0.5, kTol);
  EXPECT_LT((*centre - Eigen::Vector3d::Constant(0.5)).norm(), kTol);

  const HPolytope slab = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2.0, 1.0, 4.0)));
  centre = ChebyshevCenter(slab, &radius);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(radius, 0.5, kTol);
  EXPECT_GE(slab.FaceClearance(*centre), 0.5 - kTol);

  // x, y, z >= 0, x + y + z <= 1: inradius 1 / (3 + sqrt 3) at (r, r, r).
  HPolytope simplex;
  for (int axis = 0; axis < 3; ++axis) simplex.AddHalfspace(-Eigen::Vector3d::Unit(axis), 0.0);
  simplex.AddHalfspace(Eigen::Vector3d::Ones(), 1.0);
  centre = ChebyshevCenter(simplex, &radius);
  ASSERT_TRUE(centre);
  const double r = 1.0 / (3.0 + std::sqrt(3.0));
  EXPECT_NEAR(radius, r, kTol);
  EXPECT_LT((*centre - Eigen::Vector3d::Constant(r)).norm(), kTol);
  EXPECT_EQ(PolytopeVertices(simplex).size(), 4u);
}

TEST(ChebyshevCenter, EmptyAndUnbounded) {
  HPolytope empty = UnitCube();
  empty.AddHalfspace(-Eigen::Vector3d::UnitX(), -2.0);  // x >= 2 against x <= 1
  double radius = 0.0;
  EXPECT_FALSE(ChebyshevCenter(empty, &radius));
  EXPECT_NEAR(radius, -0.5, kTol);  // the least-violating point is 0.5 from both planes

  HPolytope half;
  half.AddHalfspace(Eigen::Vector3d::UnitZ(), 1.0);
  ASSERT_TRUE(ChebyshevCenter(half, &radius));
  EXPECT_NEAR(radius, kChebyshevRadiusCap, 1e-3);
}

TEST(ChebyshevCenter, RandomPolytopesNoSampleBeatsTheCentre) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
  for (int trial = 0; trial < 60; ++trial) {
    const HPolytope p = RandomPolytope(rng, 3 + trial % 40);
    double radius = 0.0;
    const auto centre = ChebyshevCenter(p, &radius);
    ASSERT_TRUE(centre);
    EXPECT_NEAR(p.FaceClearance(*centre), radius, 1e-9);
    for (int s = 0; s < 2000; ++s) {
      const Eigen::Vector3d x(coordinate(rng), coordinate(rng), coordinate(rng));
      EXPECT_LE(p.FaceClearance(x), radius + 1e-9);
    }
    // The vertices' centroid is inside, so the radius is positive.
    EXPECT_GT(radius, 0.0);
  }
}

TEST(Intersects, OffsetCubes) {
  const HPolytope a = UnitCube();
  auto shifted = [](double dx) {
    return HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(dx, 0, 0),
                                                  Eigen::Vector3d(dx + 1.0, 1.0, 1.0)));
  };
  EXPECT_TRUE(Intersects(a, shifted(0.5), 0.25));   // overlap [0.5, 1] x [0, 1]^2
  EXPECT_FALSE(Intersects(a, shifted(0.5), 0.3));
  EXPECT_TRUE(Intersects(a, shifted(1.0), 0.0));    // touching faces
  EXPECT_FALSE(Intersects(a, shifted(1.0), 0.01));
  EXPECT_FALSE(Intersects(a, shifted(1.2), 0.0));   // gap of 0.2
  EXPECT_TRUE(Intersects(a, shifted(1.2), -0.11));  // tolerated gap
  EXPECT_FALSE(Intersects(a, shifted(1.2), -0.09));
}

TEST(Intersects, AgreesWithSampling) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> shift(-3.0, 3.0);
  std::uniform_real_distribution<double> coordinate(-5.0, 5.0);
  int disagreements_possible = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const HPolytope a = RandomPolytope(rng, 6);
    HPolytope b = RandomPolytope(rng, 6);
    const Eigen::Vector3d offset(shift(rng), shift(rng), shift(rng));
    b = HPolytope(b.A(), b.b() + b.A() * offset);  // translate b by offset
    const bool intersects = Intersects(a, b, 0.0);
    bool sample_inside_both = false;
    for (int s = 0; s < 20000 && !sample_inside_both; ++s) {
      const Eigen::Vector3d x(coordinate(rng), coordinate(rng), coordinate(rng));
      sample_inside_both = a.Contains(x) && b.Contains(x);
    }
    // A sample in both proves an intersection; the LP must then say so.
    if (sample_inside_both) {
      EXPECT_TRUE(intersects) << trial;
    }
    // When the LP finds an intersection, its centre is in both.
    double radius = 0.0;
    const auto centre = ChebyshevCenter(IntersectPolytopes(a, b), &radius);
    if (intersects) {
      ASSERT_TRUE(centre);
      EXPECT_TRUE(a.Contains(*centre, radius - 1e-9));
      EXPECT_TRUE(b.Contains(*centre, radius - 1e-9));
    }
    disagreements_possible += intersects != sample_inside_both;
  }
  // Sampling misses only thin intersections; most trials agree.
  EXPECT_LT(disagreements_possible, 10);
}

}  // namespace
}  // namespace needle
