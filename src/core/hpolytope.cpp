#include "needle/core/hpolytope.hpp"

#include <limits>
#include <stdexcept>

namespace needle {
namespace {
constexpr double kMinNormalNorm = 1e-12;
}

HPolytope::HPolytope(Matrix A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
  if (A_.rows() != b_.size()) throw std::invalid_argument("HPolytope: A and b sizes differ");
  if (!A_.allFinite() || !b_.allFinite()) throw std::invalid_argument("HPolytope: non-finite entry");
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    const double n = A_.row(i).norm();
    if (n < kMinNormalNorm) throw std::invalid_argument("HPolytope: zero normal");
    A_.row(i) /= n;
    b_(i) /= n;
  }
}

HPolytope HPolytope::FromBox(const Eigen::AlignedBox3d& box) {
  Matrix A(6, 3);
  Eigen::VectorXd b(6);
  for (int axis = 0; axis < 3; ++axis) {
    A.row(2 * axis) = Eigen::RowVector3d::Unit(axis);
    b(2 * axis) = box.max()(axis);
    A.row(2 * axis + 1) = -Eigen::RowVector3d::Unit(axis);
    b(2 * axis + 1) = -box.min()(axis);
  }
  return HPolytope(std::move(A), std::move(b));
}

void HPolytope::AddHalfspace(const Eigen::Vector3d& normal, double offset) {
  const double n = normal.norm();
  if (!(n >= kMinNormalNorm) || !normal.allFinite() || !std::isfinite(offset)) {
    throw std::invalid_argument("HPolytope::AddHalfspace: bad half-space");
  }
  A_.conservativeResize(A_.rows() + 1, Eigen::NoChange);
  b_.conservativeResize(b_.size() + 1);
  A_.row(A_.rows() - 1) = normal.transpose() / n;
  b_(b_.size() - 1) = offset / n;
}

bool HPolytope::Contains(const Eigen::Vector3d& x, double margin) const {
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    if (A_.row(i).dot(x) - b_(i) + margin > 0.0) return false;
  }
  return true;
}

double HPolytope::FaceClearance(const Eigen::Vector3d& x) const {
  double clearance = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    clearance = std::min(clearance, b_(i) - A_.row(i).dot(x));
  }
  return clearance;
}

}  // namespace needle
