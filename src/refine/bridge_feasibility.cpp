#include "needle/refine/bridge_feasibility.hpp"

#include <libalglib/ap.h>
#include <libalglib/linalg.h>
#include <libalglib/optimization.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <utility>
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
// The corridor LP is denser (its position rows, 3 axes); 400 cells cost ~0.4 s, 1000 ~2 s.
constexpr int kCorridorProofCells[] = {200, 400};
// Slack when comparing scales of the grid and of the schedule (as refinement's kScaleEps).
constexpr double kScaleEps = 1e-9;

// What the dual simplex concluded. ALGLIB throws on a degenerate basis it cannot refactor
// ("BasisFreshTrf: degeneracy of B"); that proves nothing either way.
enum class LpVerdict { kNotExcluded, kInfeasible, kSolverError };

LpVerdict Solve(alglib::minlpstate& state) {
  try {
    alglib::minlpoptimize(state);
    alglib::real_1d_array x;
    alglib::minlpreport report;
    alglib::minlpresults(state, x, report);
    return report.terminationtype == kPrimalInfeasible ? LpVerdict::kInfeasible : LpVerdict::kNotExcluded;
  } catch (const alglib::ap_error&) {
    return LpVerdict::kSolverError;
  }
}

// A feasibility LP in n variables scaled to [-1, 1]: zero cost, unit box bounds (the caller
// adds the rows).
void StartFeasibilityLp(int n, alglib::minlpstate* state) {
  alglib::minlpcreate(n, *state);
  alglib::real_1d_array cost;
  cost.setlength(n);
  for (int k = 0; k < n; ++k) cost[k] = 0.0;
  alglib::minlpsetcost(*state, cost);
  alglib::minlpsetbcall(*state, -1.0, 1.0);
}

// One axis: the verdict on the LP of the header.
LpVerdict AxisImpossible(double p0, double v0, double a0, double p1, double v1, double a1, double T,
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
  StartFeasibilityLp(N, &state);  // x_k = c_k / (j_max h)
  alglib::minlpsetlc2dense(state, M, lo, hi, rows);
  alglib::minlpsetalgodss(state, 0.0);
  return Solve(state);
}

std::string ValidateInputs(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to, double duration_s,
                           const VehicleLimits& limits, const BridgeFeasibilityOptions& options) {
  if (const std::string m = options.Validate(); !m.empty()) return "BridgeFeasibilityOptions." + m;
  if (const std::string m = limits.Validate(); !m.empty()) return "limits." + m;
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) return "duration must be finite and > 0";
  if (!from.allFinite() || !to.allFinite()) return "states must be finite";
  return {};
}

