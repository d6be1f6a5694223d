// Ellipsoid-based convex decomposition around a segment (Liu et al., "Planning dynamically
// feasible trajectories for quadrotors using safe flight corridors in 3-D complex
// environments", RA-L 2017, sec. III): implemented from the paper's description, with
// obstacles as voxels instead of points.
#include "corridor/ellipsoid_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace needle::corridor_internal {
namespace {

// Semi-axes below this (m) would make the ellipsoid metric singular.
constexpr double kMinSemiAxis = 1e-3;
// The seed must stay this far (m) inside every obstacle plane.
constexpr double kSeedInsideMargin = 1e-6;
// A voxel whose support is within this (m) of a plane counts as beyond it.
constexpr double kBeyondSlack = 1e-9;
// Relative widening of the ball test that skips voxels outside the fitted ellipsoid.
constexpr double kOutsideSlack = 1e-9;
// Golden-section iterations for the closest point of the seed to a cube (1e-13 of |b - a|).
constexpr int kGoldenIterations = 64;
constexpr double kInvPhi = 0.6180339887498949;

struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Matrix3d rotation;  // columns: the semi-axis directions
  Eigen::Vector3d axes;      // semi-axis lengths
  // Local coordinates scaled to the unit ball.
  Eigen::Vector3d Normalised(const Eigen::Vector3d& x) const {
    return (rotation.transpose() * (x - centre)).cwiseQuotient(axes);
  }
};

// Liu 2017 sec. III-A: start from the ball whose diameter is the seed, then shorten the two
// minor axes, one after the other, until the nearest obstacle inside lies on the boundary.
Ellipsoid FitEllipsoid(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const std::vector<Eigen::Vector3d>& voxels) {
  Ellipsoid e;
  e.centre = 0.5 * (a + b);
  const double half = std::max(0.5 * (b - a).norm(), kMinSemiAxis);
  const Eigen::Vector3d u = (b - a).norm() > kMinSemiAxis ? Eigen::Vector3d((b - a).normalized())
                                                          : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d v = u.unitOrthogonal();
  e.rotation.col(0) = u;
  e.rotation.col(1) = v;
  e.rotation.col(2) = u.cross(v);
  e.axes = Eigen::Vector3d::Constant(half);
  // No semi-axis exceeds `half`, so a voxel farther than that from the centre is outside
  // (tested first, without divisions; widened so that rounding cannot skip a voxel inside).
  const double outside2 = half * half * (1.0 + kOutsideSlack);
  for (int minor = 1; minor <= 2; ++minor) {
    // The obstacle inside the current ellipsoid closest to the centre.
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d closest = Eigen::Vector3d::Zero();
    for (const auto& o : voxels) {
      if ((o - e.centre).squaredNorm() > outside2) continue;
      if (e.Normalised(o).squaredNorm() >= 1.0) continue;
      const double d = (o - e.centre).squaredNorm();
      if (d < best) {
        best = d;
        closest = o;
      }
    }
    if (!std::isfinite(best)) break;
    const Eigen::Vector3d p = e.rotation.transpose() * (closest - e.centre);
    if (minor == 1) {
      // Turn the minor axes about the major one so the point lies in the (u, axis 1) plane,
      // then shorten both minor axes to put it on the boundary.
      const double radial = std::hypot(p.y(), p.z());
      if (radial > 0.0) {
        const Eigen::Vector3d dir = (e.rotation.col(1) * p.y() + e.rotation.col(2) * p.z()) / radial;
        e.rotation.col(1) = dir;
        e.rotation.col(2) = u.cross(dir);
      }
      const double rest = 1.0 - p.x() * p.x() / (e.axes.x() * e.axes.x());
      const double axis = rest > 0.0 ? radial / std::sqrt(rest) : kMinSemiAxis;
      e.axes.y() = e.axes.z() = std::clamp(axis, kMinSemiAxis, e.axes.x());
    } else {
      const double rest = 1.0 - p.x() * p.x() / (e.axes.x() * e.axes.x()) -
                          p.y() * p.y() / (e.axes.y() * e.axes.y());
      const double axis = rest > 0.0 ? std::abs(p.z()) / std::sqrt(rest) : kMinSemiAxis;
      e.axes.z() = std::clamp(axis, kMinSemiAxis, e.axes.y());
    }
  }
  return e;
}

}  // namespace

// The distance to the cube is convex along the segment, so a golden-section search finds its
// minimiser.
Eigen::Vector3d ClosestPointOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c, double h) {
  return a + ClosestParameterOnSegment(a, b, c, h) * (b - a);
}

double ClosestParameterOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const Eigen::Vector3d& c, double h) {
  double lo = 0.0, hi = 1.0;
  auto f = [&](double t) { return PointCubeDistance(a + t * (b - a), c, h); };
  double t1 = hi - kInvPhi * (hi - lo), t2 = lo + kInvPhi * (hi - lo);
  double f1 = f(t1), f2 = f(t2);
  for (int i = 0; i < kGoldenIterations; ++i) {
    if (f1 <= f2) {
      hi = t2;
      t2 = t1;
      f2 = f1;
      t1 = hi - kInvPhi * (hi - lo);
      f1 = f(t1);
    } else {
      lo = t1;
      t1 = t2;
      f1 = f2;
      t2 = lo + kInvPhi * (hi - lo);
      f2 = f(t2);
    }
  }
  double t = 0.5 * (lo + hi);
  if (f(0.0) <= f(t)) t = 0.0;
  if (f(1.0) <= f(t)) t = 1.0;
  return t;
}

double PointCubeDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& c, double h) {
  return ((p - c).cwiseAbs().array() - h).max(0.0).matrix().norm();
}

GrowResult GrowPolytope(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::AlignedBox3d& box, double resolution,
                        std::vector<Eigen::Vector3d>* voxels, double keep_clear_m) {
  GrowResult result;
  const double h = 0.5 * resolution;
  HPolytope polytope = HPolytope::FromBox(box);
  std::vector<Eigen::Vector3d>& remaining = *voxels;
  const Ellipsoid e = FitEllipsoid(a, b, remaining);
  // E^-1 = R diag(1/axes^2) R^T: the gradient of the ellipsoid's quadratic form.
  const Eigen::Matrix3d inverse_shape =
      e.rotation * e.axes.cwiseAbs2().cwiseInverse().asDiagonal() * e.rotation.transpose();
  // Liu 2017 sec. III-B: the obstacle nearest in the ellipsoid metric, repeatedly. The
  // ellipsoid is fixed, so each voxel's metric distance is computed once, and each pass that
  // drops voxels also finds the nearest one left.
  std::size_t count = remaining.size();
  std::vector<double> keys(count);
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < count; ++i) {
    keys[i] = e.Normalised(remaining[i]).squaredNorm();
    if (keys[i] < best) best = keys[i], nearest = i;
  }
  while (count > 0) {
    const Eigen::Vector3d o = remaining[nearest];
    // Tangent plane of the ellipsoid scaled through o, pushed back by the voxel's support
    // so the whole cube is beyond it: min over the cube of n^T x = n^T o - h |n|_1.
    Eigen::Vector3d normal = inverse_shape * (o - e.centre);
    double offset = 0.0;
    bool tangent_ok = normal.norm() > 0.0;
    if (tangent_ok) {
      normal.normalize();
      offset = normal.dot(o) - h * normal.lpNorm<1>();
      // The distance to the plane is affine along the seed: its endpoints decide.
      tangent_ok = std::max(normal.dot(a), normal.dot(b)) <=
                   offset - std::max(kSeedInsideMargin, keep_clear_m);
    }
    if (!tangent_ok) {
      // The plane through the closest points of seed and cube, normal to their join,
      // separates them (both are convex), and its offset is the cube's exact support.
      const Eigen::Vector3d s = ClosestPointOnSegment(a, b, o, h);
      const Eigen::Vector3d v = o + (s - o).cwiseMax(-h * Eigen::Vector3d::Ones())
                                        .cwiseMin(h * Eigen::Vector3d::Ones());
      if ((v - s).norm() <= kSeedInsideMargin) return result;  // the seed meets the voxel
      normal = (v - s).normalized();
      offset = normal.dot(v);
      ++result.fallback_planes;
    }
    polytope.AddHalfspace(normal, offset);
    // Drop every voxel entirely beyond the new plane; o is, by construction of the offset
    // (dropped explicitly so rounding cannot stall the loop).
    const double support_shift = h * normal.lpNorm<1>();
    std::size_t kept = 0, next = 0;
    best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < count; ++i) {
      if (i == nearest || normal.dot(remaining[i]) - support_shift >= offset - kBeyondSlack) continue;
      remaining[kept] = remaining[i];
      keys[kept] = keys[i];
      if (keys[kept] < best) best = keys[kept], next = kept;
      ++kept;
    }
    count = kept;
    nearest = next;
  }
  result.ok = true;
  result.polytope = std::move(polytope);
  return result;
}

}  // namespace needle::corridor_internal
