#include "needle/core/hpolytope_geometry.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace needle {
namespace {

// Vertices closer than this multiple of the tolerance are one vertex; the same slack
// decides whether a (merged) vertex lies on a face.
constexpr double kMergeFactor = 1e3;
// Plane triples whose normals span less volume than this are treated as dependent.
constexpr double kMinTripleDeterminant = 1e-9;
// Simplex pivots smaller than this are treated as zero.
constexpr double kPivotEpsilon = 1e-12;
// Faces of smaller area (m^2) are not triangulated (a plane touching an edge).
constexpr double kMinFaceArea = 1e-14;

// A tiny dense simplex in dictionary form, x_B = h - T z_N, objective w = w0 + c^T z_N,
// with Bland's rule (smallest index enters and leaves) so degenerate LPs, common here
// because many planes pass through one vertex, cannot cycle.
// Solves max c^T z s.t. G z <= h, z >= 0, for h >= 0 (the origin is feasible).
struct SimplexResult {
  bool bounded = true;
  Eigen::VectorXd z;
};

SimplexResult SolveFeasibleOriginLp(const Eigen::MatrixXd& G, const Eigen::VectorXd& h,
                                    const Eigen::VectorXd& c) {
  const Eigen::Index m = G.rows();
  const Eigen::Index n = G.cols();
  Eigen::MatrixXd T = G;
  Eigen::VectorXd rhs = h;
  Eigen::VectorXd cost = c;
  // Variable ids: structural 0..n-1, slacks n..n+m-1.
  std::vector<Eigen::Index> nonbasic(n), basic(m);
  std::iota(nonbasic.begin(), nonbasic.end(), 0);
  std::iota(basic.begin(), basic.end(), n);
  const Eigen::Index max_pivots = 50 * (m + n) + 100;  // Bland terminates; this is a guard
  for (Eigen::Index iteration = 0; iteration < max_pivots; ++iteration) {
    Eigen::Index enter = -1;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (cost(j) > kPivotEpsilon && (enter < 0 || nonbasic[j] < nonbasic[enter])) enter = j;
    }
    if (enter < 0) break;  // optimal
    Eigen::Index leave = -1;
    double best_ratio = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (T(i, enter) <= kPivotEpsilon) continue;
      const double ratio = rhs(i) / T(i, enter);
      if (leave < 0 || ratio < best_ratio - kPivotEpsilon ||
          (ratio <= best_ratio + kPivotEpsilon && basic[i] < basic[leave])) {
        leave = i;
        best_ratio = ratio;
      }
    }
    if (leave < 0) return {false, {}};
    const double pivot = T(leave, enter);
    // Exchange z_enter and x_B[leave] (Jordan step).
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k != enter) T(leave, k) /= pivot;
    }
    rhs(leave) /= pivot;
    T(leave, enter) = 1.0 / pivot;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (i == leave) continue;
      const double factor = T(i, enter);
      if (factor == 0.0) continue;
      for (Eigen::Index k = 0; k < n; ++k) {
        if (k != enter) T(i, k) -= factor * T(leave, k);
      }
      rhs(i) -= factor * rhs(leave);
      rhs(i) = std::max(rhs(i), 0.0);  // stays feasible; clip rounding below zero
      T(i, enter) = -factor / pivot;
    }
    const double cj = cost(enter);
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k != enter) cost(k) -= cj * T(leave, k);
    }
    cost(enter) = -cj / pivot;
    std::swap(nonbasic[enter], basic[leave]);
  }
  SimplexResult result;
  result.z = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < m; ++i) {
    if (basic[i] < n) result.z(basic[i]) = rhs(i);
  }
  return result;
}

}  // namespace

std::vector<Eigen::Vector3d> PolytopeVertices(const HPolytope& polytope, double tolerance) {
  if (!(tolerance > 0.0)) throw std::invalid_argument("PolytopeVertices: tolerance must be > 0");
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  const Eigen::Index m = polytope.num_faces();
  const double merge = kMergeFactor * tolerance;
  std::vector<Eigen::Vector3d> vertices;
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = i + 1; j < m; ++j) {
      // Parallel planes have no common line: skip the whole (i, j) row early.
      if (A.row(i).cross(A.row(j)).squaredNorm() < kMinTripleDeterminant) continue;
      for (Eigen::Index k = j + 1; k < m; ++k) {
        Eigen::Matrix3d M;
        M.row(0) = A.row(i);
        M.row(1) = A.row(j);
        M.row(2) = A.row(k);
        const double det = M.determinant();
        if (std::abs(det) < kMinTripleDeterminant) continue;
        const Eigen::Vector3d x = M.inverse() * Eigen::Vector3d(b(i), b(j), b(k));
        if (!x.allFinite()) continue;
        bool feasible = true;
        for (Eigen::Index f = 0; f < m && feasible; ++f) {
          feasible = A.row(f).dot(x) <= b(f) + tolerance;
        }
        if (!feasible) continue;
        const bool known = std::any_of(vertices.begin(), vertices.end(), [&](const auto& v) {
          return (v - x).norm() <= merge;
        });
        if (!known) vertices.push_back(x);
      }
    }
  }
  return vertices;
}

