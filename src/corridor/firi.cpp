// FIRI (Wang et al., IEEE T-RO 2025) with voxel obstacles and our own MVIE solver; see
// firi.hpp for the outline and the formulation.
#include "needle/corridor/firi.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "corridor/ellipsoid_decomposition.hpp"
#include "needle/core/hpolytope_geometry.hpp"

namespace needle {
namespace {

using corridor_internal::ClosestPointOnSegment;

constexpr double kPi = 3.14159265358979323846;
// The seed must stay this far (m) inside every obstacle plane.
constexpr double kSeedInsideMargin = 1e-6;
// Smallest seed margin (m) used to rescale the RsI seed rows' slack.
constexpr double kSeedRowSlack = 1e-12;
constexpr int kSeedSlackAttempts = 4;
constexpr double kSeedSlackGrowth = 2.0;
// A voxel whose support is within this (m) of a plane counts as beyond it.
constexpr double kBeyondSlack = 1e-9;
// Active-set QP: primal feasibility and multiplier sign tolerances (unit-ball coordinates).
constexpr double kQpFeasibility = 1e-10;
constexpr double kQpMultiplier = -1e-12;
// Determinant below which a Gram matrix of active rows counts as singular (relative).
constexpr double kQpSingular = 1e-14;
// MVIE: barrier growth per stage, Newton stopping (half squared decrement), Armijo factor,
// shrink of the warm start towards its centre (strict feasibility), line-search halvings.
constexpr double kInitialBarrier = 1.0;
constexpr double kNewtonDecrement = 1e-10;
constexpr double kArmijo = 0.25;
constexpr double kFullStepDecrement = 0.1;
constexpr double kWarmStartShrink = 0.95;
constexpr int kMaxHalvings = 60;
// Slacks per logarithm in BarrierValue: a product of 8 slacks > 1e-38 each is a normal
// double. (Smaller slacks would make the value +inf, i.e. reject a step: never unsafe.)
constexpr int kSlackLogChunk = 8;
// RsI rows for one voxel: its 8 corners and the 2 seed endpoints.
constexpr int kPrimaryRows = 10;


using Vector9 = Eigen::Matrix<double, 9, 1>;
using Matrix9 = Eigen::Matrix<double, 9, 9>;
using Matrix36 = Eigen::Matrix<double, 3, 6>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// C from its 6 free entries (c00, c11, c22, c01, c02, c12).
Eigen::Matrix3d Shape(const Vector9& z) {
  Eigen::Matrix3d c;
  c << z(0), z(3), z(4), z(3), z(1), z(5), z(4), z(5), z(2);
  return c;
}

// d(C a)/d(c) for the parametrisation above.
Matrix36 ShapeJacobian(const Eigen::Vector3d& a) {
  Matrix36 m = Matrix36::Zero();
  m(0, 0) = a.x();
  m(0, 3) = a.y();
  m(0, 4) = a.z();
  m(1, 1) = a.y();
  m(1, 3) = a.x();
  m(1, 5) = a.z();
  m(2, 2) = a.z();
  m(2, 4) = a.x();
  m(2, 5) = a.y();
  return m;
}

// One face of the MVIE's polytope with the constant part of its barrier Hessian:
// J^T J for J = ShapeJacobian(a), so that J^T (I - u u^T) J = J^T J - (J^T u)(J^T u)^T.
struct MvieFace {
  Eigen::Vector3d a;
  double b = 0.0;
  Matrix6 jtj;
};

std::vector<MvieFace> MvieFaces(const HPolytope& p) {
  std::vector<MvieFace> faces(static_cast<std::size_t>(p.num_faces()));
  for (Eigen::Index i = 0; i < p.num_faces(); ++i) {
    MvieFace& f = faces[static_cast<std::size_t>(i)];
    f.a = p.A().row(i).transpose();
    f.b = p.b()(i);
    const Matrix36 jac = ShapeJacobian(f.a);
    f.jtj = jac.transpose() * jac;
  }
  return faces;
}

// Is z in the barrier's domain (C positive definite, every slack s_i > 0)?
bool InDomain(const std::vector<MvieFace>& faces, const Vector9& z) {
  const Eigen::Matrix3d c = Shape(z);
  const Eigen::LLT<Eigen::Matrix3d> llt(c);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  if (!(l.diagonal().prod() > 0.0)) return false;
  const Eigen::Vector3d d = z.tail<3>();
  for (const MvieFace& f : faces) {
    if (!(f.b - f.a.dot(d) - (c * f.a).norm() > 0.0)) return false;
  }
  return true;
}

// Barrier objective t (-log det C) - sum log s_i; +inf outside the domain. The slacks'
// logarithms are taken of products of kSlackLogChunk slacks (fewer logarithms).
double BarrierValue(const std::vector<MvieFace>& faces, const Vector9& z, double t) {
  const Eigen::Matrix3d c = Shape(z);
  const Eigen::LLT<Eigen::Matrix3d> llt(c);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d l = llt.matrixL();
  const double det = l.diagonal().prod();
  if (!(det > 0.0)) return std::numeric_limits<double>::infinity();
  double value = -2.0 * t * std::log(det);
  const Eigen::Vector3d d = z.tail<3>();
  double product = 1.0;
  int in_chunk = 0;
  for (const MvieFace& f : faces) {
    const double s = f.b - f.a.dot(d) - (c * f.a).norm();
    if (!(s > 0.0)) return std::numeric_limits<double>::infinity();
    product *= s;
    if (++in_chunk == kSlackLogChunk) {
      value -= std::log(product);
      product = 1.0;
      in_chunk = 0;
    }
  }
  return value - std::log(product);
}

// Minimum-norm point of {w : g_j^T w >= h_j}, by enumerating active sets of at most 3 rows
// (the optimum of a strictly convex QP in R^3 is fixed by at most 3 active constraints; a
// KKT point, feasible with non-negative multipliers, is the unique optimum).
bool MinNormPoint(const Eigen::Vector3d* g, const double* h, int n, Eigen::Vector3d* w) {
  auto feasible = [&](const Eigen::Vector3d& x) {
    for (int j = 0; j < n; ++j) {
      if (g[j].dot(x) < h[j] - kQpFeasibility) return false;
    }
    return true;
  };
  if (feasible(Eigen::Vector3d::Zero())) {
    *w = Eigen::Vector3d::Zero();
    return true;
  }
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  auto consider = [&](const Eigen::Vector3d& x) {
    if (x.squaredNorm() < best && feasible(x)) {
      best = x.squaredNorm();
      *w = x;
      found = true;
    }
  };
  for (int i = 0; i < n; ++i) {
    const double gg = g[i].squaredNorm();
    if (gg <= kQpSingular || h[i] <= 0.0) continue;  // lambda = h / gg must be >= 0
    consider(g[i] * (h[i] / gg));
  }
  if (found) return true;  // a single active row is optimal whenever it is feasible
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      Eigen::Matrix2d gram;
      gram << g[i].dot(g[i]), g[i].dot(g[j]), g[j].dot(g[i]), g[j].dot(g[j]);
      const double det = gram.determinant();
      if (std::abs(det) <= kQpSingular * gram(0, 0) * gram(1, 1)) continue;
      const Eigen::Vector2d lambda = gram.inverse() * Eigen::Vector2d(h[i], h[j]);
      if (lambda.minCoeff() < kQpMultiplier) continue;
      consider(lambda(0) * g[i] + lambda(1) * g[j]);
    }
  }
  if (found) return true;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Eigen::Matrix3d rows;
        rows << g[i].transpose(), g[j].transpose(), g[k].transpose();
        const Eigen::Matrix3d gram = rows * rows.transpose();
        const double det = gram.determinant();
        if (std::abs(det) <= kQpSingular * gram(0, 0) * gram(1, 1) * gram(2, 2)) continue;
        const Eigen::Vector3d lambda = gram.inverse() * Eigen::Vector3d(h[i], h[j], h[k]);
        if (lambda.minCoeff() < kQpMultiplier) continue;
        consider(rows.transpose() * lambda);
      }
    }
  }
  return found;
}