// Test 2 of the header: the verdict on its LP. `required[i]`: the polytopes required at
// cell end i (1..N-1).
LpVerdict CorridorLpImpossible(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to, double T,
                          const VehicleLimits& L, const std::vector<std::vector<const HPolytope*>>& required,
                          double margin, const BridgeFeasibilityOptions& o, std::size_t* corridor_rows) {
  const int N = o.cells;
  const double h = T / N, J = L.max_jerk_mps3, A = L.max_acceleration_mps2, V = L.max_velocity_mps;
  const double tol = o.tolerance, slack = o.window_time_slack_s;
  const double inf = alglib::fp_posinf;
  const int n = 3 * N;  // x = c / (j_max h) per axis and cell, in [-1, 1]
  auto var = [&](int ax, int k) { return ax * N + k; };
  auto mid = [&](int k) { return (k + 0.5) * h; };
  const double a_floor = VerticalAccelerationFloor(L);
  // Rows as (column, coefficient) lists, columns ascending, then range [lo, hi].
  std::vector<std::vector<std::pair<int, double>>> terms;
  std::vector<double> lo, hi;
  auto add = [&](std::vector<std::pair<int, double>> row, double l, double u) {
    terms.push_back(std::move(row));
    lo.push_back(l);
    hi.push_back(u);
  };
  for (int ax = 0; ax < 3; ++ax) {
    const double p0 = from(ax, 0), v0 = from(ax, 1), a0 = from(ax, 2);
    const double p1 = to(ax, 0), v1 = to(ax, 1), a1 = to(ax, 2);
    // Eq. 25b-d: the end states (the rows of test 1).
    std::vector<std::pair<int, double>> ra, rv, rp;
    double p_remainder = 0.0;
    for (int k = 0; k < N; ++k) {
      const double lever = T - mid(k);
      ra.push_back({var(ax, k), J * h});
      rv.push_back({var(ax, k), lever * J * h});
      rp.push_back({var(ax, k), 0.5 * lever * lever * J * h});
      p_remainder += J * (lever * h * h / 4.0 + h * h * h / 24.0);
    }
    const double v_remainder = N * J * h * h / 4.0;
    const double da = a1 - a0, dv = v1 - v0 - a0 * T, dp = p1 - p0 - v0 * T - 0.5 * a0 * T * T;
    add(std::move(ra), da - tol, da + tol);
    add(std::move(rv), dv - v_remainder - tol, dv + v_remainder + tol);
    add(std::move(rp), dp - p_remainder - tol, dp + p_remainder + tol);
    // The limits at the interior cell ends.
    const double a_lo = ax == 2 ? a_floor : -A;
    for (int i = 1; i < N; ++i) {
      const double t = i * h;
      std::vector<std::pair<int, double>> a_row, v_row;
      for (int k = 0; k < i; ++k) {
        a_row.push_back({var(ax, k), J * h});
        v_row.push_back({var(ax, k), (t - mid(k)) * J * h});
      }
      add(std::move(a_row), a_lo - a0 - tol, A - a0 + tol);
      const double v_slack = i * J * h * h / 4.0 + tol;
      add(std::move(v_row), -V - v0 - a0 * t - v_slack, V - v0 - a0 * t + v_slack);
    }
  }
  // Eq. 25f at the interior cell ends: p(t_i) = p0 + v0 t + a0 t^2/2 + sum_k c_k (t - mid_k)^2/2
  // + R, |R| <= j_max sum_k ((t - mid_k) h^2/4 + h^3/24) per axis.
  std::size_t polytope_rows = 0;
  for (int i = 1; i < N; ++i) {
    const double t = i * h;
    double remainder = 0.0;
    for (int k = 0; k < i; ++k) remainder += J * ((t - mid(k)) * h * h / 4.0 + h * h * h / 24.0);
    const Eigen::Vector3d free = from.col(0) + from.col(1) * t + 0.5 * from.col(2) * t * t;
    for (const HPolytope* poly : required[i]) {
      for (Eigen::Index r = 0; r < poly->num_faces(); ++r) {
        const Eigen::RowVector3d a = poly->A().row(r);
        std::vector<std::pair<int, double>> row;
        for (int ax = 0; ax < 3; ++ax) {
          if (a(ax) == 0.0) continue;
          for (int k = 0; k < i; ++k) {
            const double lever = t - mid(k);
            row.push_back({var(ax, k), a(ax) * 0.5 * lever * lever * J * h});
          }
        }
        const double bound = poly->b()(r) - margin - a.dot(free.transpose()) +
                             a.cwiseAbs().sum() * (remainder + V * slack) + tol;
        add(std::move(row), -inf, bound);
        ++polytope_rows;
      }
    }
  }
  *corridor_rows = polytope_rows;
  // Rows scaled to unit largest coefficient, for the simplex's pivoting tolerances; CRS input.
  const int m = static_cast<int>(terms.size());
  alglib::integer_1d_array counts;
  counts.setlength(m);
  alglib::real_1d_array al, au;
  al.setlength(m);
  au.setlength(m);
  for (int r = 0; r < m; ++r) {
    double scale = 0.0;
    for (const auto& t : terms[r]) scale = std::max(scale, std::abs(t.second));
    if (scale <= 0.0) scale = 1.0;
    for (auto& t : terms[r]) t.second /= scale;
    al[r] = lo[r] / scale;
    au[r] = hi[r] / scale;
    counts[r] = static_cast<alglib::ae_int_t>(terms[r].size());
  }
  alglib::sparsematrix S;
  alglib::sparsecreatecrs(m, n, counts, S);
  for (int r = 0; r < m; ++r) {
    for (const auto& t : terms[r]) alglib::sparseset(S, r, t.first, t.second);
  }
  alglib::minlpstate state;
  StartFeasibilityLp(n, &state);
  alglib::minlpsetlc2(state, S, al, au, m);
  alglib::minlpsetalgodss(state, 0.0);
  return Solve(state);
}