std::optional<Eigen::Vector3d> ChebyshevCenter(const HPolytope& polytope, double* radius,
                                               double tolerance) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  const Eigen::Index m = polytope.num_faces();
  if (m == 0) {
    if (radius != nullptr) *radius = kChebyshevRadiusCap;
    return Eigen::Vector3d::Zero();
  }
  // Shift to a feasible origin: x = x0 + (u+ - u-), r = r0 + s with r0 the clearance
  // of x0, so that (u+, u-, s) = 0 is feasible and all variables are >= 0.
  const Eigen::Vector3d x0 = Eigen::Vector3d::Zero();
  const Eigen::VectorXd slack0 = b - A * x0;
  const double r0 = slack0.minCoeff();
  constexpr int kVariables = 7;  // u+ (3), u- (3), s
  Eigen::MatrixXd G(m + 1, kVariables);
  Eigen::VectorXd h(m + 1);
  G.block(0, 0, m, 3) = A;
  G.block(0, 3, m, 3) = -A;
  G.block(0, 6, m, 1).setOnes();
  h.head(m) = (slack0.array() - r0).max(0.0).matrix();
  G.row(m).setZero();
  G(m, 6) = 1.0;  // r <= cap keeps unbounded polytopes bounded
  h(m) = std::max(kChebyshevRadiusCap - r0, 0.0);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(kVariables);
  c(6) = 1.0;
  const SimplexResult lp = SolveFeasibleOriginLp(G, h, c);
  if (!lp.bounded) {  // cannot happen with the cap row; keep the contract anyway
    if (radius != nullptr) *radius = kChebyshevRadiusCap;
    return x0;
  }
  const Eigen::Vector3d x = x0 + lp.z.segment<3>(0) - lp.z.segment<3>(3);
  // Report the clearance the point really has (guards against LP rounding).
  const double r = std::min(polytope.FaceClearance(x), r0 + lp.z(6));
  if (radius != nullptr) *radius = r;
  if (r < -tolerance) return std::nullopt;
  return x;
}

HPolytope IntersectPolytopes(const HPolytope& first, const HPolytope& second) {
  HPolytope::Matrix A(first.num_faces() + second.num_faces(), 3);
  Eigen::VectorXd b(A.rows());
  A << first.A(), second.A();
  b << first.b(), second.b();
  return HPolytope(std::move(A), std::move(b));
}

bool Intersects(const HPolytope& first, const HPolytope& second, double margin, double tolerance) {
  double radius = 0.0;
  ChebyshevCenter(IntersectPolytopes(first, second), &radius, tolerance);
  return radius >= margin - tolerance;
}

PolytopeMesh PolytopeSurface(const HPolytope& polytope, double tolerance) {
  PolytopeMesh mesh;
  mesh.vertices = PolytopeVertices(polytope, tolerance);
  if (mesh.vertices.size() < 4) return mesh;
  const double on_face = kMergeFactor * tolerance;
  std::vector<std::vector<int>> faces_seen;
  std::vector<int> face;
  std::vector<std::pair<double, int>> ordered;
  for (Eigen::Index f = 0; f < polytope.num_faces(); ++f) {
    const Eigen::Vector3d normal = polytope.A().row(f).transpose();
    face.clear();
    for (int v = 0; v < static_cast<int>(mesh.vertices.size()); ++v) {
      if (std::abs(normal.dot(mesh.vertices[v]) - polytope.b()(f)) <= on_face) face.push_back(v);
    }
    if (face.size() < 3) continue;  // the plane touches an edge or a vertex only
    if (std::find(faces_seen.begin(), faces_seen.end(), face) != faces_seen.end()) continue;
    faces_seen.push_back(face);
    // Order the face's vertices counter-clockwise about the outward normal.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int v : face) centroid += mesh.vertices[v];
    centroid /= static_cast<double>(face.size());
    const Eigen::Vector3d e1 = normal.unitOrthogonal();
    const Eigen::Vector3d e2 = normal.cross(e1);
    ordered.clear();
    for (int v : face) {
      const Eigen::Vector3d d = mesh.vertices[v] - centroid;
      ordered.emplace_back(std::atan2(d.dot(e2), d.dot(e1)), v);
    }
    std::sort(ordered.begin(), ordered.end());
    double area = 0.0;
    for (std::size_t k = 1; k + 1 < ordered.size(); ++k) {
      const Eigen::Vector3d& a = mesh.vertices[ordered[0].second];
      area += 0.5 * (mesh.vertices[ordered[k].second] - a)
                        .cross(mesh.vertices[ordered[k + 1].second] - a)
                        .dot(normal);
    }
    if (area < kMinFaceArea) continue;
    for (std::size_t k = 1; k + 1 < ordered.size(); ++k) {
      mesh.triangles.emplace_back(ordered[0].second, ordered[k].second, ordered[k + 1].second);
    }
  }
  return mesh;
}

}  // namespace needle