struct Plane {
  Eigen::Vector3d normal;
  double offset;
};

// The plane through the closest points of seed and cube (see ellipsoid_decomposition.cpp);
// false when they touch.
bool ClosestPointPlane(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& o,
                       double h, Plane* plane) {
  const Eigen::Vector3d s = ClosestPointOnSegment(a, b, o, h);
  const Eigen::Vector3d v =
      o + (s - o).cwiseMax(-h * Eigen::Vector3d::Ones()).cwiseMin(h * Eigen::Vector3d::Ones());
  if ((v - s).norm() <= kSeedInsideMargin) return false;
  plane->normal = (v - s).normalized();
  plane->offset = plane->normal.dot(v);
  return true;
}

}  // namespace

double Ellipsoid::Volume() const { return 4.0 / 3.0 * kPi * shape.determinant(); }

bool Ellipsoid::Contains(const Eigen::Vector3d& x, double tolerance) const {
  return shape.ldlt().solve(x - centre).norm() <= 1.0 + tolerance;
}

std::optional<Ellipsoid> MaxVolumeInscribedEllipsoid(const HPolytope& polytope,
                                                     const std::optional<Ellipsoid>& start,
                                                     const MvieOptions& options,
                                                     std::size_t* newton_steps) {
  const Eigen::Index m = polytope.num_faces();
  if (m < 4) return std::nullopt;  // fewer than 4 half-spaces cannot bound a 3-D region
  const std::vector<MvieFace> faces = MvieFaces(polytope);
  Vector9 z;
  auto set = [&](const Eigen::Matrix3d& c, const Eigen::Vector3d& d) {
    z << c(0, 0), c(1, 1), c(2, 2), c(0, 1), c(0, 2), c(1, 2), d;
  };
  bool started = false;
  if (start) {
    // Shrink the warm start about its centre until it is strictly inside.
    double scale = 1.0;
    bool inside = true;
    for (Eigen::Index i = 0; i < m && inside; ++i) {
      const Eigen::Vector3d a = polytope.A().row(i).transpose();
      const double room = polytope.b()(i) - a.dot(start->centre);
      const double reach = (start->shape * a).norm();
      inside = room > 0.0;
      if (inside && reach > 0.0) scale = std::min(scale, room / reach);
    }
    if (inside) {
      set(kWarmStartShrink * scale * start->shape, start->centre);
      started = InDomain(faces, z);
    }
  }
  if (!started) {
    double radius = 0.0;
    const auto centre = ChebyshevCenter(polytope, &radius);
    if (!centre || !(radius > 0.0) || radius >= 0.5 * kChebyshevRadiusCap) return std::nullopt;
    set(kWarmStartShrink * radius * Eigen::Matrix3d::Identity(), *centre);
    if (!InDomain(faces, z)) return std::nullopt;
  }

  std::array<Eigen::Matrix3d, 6> basis;
  for (auto& e : basis) e.setZero();
  basis[0](0, 0) = basis[1](1, 1) = basis[2](2, 2) = 1.0;
  basis[3](0, 1) = basis[3](1, 0) = 1.0;
  basis[4](0, 2) = basis[4](2, 0) = 1.0;
  basis[5](1, 2) = basis[5](2, 1) = 1.0;

  // A warm start is already near the optimum: begin where the gap bound m / t is 1.
  double t = started && start ? options.warm_initial_barrier : kInitialBarrier;
  int steps = 0;
  for (;;) {
    // Damped Newton on the barrier objective for this t; `value` is the objective at z when
    // known (after a backtracking step).
    bool have_value = false;
    double value = 0.0;
    for (;;) {
      if (newton_steps != nullptr) ++*newton_steps;
      if (++steps > options.max_newton_steps) return std::nullopt;
      const Eigen::Matrix3d c = Shape(z);
      const Eigen::Vector3d d = z.tail<3>();
      const Eigen::Matrix3d c_inv = c.inverse();
      Vector9 grad = Vector9::Zero();
      Matrix9 hess = Matrix9::Zero();  // lower triangle only (the factorisations read it)
      // -t log det C: gradient -t tr(C^-1 E_k), Hessian t tr(C^-1 E_k C^-1 E_l).
      std::array<Eigen::Matrix3d, 6> ce;
      for (int k = 0; k < 6; ++k) {
        ce[k] = c_inv * basis[k];
        grad(k) = -t * ce[k].trace();
      }
      for (int k = 0; k < 6; ++k) {
        for (int l = k; l < 6; ++l) hess(l, k) = t * (ce[k] * ce[l]).trace();
      }
      // -log s_i with s_i = b_i - a_i^T d - |C a_i|: gradient g / s with g = (J^T u, a),
      // u = C a / |C a|; Hessian g g^T / s^2 + [J^T (I - u u^T) J / (|C a| s)] on the
      // shape block.
      for (const MvieFace& f : faces) {
        const Eigen::Vector3d& a = f.a;
        const Eigen::Vector3d u = c * a;
        const double norm = u.norm();
        const double s = f.b - a.dot(d) - norm;
        const Eigen::Vector3d unit = u / norm;
        Vector9 g;
        g << a.x() * unit.x(), a.y() * unit.y(), a.z() * unit.z(),
            a.y() * unit.x() + a.x() * unit.y(), a.z() * unit.x() + a.x() * unit.z(),
            a.z() * unit.y() + a.y() * unit.z(), a;  // J^T u, then a
        const double inv_s = 1.0 / s;
        grad += inv_s * g;
        const double w_outer = inv_s * inv_s;
        const double w_shape = inv_s / norm;
        for (int k = 0; k < 9; ++k) {
          const double gk = g(k);
          for (int l = k; l < 9; ++l) hess(l, k) += w_outer * g(l) * gk;
        }
        for (int k = 0; k < 6; ++k) {
          const double gk = g(k);
          for (int l = k; l < 6; ++l) hess(l, k) += w_shape * (f.jtj(l, k) - g(l) * gk);
        }
      }
      Vector9 step;
      const Eigen::LLT<Matrix9> llt(hess);
      if (llt.info() == Eigen::Success) {
        step = -llt.solve(grad);
      } else {
        const Eigen::LDLT<Matrix9> ldlt(hess);
        if (ldlt.info() != Eigen::Success) return std::nullopt;
        step = -ldlt.solve(grad);
      }
      const double decrement = -grad.dot(step);
      if (!std::isfinite(decrement)) return std::nullopt;
      if (0.5 * decrement <= kNewtonDecrement) break;
      // Near the minimiser a full step is taken when it stays feasible (the Armijo test
      // would only compare rounding errors of the large barrier value there).
      if (decrement < kFullStepDecrement && InDomain(faces, z + step)) {
        z += step;
        have_value = false;
        continue;
      }
      if (!have_value) value = BarrierValue(faces, z, t);
      double alpha = 1.0;
      int halvings = 0;
      double trial = BarrierValue(faces, z + alpha * step, t);
      while (trial > value - kArmijo * alpha * decrement && halvings <= kMaxHalvings) {
        alpha *= 0.5;
        ++halvings;
        trial = BarrierValue(faces, z + alpha * step, t);
      }
      if (halvings > kMaxHalvings) break;  // no progress representable: this stage is done
      z += alpha * step;
      value = trial;
      have_value = true;
    }
    // The barrier's minimiser is within m / t of the optimum (in t-scaled log det C).
    if (static_cast<double>(m) / t <= options.log_det_gap) break;
    t *= options.barrier_growth;
  }
  Ellipsoid e;
  e.shape = Shape(z);
  e.centre = z.tail<3>();
  return e;
}

