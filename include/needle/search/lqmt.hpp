#pragma once
// Linear quadratic minimum time (LQMT) control of the s-th order integrator (s = 2, 3)
// between two fully specified states, J(T) = int_0^T ||u||^2 dt + rho T (Eq. 19):
// Verriest & Lewis 1991, "On the linear quadratic minimum-time problem", IEEE TAC 36(7);
// used as heuristic and shot by Liu et al. 2017, "Search-based motion planning for
// quadrotors using linear quadratic minimum time control", IROS.
//
// For fixed T the minimum effort is d^T W(T)^-1 d (d = x1 - e^{AT} x0, W the
// controllability Gramian); per axis, with dp = p1 - p0 (derived symbolically):
//   s = 2: J = rho T + 4 (v0^2 + v0 v1 + v1^2)/T - 12 dp (v0 + v1)/T^2 + 12 dp^2/T^3
//   s = 3: J = rho T + 3 (3 a0^2 - 2 a0 a1 + 3 a1^2)/T
//              + 24 (3 a0 v0 + 2 a0 v1 - 2 a1 v0 - 3 a1 v1)/T^2
//              + 24 (8 v0^2 + 14 v0 v1 + 8 v1^2 - 5 dp (a0 - a1))/T^3
//              - 720 dp (v0 + v1)/T^4 + 720 dp^2/T^5
// The optimal T is a positive real root of dJ/dT = 0, a polynomial of degree 2s; J is
// evaluated at all of them and the least is kept. Because the unconstrained optimum is a
// lower bound on any control that reaches the goal, J* is an admissible (and consistent)
// heuristic for the search, whose edges cost (||u||^2 + rho) tau.
#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/state.hpp"

namespace needle {

struct LqmtSolution {
  bool valid = false;     // false when no positive optimal T exists (from == to)
  double duration_s = 0.0;
  double cost = 0.0;      // J(T*); 0 when !valid
};

// J(T) for a fixed T > 0. order is 2 (p, v used) or 3 (p, v, a used).
double LqmtCost(int order, const State& from, const State& to, double rho, double duration_s);

// The minimum-time-and-effort optimum over T > 0. s = 2 in closed form (Ferrari's quartic
// solution), s = 3 (and any s = 2 case the closed form cannot settle) by the companion matrix.
LqmtSolution SolveLqmt(int order, const State& from, const State& to, double rho);

// The optimum over T > 0 with the end position fixed and the end velocity free (s = 2):
// minimising J over v1 gives per axis 3 (dp - v0 T)^2 / T^3 (the costate of v vanishes at
// T, Bryson & Ho 1975, sec. 5.2), so J(T) = rho T + 3 |v0|^2 / T - 6 dp.v0 / T^2 + 3 |dp|^2 / T^3,
// the s = 2 form above with other coefficients, solved the same way. A lower bound on the
// cost of any s = 2 control that passes `to_position` (whatever its velocity there).
LqmtSolution SolveLqmtFreeVelocity(const State& from, const Eigen::Vector3d& to_position, double rho);

// The reference solver: every root of dJ/dT from the companion-matrix eigenvalues.
LqmtSolution SolveLqmtCompanion(int order, const State& from, const State& to, double rho);

// The optimal polynomial for a fixed T: a cubic (s = 2) or quintic (s = 3) that meets
// (p, v[, a]) at both ends.
SegmentPolynomial LqmtSegment(int order, const State& from, const State& to, double duration_s);

}  // namespace needle
