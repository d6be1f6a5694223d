#include "verify/convex_hull.hpp"

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <stdexcept>

namespace needle::verify_detail {
namespace {

// Points within this fraction of the set's size from a plane count as on it.
constexpr double kRelativePlaneTolerance = 1e-9;
// Two unit normals closer than this are the same face direction.
constexpr double kNormalTolerance = 1e-7;

struct Plane {
  Eigen::Vector3d normal;  // outward, unit
  double offset;           // normal . x = offset on the plane
};

}  // namespace

ConvexHull ComputeConvexHull(const std::vector<Eigen::Vector3d>& points) {
  const std::size_t n = points.size();
  if (n < 4) throw std::invalid_argument("ComputeConvexHull: needs at least 4 points");
  if (n > kMaxHullPoints) {
    throw std::invalid_argument("ComputeConvexHull: more points than kMaxHullPoints");
  }
  double scale = 0.0;
  for (const auto& p : points) {
    if (!p.allFinite()) throw std::invalid_argument("ComputeConvexHull: non-finite point");
    scale = std::max(scale, (p - points[0]).norm());
  }
  const double eps = kRelativePlaneTolerance * std::max(scale, 1.0);

  std::vector<Plane> planes;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      for (std::size_t k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal = (points[j] - points[i]).cross(points[k] - points[i]);
        const double norm = normal.norm();
        if (!(norm > eps * scale)) continue;  // (nearly) collinear triple
        normal /= norm;
        const double offset = normal.dot(points[i]);
        bool any_above = false;
        bool any_below = false;
        for (const auto& p : points) {
          const double s = normal.dot(p) - offset;
          any_above = any_above || s > eps;
          any_below = any_below || s < -eps;
        }
        if (any_above && any_below) continue;  // cuts through the set: not a face
        if (!any_above && !any_below) continue;  // everything on the plane: flat set
        Plane plane{any_above ? Eigen::Vector3d(-normal) : normal,
                    any_above ? -offset : offset};
        const bool seen = std::any_of(planes.begin(), planes.end(), [&](const Plane& q) {
          return (q.normal - plane.normal).norm() < kNormalTolerance &&
                 std::abs(q.offset - plane.offset) < eps;
        });
        if (!seen) planes.push_back(plane);
      }
    }
  }
  if (planes.size() < 4) {
    throw std::invalid_argument("ComputeConvexHull: the points have no volume (coplanar)");
  }

  ConvexHull hull;
  auto vertex_index = [&](const Eigen::Vector3d& p) {
    for (std::size_t v = 0; v < hull.vertices.size(); ++v) {
      if ((hull.vertices[v] - p).norm() <= eps) return static_cast<int>(v);
    }
    hull.vertices.push_back(p);
    return static_cast<int>(hull.vertices.size() - 1);
  };
  for (const Plane& plane : planes) {
    std::vector<Eigen::Vector3d> on_plane;
    for (const auto& p : points) {
      if (std::abs(plane.normal.dot(p) - plane.offset) > eps) continue;
      const bool duplicate = std::any_of(on_plane.begin(), on_plane.end(),
                                         [&](const Eigen::Vector3d& q) { return (q - p).norm() <= eps; });
      if (!duplicate) on_plane.push_back(p);
    }
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& p : on_plane) centroid += p;
    centroid /= static_cast<double>(on_plane.size());
    const Eigen::Vector3d u = (on_plane[0] - centroid).normalized();
    const Eigen::Vector3d w = plane.normal.cross(u);
    // Ascending angle about the outward normal = counter-clockwise seen from outside.
    std::sort(on_plane.begin(), on_plane.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(w.dot(a - centroid), u.dot(a - centroid)) <
             std::atan2(w.dot(b - centroid), u.dot(b - centroid));
    });
    // Drop points that are not corners of the face polygon (on an edge, or inside the
    // face): with the angular order they show up as non-left turns (Graham scan).
    bool removed = true;
    while (removed && on_plane.size() > 3) {
      removed = false;
      for (std::size_t i = 0; i < on_plane.size(); ++i) {
        const auto& prev = on_plane[(i + on_plane.size() - 1) % on_plane.size()];
        const auto& next = on_plane[(i + 1) % on_plane.size()];
        const double turn = (on_plane[i] - prev).cross(next - on_plane[i]).dot(plane.normal);
        if (turn <= eps * scale) {
          on_plane.erase(on_plane.begin() + static_cast<std::ptrdiff_t>(i));
          removed = true;
          break;
        }
      }
    }
    std::vector<int> face;
    face.reserve(on_plane.size());
    for (const auto& p : on_plane) face.push_back(vertex_index(p));
    hull.faces.push_back(std::move(face));
    hull.normals.push_back(plane.normal);
  }
  return hull;
}

}  // namespace needle::verify_detail