FiriResult GrowPolytopeFiri(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::AlignedBox3d& box, double resolution,
                            const std::vector<Eigen::Vector3d>& voxels, const FiriOptions& options,
                            const std::optional<Ellipsoid>& initial) {
  FiriResult result;
  const double h = 0.5 * resolution;
  // The first RsI uses a ball about the seed's midpoint; its radius does not matter (the
  // planes of RsI are invariant under scaling the ellipsoid about its centre).
  Ellipsoid ellipsoid;
  ellipsoid.centre = 0.5 * (a + b);
  ellipsoid.shape = Eigen::Matrix3d::Identity();
  if (initial) ellipsoid = *initial;
  double volume = 0.0;
  std::vector<Eigen::Vector3d> mapped;  // voxel centres in unit-ball coordinates
  std::array<Eigen::Vector3d, 8> corner_offsets;
  HPolytope best;
  bool have_best = false;
  std::vector<std::uint32_t> active;
  bool stretch_round = false;
  for (int iteration = 0;; ++iteration) {
    // (a) RsI around the current ellipsoid.
    Ellipsoid metric = ellipsoid;
    if (stretch_round) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(ellipsoid.shape);
      Eigen::Vector3d lengths = axes.eigenvalues();
      lengths.tail<2>() *= options.final_stretch;
      metric.shape = axes.eigenvectors() * lengths.asDiagonal() * axes.eigenvectors().transpose();
    }
    const Eigen::Matrix3d c_inv = metric.shape.inverse();
    const Eigen::Vector3d d = metric.centre;
    const Eigen::Vector3d a_unit = c_inv * (a - d), b_unit = c_inv * (b - d);
    // |C^-1| (spectral norm): a first guess of |C^-1 w| for |w| ~ 1.
    const double inverse_norm =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c_inv, Eigen::EigenvaluesOnly)
            .eigenvalues()
            .cwiseAbs()
            .maxCoeff();
    for (int k = 0; k < 8; ++k) {
      corner_offsets[k] = c_inv * Eigen::Vector3d((k & 1) ? h : -h, (k & 2) ? h : -h,
                                                   (k & 4) ? h : -h);
    }
    // Voxels in unit-ball coordinates; `active` holds those not yet beyond a face, and each
    // pass that drops voxels also finds the nearest one left (no sort needed).
    mapped.resize(voxels.size());
    active.resize(voxels.size());
    std::size_t count = voxels.size(), nearest = 0;
    double nearest_key = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      mapped[i] = c_inv * (voxels[i] - d);
      active[i] = static_cast<std::uint32_t>(i);
      const double key = mapped[i].squaredNorm();
      if (key < nearest_key) nearest_key = key, nearest = i;
    }
    HPolytope polytope = HPolytope::FromBox(box);
    while (count > 0) {
      const std::size_t i = active[nearest];
      const Eigen::Vector3d& o = voxels[i];
      // max distance of the plane w^T y = 1 from the centre, i.e. min |w|, with the whole
      // cube beyond (w^T corner >= 1) and the seed inside (w^T s <= 1).
      std::array<Eigen::Vector3d, kPrimaryRows> rows;
      std::array<double, kPrimaryRows> rhs;
      for (int k = 0; k < 8; ++k) {
        rows[k] = mapped[i] + corner_offsets[k];
        rhs[k] = 1.0;
      }
      rows[8] = -a_unit;
      rows[9] = -b_unit;
      // The seed rows' slack in unit-ball coordinates that leaves kSeedInsideMargin in the
      // world; the world distance is (1 - w^T s) / |C^-1 w|, so it is re-solved (rarely)
      // with the slack scaled up when the first guess of |C^-1 w| was too small.
      double slack = kSeedInsideMargin * inverse_norm;
      Plane plane{};
      bool ok = false;
      for (int attempt = 0; attempt < kSeedSlackAttempts && !ok; ++attempt) {
        rhs[8] = rhs[9] = -(1.0 - slack);
        Eigen::Vector3d w;
        if (!MinNormPoint(rows.data(), rhs.data(), kPrimaryRows, &w)) break;
        const Eigen::Vector3d normal = c_inv * w;  // w^T C^-1 (x - d) <= 1 in the world
        const double scale = normal.norm();
        if (!(scale > 0.0) || !std::isfinite(scale)) break;
        plane.normal = normal / scale;
        // The cube's exact support, robust to the QP's rounding.
        plane.offset = std::min((1.0 + normal.dot(d)) / scale,
                                plane.normal.dot(o) - h * plane.normal.lpNorm<1>());
        const double margin = plane.offset - std::max(plane.normal.dot(a), plane.normal.dot(b));
        ok = margin >= kSeedInsideMargin;
        slack *= kSeedSlackGrowth * std::max(1.0, kSeedInsideMargin / std::max(margin, kSeedRowSlack));
        if (slack >= 1.0) break;
      }
      if (!ok) {
        if (!ClosestPointPlane(a, b, o, h, &plane)) return result;  // the seed meets the voxel
        ++result.fallback_planes;
      }
      polytope.AddHalfspace(plane.normal, plane.offset);
      // Drop the voxel and every voxel entirely beyond the plane; find the next nearest.
      const double support_shift = h * plane.normal.lpNorm<1>();
      std::size_t kept = 0;
      nearest_key = std::numeric_limits<double>::infinity();
      for (std::size_t r = 0; r < count; ++r) {
        const std::uint32_t j = active[r];
        if (j == i ||
            plane.normal.dot(voxels[j]) - support_shift >= plane.offset - kBeyondSlack) {
          continue;
        }
        const double key = mapped[j].squaredNorm();
        if (key < nearest_key) nearest_key = key, nearest = kept;
        active[kept++] = j;
      }
      count = kept;
    }
    best = std::move(polytope);
    have_best = true;
    if (stretch_round) break;
    result.iterations = iteration + 1;
    // (b) MVIE of the new polytope, warm-started from the current ellipsoid (inside it from
    // the second round on).
    const auto next = MaxVolumeInscribedEllipsoid(
        best, iteration == 0 ? std::optional<Ellipsoid>() : std::optional<Ellipsoid>(ellipsoid),
        options.mvie, &result.newton_steps);
    bool more = next.has_value();
    if (next) {
      const double next_volume = next->Volume();
      more = next_volume > (1.0 + options.min_volume_growth) * volume;
      ellipsoid = *next;
      volume = std::max(volume, next_volume);
    }
    if (!more || iteration + 1 >= options.max_iterations) {
      if (options.final_stretch > 1.0 && next) {
        stretch_round = true;
        continue;
      }
      break;
    }
  }
  if (!have_best) return result;
  result.ok = true;
  result.polytope = std::move(best);
  result.ellipsoid = ellipsoid;
  return result;
}

}  // namespace needle