// Sorted closed intervals of time.
using Intervals = std::vector<std::pair<double, double>>;

void Append(Intervals& list, double t0, double t1) {
  if (!list.empty() && list.back().second >= t0) {
    list.back().second = std::max(list.back().second, t1);
  } else {
    list.push_back({t0, t1});
  }
}

Intervals Intersect(const Intervals& a, const Intervals& b) {
  Intervals out;
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const double t0 = std::max(a[i].first, b[j].first), t1 = std::min(a[i].second, b[j].second);
    if (t0 <= t1) out.push_back({t0, t1});
    (a[i].second < b[j].second) ? ++i : ++j;
  }
  return out;
}

// The windows every zone assignment refinement may use for `run` at `scale` requires
// (CountForcedJumps in the header), in the run's time; *duration: the run's scaled duration.
std::vector<PolytopeWindow> RunZoneWindows(const Trajectory& searched, const Corridor& corridor,
                                           const refine_internal::Run& run, double scale,
                                           const RefineOptions& options, double* duration) {
  std::vector<std::vector<std::size_t>> candidates;
  for (std::size_t k = run.begin; k < run.end; ++k) {
    candidates.push_back(refine_internal::CandidatePolytopes(searched, corridor, k));
  }
  std::vector<int> subs{1};
  if (options.finer_pieces_per_segment > 1 && (scale == 1.0 || run.end - run.begin == 1)) {
    subs.push_back(options.finer_pieces_per_segment);
  }
  std::map<std::size_t, Intervals> common;
  bool first = true;
  for (int sub : subs) {
    for (int doubling = 0; doubling <= options.max_sample_doublings; ++doubling) {
      const int factor = 1 << doubling;
      std::map<std::size_t, Intervals> mine;
      double t_start = 0.0;
      for (std::size_t k = run.begin; k < run.end; ++k) {
        const PolynomialSegment& seg = searched.segment(k);
        const double Tk = seg.duration() * scale;
        // As refinement: n sub-intervals per piece, `sub` pieces per segment.
        const int per_piece = refine_internal::SampleCount(Tk / sub, options.samples_per_piece * factor,
                                                           options.max_sample_interval_s / factor);
        const int m = per_piece * sub;
        const std::vector<std::size_t> zones =
            refine_internal::IntervalPolytopes(seg, corridor, candidates[k - run.begin], m, options.d_safe_m);
        for (int j = 0; j < m;) {
          int e = j + 1;
          while (e < m && zones[e] == zones[j]) ++e;
          Append(mine[zones[j]], t_start + Tk * j / m, t_start + (e == m ? Tk : Tk * e / m));
          j = e;
        }
        t_start += Tk;
      }
      *duration = t_start;
      if (first) {
        common = std::move(mine);
        first = false;
        continue;
      }
      for (auto it = common.begin(); it != common.end();) {
        const auto other = mine.find(it->first);
        if (other == mine.end()) {
          it = common.erase(it);
          continue;
        }
        it->second = Intersect(it->second, other->second);
        ++it;
      }
    }
  }
  std::vector<PolytopeWindow> windows;
  for (const auto& [z, list] : common) {
    for (const auto& [t0, t1] : list) windows.push_back({t0, t1, &corridor.polytopes[z].polytope});
  }
  return windows;
}

}  // namespace

double VerticalAccelerationFloor(const VehicleLimits& limits) {
  return std::max(-limits.max_acceleration_mps2,
                  std::max(0.0, limits.min_thrust_acc_mps2 * std::cos(limits.max_tilt_rad)) - kGravity);
}

