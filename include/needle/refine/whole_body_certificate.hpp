#pragma once
// The certificate of a vertex-checked piece (refine.hpp, optimize/window.hpp): every body vertex at the flatness
// attitude stays inside the polytope over the piece's whole duration, not only at samples.
//
// For samples t0 < t1 (h = t1 - t0) with slacks s0, s1 (the least distance of a vertex inside
// a face), every body point moves at speed at most L = |v| + |omega| r_max, so
//   slack(t) >= (s0 + s1 - L h) / 2   on [t0, t1].
// Bounds over [t0, t1] (A, J: the piece's exact maxima of |a| and |j|):
//   |v|        <= (|v0| + |v1| + A h) / 2                  (|v| is A-Lipschitz)
//   c = |a + g e3| >= c_lo = (c0 + c1 - J h) / 2            (c is J-Lipschitz)
//   |omega_xy| = |(I - z_b z_b^T) j| / c <= J / c_lo = Omega     (Eq. 33)
//   |psi'|     <= Psi, the exact maximum of the piece's cubic yaw rate over [t0, t1]
//   |x_c . z_b| <= s_hi = max(|x_c . z_b| at t0, t1) + (Omega + Psi) h / 2
//   |omega_z|  <= (Psi + s_hi Omega) / sqrt(1 - s_hi^2)      (flatness.hpp's omega_z)
// An interval whose bound is not met is halved, down to a minimum step; then it fails.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "needle/core/hpolytope.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {

struct VertexCertificate {
  bool contained = false;
  double min_slack_m = 0.0;      // least sampled slack (negative: a vertex outside)
  double time_s = 0.0;           // local time of the failure or of the least slack
  double max_body_rate_radps = 0.0;  // |omega| at the samples
  double max_yaw_rate_radps = 0.0;   // |psi'| at the samples
};

// Certifies every vertex R(t) q + p(t) inside `polytope` on [0, T] with `margin_m` to spare,
// R at the piece's own yaw (which must be set).
VertexCertificate CertifyVertices(const PolynomialSegment& piece, const HPolytope& polytope,
                                  const std::vector<Eigen::Vector3d>& vertices, double margin_m, double step_s,
                                  double min_step_s);

// The exact maximum of |psi'| over [t0, t1] of a piece with its yaw set.
double YawRateBound(const PolynomialSegment& piece, double t0, double t1);

// The exact maximum over [0, T] of |d-th derivative|.
double MaxDerivativeNorm(const PolynomialSegment& piece, int derivative);

}  // namespace needle
