#include "needle/refine/bridge_feasibility.hpp"

#include <libalglib/optimization.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "needle/core/constants.hpp"
#include "refine/position_only_runs.hpp"

namespace needle {
namespace {

// Beyond this many cells the dense LP costs seconds and the remainders are already ~1e-8.
constexpr int kMaxCells = 4000;
// ALGLIB's report codes (minlpresults): the dual simplex proved the LP primal infeasible.
constexpr int kPrimalInfeasible = -3;
// CountForcedJumps: a coarse LP first, a finer one (5x tighter remainders) for the rest.
constexpr int kProofCells[] = {200, 1000};

// One axis: true if the LP of the header is infeasible.
bool AxisImpossible(double p0, double v0, double a0, double p1, double v1, double a1, double T,
                    double a_lo, const VehicleLimits& L, const BridgeFeasibilityOptions& o) {
  const int N = o.cells;
  const double h = T / N, J = L.max_jerk_mps3, A = L.max_acceleration_mps2, V = L.max_velocity_mps;
  const double tol = o.tolerance;
  const int rows = 3 + 2 * (N - 1);
  alglib::real_2d_array M;
  alglib::real_1d_array lo, hi;
  M.setlength(rows, N);
  lo.setlength(rows);
  hi.setlength(rows);
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < N; ++k) M[r][k] = 0.0;
  }
  auto mid = [&](int k) { return (k + 0.5) * h; };
  // End acceleration (exact), end velocity and end position (remainders bounded).
  double p_remainder = 0.0;
  for (int k = 0; k < N; ++k) {
    const double lever = T - mid(k);
    M[0][k] = J * h;
    M[1][k] = lever * J * h;
    M[2][k] = 0.5 * lever * lever * J * h;
    p_remainder += J * (lever * h * h / 4.0 + h * h * h / 24.0);
  }
  const double v_remainder = N * J * h * h / 4.0;
  const double da = a1 - a0, dv = v1 - v0 - a0 * T, dp = p1 - p0 - v0 * T - 0.5 * a0 * T * T;
  lo[0] = da - tol, hi[0] = da + tol;
  lo[1] = dv - v_remainder - tol, hi[1] = dv + v_remainder + tol;
  lo[2] = dp - p_remainder - tol, hi[2] = dp + p_remainder + tol;
  // The limits at the interior cell ends t_i = i h.
  for (int i = 1; i < N; ++i) {
    const double t = i * h;
    const int ra = 3 + 2 * (i - 1), rv = ra + 1;
    for (int k = 0; k < i; ++k) {
      M[ra][k] = J * h;
      M[rv][k] = (t - mid(k)) * J * h;
    }
    lo[ra] = a_lo - a0 - tol, hi[ra] = A - a0 + tol;
    const double v_slack = i * J * h * h / 4.0 + tol;
    lo[rv] = -V - v0 - a0 * t - v_slack, hi[rv] = V - v0 - a0 * t + v_slack;
  }
  // Rows scaled to unit largest coefficient, for the simplex's pivoting tolerances.
  for (int r = 0; r < rows; ++r) {
    double scale = 0.0;
    for (int k = 0; k < N; ++k) scale = std::max(scale, std::abs(M[r][k]));
    if (scale <= 0.0) continue;
    for (int k = 0; k < N; ++k) M[r][k] /= scale;
    lo[r] /= scale;
    hi[r] /= scale;
  }
  alglib::minlpstate state;
  alglib::minlpcreate(N, state);
  alglib::real_1d_array cost;
  cost.setlength(N);
  for (int k = 0; k < N; ++k) cost[k] = 0.0;
  alglib::minlpsetcost(state, cost);
  alglib::minlpsetbcall(state, -1.0, 1.0);  // x_k = c_k / (j_max h)
  alglib::minlpsetlc2dense(state, M, lo, hi, rows);
  alglib::minlpsetalgodss(state, 0.0);
  alglib::minlpoptimize(state);
  alglib::real_1d_array x;
  alglib::minlpreport report;
  alglib::minlpresults(state, x, report);
  return report.terminationtype == kPrimalInfeasible;
}

}  // namespace