std::string BridgeFeasibilityOptions::Validate() const {
  if (cells < 2 || cells > kMaxCells) return "cells must be in [2, " + std::to_string(kMaxCells) + "]";
  if (!(std::isfinite(tolerance) && tolerance >= 0.0)) return "tolerance must be finite and >= 0";
  if (!(std::isfinite(window_time_slack_s) && window_time_slack_s >= 0.0)) {
    return "window_time_slack_s must be finite and >= 0";
  }
  return {};
}

BridgeFeasibilityResult CheckBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                               double duration_s, const VehicleLimits& limits,
                                               const BridgeFeasibilityOptions& options) {
  BridgeFeasibilityResult result;
  result.message = ValidateInputs(from, to, duration_s, limits, options);
  if (!result.message.empty()) return result;
  result.status = Status::kSuccess;
  for (int ax = 0; ax < 3; ++ax) {
    const double a_lo = ax == 2 ? VerticalAccelerationFloor(limits) : -limits.max_acceleration_mps2;
    const LpVerdict v = AxisImpossible(from(ax, 0), from(ax, 1), from(ax, 2), to(ax, 0), to(ax, 1), to(ax, 2),
                                       duration_s, a_lo, limits, options);
    result.solver_failed = result.solver_failed || v == LpVerdict::kSolverError;
    if (v == LpVerdict::kInfeasible) {
      result.impossible = true;
      result.axis = ax;
      result.message = std::string("no trajectory within the limits on axis ") + "xyz"[ax];
      return result;
    }
  }
  result.message = result.solver_failed ? "not excluded (the LP solver failed on an axis)" : "not excluded";
  return result;
}

BridgeFeasibilityResult CheckCorridorBridgeFeasibility(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to,
                                                       double duration_s, const VehicleLimits& limits,
                                                       const std::vector<PolytopeWindow>& windows,
                                                       double margin_m,
                                                       const BridgeFeasibilityOptions& options) {
  BridgeFeasibilityResult result;
  result.message = ValidateInputs(from, to, duration_s, limits, options);
  if (result.message.empty() && !(std::isfinite(margin_m) && margin_m >= 0.0)) {
    result.message = "margin must be finite and >= 0";
  }
  for (std::size_t w = 0; w < windows.size() && result.message.empty(); ++w) {
    const PolytopeWindow& win = windows[w];
    if (win.polytope == nullptr || win.polytope->num_faces() == 0) {
      result.message = "window " + std::to_string(w) + " has no polytope";
    } else if (!(std::isfinite(win.t_begin_s) && std::isfinite(win.t_end_s) && win.t_begin_s <= win.t_end_s)) {
      result.message = "window " + std::to_string(w) + " must have finite times, begin <= end";
    }
  }
  if (!result.message.empty()) return result;
  result.status = Status::kSuccess;
  const int N = options.cells;
  const double h = duration_s / N, slack = options.window_time_slack_s, V = limits.max_velocity_mps;
  std::vector<std::vector<const HPolytope*>> required(N + 1);
  for (int i = 0; i <= N; ++i) {
    const double t = i == N ? duration_s : i * h;
    for (const PolytopeWindow& win : windows) {
      if (t < win.t_begin_s - slack || t > win.t_end_s + slack) continue;
      if (std::find(required[i].begin(), required[i].end(), win.polytope) == required[i].end()) {
        required[i].push_back(win.polytope);
      }
    }
  }
  // The fixed ends against the polytopes required there.
  for (int i : {0, N}) {
    const Eigen::Vector3d p = (i == 0 ? from : to).col(0);
    for (const HPolytope* poly : required[i]) {
      for (Eigen::Index r = 0; r < poly->num_faces(); ++r) {
        const Eigen::RowVector3d a = poly->A().row(r);
        if (a.dot(p) - poly->b()(r) + margin_m > a.cwiseAbs().sum() * V * slack + options.tolerance) {
          result.impossible = true;
          result.boundary_outside_zone = true;
          result.message = std::string("the fixed ") + (i == 0 ? "start" : "end") +
                           " position is outside a polytope required there (with the margin)";
          return result;
        }
      }
    }
  }
  const LpVerdict v = CorridorLpImpossible(from, to, duration_s, limits, required, margin_m, options, &result.corridor_rows);
  if (v == LpVerdict::kInfeasible) {
    result.impossible = true;
    result.message = "no trajectory within the limits and the windows' polytopes";
    return result;
  }
  result.solver_failed = v == LpVerdict::kSolverError;
  result.message = result.solver_failed ? "not excluded (the LP solver failed)" : "not excluded";
  return result;
}

