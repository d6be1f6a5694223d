#pragma once
// Motion primitives of an s-th order integrator under constant input (paper Eq. 15-16):
// the (2r + 1)^3 inputs of the lattice u_max / r and the resulting polynomial segments.
#include <Eigen/Core>
#include <vector>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/state.hpp"

namespace needle {

// The input lattice {-r..r}^3 * (u_max / r), in a fixed order (z slowest, x fastest).
std::vector<Eigen::Vector3d> InputLattice(double max_input, int samples_per_side);

// p(t) = p0 + v0 t + u t^2 / 2 (s = 2), or p0 + v0 t + a0 t^2 / 2 + u t^3 / 6 (s = 3),
// the same coefficients as PolynomialSegment::FromConstantInput.
SegmentPolynomial PrimitiveSegment(const State& from, const Eigen::Vector3d& input, int order,
                                   double duration_s);

// The state at the end of a primitive (s = 2: the acceleration is the input, so that the
// attitude at the node is the one the primitive flew with).
State PrimitiveEndState(const State& from, const Eigen::Vector3d& input, int order,
                        double duration_s);

// Eq. 19 for a constant input: (||u||^2 + rho) tau.
inline double PrimitiveCost(const Eigen::Vector3d& input, double rho, double duration_s) {
  return (input.squaredNorm() + rho) * duration_s;
}

}  // namespace needle