double VerticalAccelerationFloor(const VehicleLimits& limits) {
  return std::max(-limits.max_acceleration_mps2,
                  std::max(0.0, limits.min_thrust_acc_mps2 * std::cos(limits.max_tilt_rad)) - kGravity);
}

std::string BridgeFeasibilityOptions::Validate() const {
  if (cells < 2 || cells > kMaxCells) return "cells must be in [2, " + std::to_string(kMaxCells) + "]";
  if (!(std::isfinite(tolerance) && tolerance >= 0.0)) return "tolerance must be finite and >= 0";
  return {};
}

BridgeFeasibilityResult CheckBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                               double duration_s, const VehicleLimits& limits,
                                               const BridgeFeasibilityOptions& options) {
  BridgeFeasibilityResult result;
  if (const std::string m = options.Validate(); !m.empty()) {
    result.message = "BridgeFeasibilityOptions." + m;
    return result;
  }
  if (const std::string m = limits.Validate(); !m.empty()) {
    result.message = "limits." + m;
    return result;
  }
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    result.message = "duration must be finite and > 0";
    return result;
  }
  if (!from.allFinite() || !to.allFinite()) {
    result.message = "states must be finite";
    return result;
  }
  result.status = Status::kSuccess;
  for (int ax = 0; ax < 3; ++ax) {
    const double a_lo = ax == 2 ? VerticalAccelerationFloor(limits) : -limits.max_acceleration_mps2;
    if (AxisImpossible(from(ax, 0), from(ax, 1), from(ax, 2), to(ax, 0), to(ax, 1), to(ax, 2), duration_s,
                       a_lo, limits, options)) {
      result.impossible = true;
      result.axis = ax;
      result.message = std::string("no trajectory within the limits on axis ") + "xyz"[ax];
      return result;
    }
  }
  result.message = "not excluded";
  return result;
}

ForcedJumpCount CountForcedJumps(const Trajectory& searched, const Trajectory& refined,
                                 const std::vector<std::size_t>& source, const RefineOptions& options) {
  ForcedJumpCount out;
  auto jump = [&](std::size_t i) {
    const PolynomialSegment& a = refined.segment(i);
    return (a.Evaluate(a.duration(), 2) - refined.segment(i + 1).Evaluate(0.0, 2)).norm();
  };
  for (const refine_internal::Run& run : refine_internal::PositionOnlyRuns(searched)) {
    bool continuous = true;  // at every junction of the refined trajectory touching the run
    for (std::size_t i = 0; i + 1 < refined.size() && i + 1 < source.size(); ++i) {
      const bool touches = (source[i] >= run.begin && source[i] < run.end) ||
                           (source[i + 1] >= run.begin && source[i + 1] < run.end);
      continuous = continuous && (!touches || jump(i) < kContinuousAccelerationJump);
    }
    if (continuous) continue;
    ++out.discontinuous_runs;
    const refine_internal::RunEnds ends = refine_internal::RunBoundaryStates(searched, run, options);
    double T = 0.0;
    for (std::size_t k = run.begin; k < run.end; ++k) T += searched.segment(k).duration();
    const double max_scale = options.retime_enabled ? options.max_retime_scale : 1.0;
    bool forced = false;
    for (int cells : kProofCells) {
      BridgeFeasibilityOptions proof;
      proof.cells = cells;
      forced = true;
      for (double scale = 1.0; forced && scale <= max_scale + 1e-9; scale += kForcedJumpScaleStep) {
        forced = CheckBridgeFeasibility(ends.start, ends.goal, T * scale, options.limits, proof).impossible;
      }
      if (forced) break;
    }
    out.forced_runs += forced;
  }
  return out;
}

}  // namespace needle