ForcedJumpCount CountForcedJumps(const Trajectory& searched, const Trajectory& refined,
                                 const std::vector<std::size_t>& source, const Corridor& corridor,
                                 const RefineOptions& options) {
  ForcedJumpCount out;
  auto jump = [&](std::size_t i) {
    const PolynomialSegment& a = refined.segment(i);
    return (a.Evaluate(a.duration(), 2) - refined.segment(i + 1).Evaluate(0.0, 2)).norm();
  };
  const double max_scale = options.retime_enabled ? options.max_retime_scale : 1.0;
  // The corridor proof's scales: the grid and refinement's own schedule (grid index, or -1).
  std::vector<std::pair<double, int>> scales;
  int grid_size = 0;
  for (double scale = 1.0; scale <= max_scale + 1e-9; scale += kForcedJumpScaleStep) {
    scales.push_back({scale, grid_size++});
  }
  for (double s : refine_internal::RetimeSchedule(options)) {
    const bool on_grid = std::any_of(scales.begin(), scales.end(),
                                     [&](const auto& g) { return std::abs(g.first - s) <= kScaleEps * s; });
    if (!on_grid) scales.push_back({s, -1});
  }
  std::sort(scales.begin(), scales.end());
  // Verdicts of test 1 per proof level and grid scale, shared by both counts: -1 not yet known.
  std::vector<std::vector<signed char>> limits_verdict(std::size(kProofCells));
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
    for (auto& level : limits_verdict) level.assign(grid_size, -1);
    auto limits_impossible = [&](std::size_t level, double duration, int grid) {
      if (grid >= 0 && limits_verdict[level][grid] >= 0) return limits_verdict[level][grid] == 1;
      BridgeFeasibilityOptions proof;
      proof.cells = kProofCells[level];
      const BridgeFeasibilityResult r = CheckBridgeFeasibility(ends.start, ends.goal, duration, options.limits, proof);
      out.solver_failures += r.solver_failed;
      if (grid >= 0) limits_verdict[level][grid] = r.impossible ? 1 : 0;
      return r.impossible;
    };
    bool forced = false;
    for (std::size_t level = 0; !forced && level < std::size(kProofCells); ++level) {
      forced = true;
      for (const auto& [scale, grid] : scales) {
        if (grid < 0) continue;
        forced = limits_impossible(level, T * scale, grid);
        if (!forced) break;
      }
    }
    out.forced_runs += forced;
    // Limits, or limits and corridor, at every scale.
    bool with_corridor = true, outside = false;
    for (std::size_t s = 0; with_corridor && s < scales.size(); ++s) {
      const auto [scale, grid] = scales[s];
      // Cheapest first: test 1 on 200 cells, test 2 on 200 and 400, test 1 on 1000 (~0.5 s).
      bool proven = limits_impossible(0, T * scale, grid);
      if (!proven) {
        double duration = 0.0;
        const std::vector<PolytopeWindow> windows = RunZoneWindows(searched, corridor, run, scale, options, &duration);
        for (int cells : kCorridorProofCells) {
          BridgeFeasibilityOptions proof;
          proof.cells = cells;
          const BridgeFeasibilityResult r = CheckCorridorBridgeFeasibility(ends.start, ends.goal, duration,
                                                                           options.limits, windows, options.d_safe_m, proof);
          out.solver_failures += r.solver_failed;
          outside = outside || r.boundary_outside_zone;
          proven = r.impossible;
          if (proven) break;
        }
      }
      for (std::size_t level = 1; !proven && level < std::size(kProofCells); ++level) {
        proven = limits_impossible(level, T * scale, grid);
      }
      with_corridor = proven;
    }
    out.forced_with_corridor_runs += with_corridor;
    out.boundary_outside_zone_runs += with_corridor && outside;
  }
  return out;
}

}  // namespace needle
