#pragma once
// Convex polytope in half-space form {x | A x <= b} (paper Eq. 8) with unit-norm rows,
// so that b_i - a_i^T x is the distance of x to face i (needed by Eq. 11's d_safe).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace needle {

class HPolytope {
 public:
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, 3>;

  HPolytope() = default;
  // Normalises every row of (A, b). Throws std::invalid_argument for mismatched sizes,
  // a non-finite entry or a (near) zero normal.
  HPolytope(Matrix A, Eigen::VectorXd b);

  static HPolytope FromBox(const Eigen::AlignedBox3d& box);

  // Adds the half-space a^T x <= b (normalised).
  void AddHalfspace(const Eigen::Vector3d& normal, double offset);

  // True iff a_i^T x - b_i + margin <= 0 for every face (Eq. 10 with margin 0, Eq. 11
  // with margin d_safe).
  bool Contains(const Eigen::Vector3d& x, double margin = 0.0) const;

  // min_i (b_i - a_i^T x): the distance to the nearest face plane; positive inside.
  // For a point inside, this is the exact distance to the boundary.
  double FaceClearance(const Eigen::Vector3d& x) const;

  const Matrix& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }
  Eigen::Index num_faces() const { return A_.rows(); }

 private:
  Matrix A_;
  Eigen::VectorXd b_;
};

}  // namespace needle
