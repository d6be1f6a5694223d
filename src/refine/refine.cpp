#include "needle/refine/refine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "refine/min_jerk_run.hpp"
#include "refine/position_only_runs.hpp"
#include "refine/quintic_hermite.hpp"

namespace needle {
namespace {

// "1.5", "2.25", "3": the retiming scale as a person writes it.
std::string FormatScale(double scale) {
  std::string text = std::to_string(scale);
  text.erase(text.find_last_not_of('0') + 1);
  if (!text.empty() && text.back() == '.') text.pop_back();
  return text;
}

using refine_internal::JunctionState;
using refine_internal::Run;
using refine_internal::CandidatePolytopes;
using refine_internal::IntervalPolytopes;
using refine_internal::SampleCount;
using refine_internal::StateOf;

// Slack of the exact post-solve certificate: floating-point rounding only. The QP keeps
// solver_margin_m of real slack, so a refined piece passing this is inside with d_safe.
constexpr double kCertificateTolerance = 1e-9;
// Sample counts double on every retry; more doublings than this is never useful.
constexpr int kMaxSampleDoublings = 8;
// Upper bound of max_retime_scale: beyond it the run is so slow that fallback is the answer.
constexpr double kMaxRetimeScaleBound = 100.0;
// Slack of the screen (m/s): rounding only, so that it never rejects what could certify.
constexpr double kScreenTolerance = 1e-9;
// Upper bound of max_run_splits: each split costs a full retiming schedule per part.
constexpr int kMaxRunSplits = 64;
// A retimed attempt whose violation of the same limit exceeds the previous scale's by this
// factor counts as made worse by the retiming.
constexpr double kRetimeWorseningRatio = 1.1;
// Upper bound of finer_pieces_per_segment: the QP grows with the pieces; more never helped.
constexpr int kMaxFinerPieces = 8;
// Upper bound of limit_margin_fraction: beyond it the QP would plan for a different vehicle.
constexpr double kMaxLimitMarginFraction = 0.5;

// The quintic piece joining two junction states (Eq. 25: the refined pieces).
PolynomialSegment QuinticPiece(const JunctionState& from, const JunctionState& to, double duration,
                               SegmentType type, std::optional<std::size_t> corridor_index) {
  const refine_internal::Matrix6d M = refine_internal::QuinticHermiteMap(duration);
  Eigen::Matrix3Xd c(3, 6);
  for (int ax = 0; ax < 3; ++ax) {
    refine_internal::Vector6d s;
    s << from(ax, 0), from(ax, 1), from(ax, 2), to(ax, 0), to(ax, 1), to(ax, 2);
    c.row(ax) = (M * s).transpose();
  }
  return PolynomialSegment(std::move(c), duration, type, corridor_index);
}

std::string RunName(const Run& run) {
  return "segments [" + std::to_string(run.begin) + ", " + std::to_string(run.end) + ")";
}

// The first failing check of a refined attempt, in the certificate's order.
struct Verdict {
  RefineFailure failure = RefineFailure::kNone;
  std::size_t segment = 0;  // the failing searched segment
  double amount = 0.0;      // by how much (m for the corridor; the quantity's unit otherwise)
};

}  // namespace

double MaxVelocityChange(double a0, double a1, double duration_s, double max_acceleration_mps2,
                         double max_jerk_mps3) {
  const double T = duration_s, A = max_acceleration_mps2, J = max_jerk_mps3;
  if (std::abs(a1 - a0) > J * T) return -std::numeric_limits<double>::infinity();
  const double peak = 0.5 * (a0 + a1 + J * T);  // where the two ramps meet
  if (peak >= A) return A * T - (A - a0) * (A - a0) / (2.0 * J) - (A - a1) * (A - a1) / (2.0 * J);
  const double up = (peak - a0) / J, down = (peak - a1) / J;
  return a0 * up + 0.5 * J * up * up + a1 * down + 0.5 * J * down * down;
}

std::string_view ToString(RefineFailure failure) {
  switch (failure) {
    case RefineFailure::kNone: return "none";
    case RefineFailure::kCorridor: return "corridor";
    case RefineFailure::kVelocity: return "velocity";
    case RefineFailure::kAcceleration: return "acceleration";
    case RefineFailure::kJerk: return "jerk";
    case RefineFailure::kThrust: return "thrust";
    case RefineFailure::kTilt: return "tilt";
    case RefineFailure::kDiverged: return "diverged";
    case RefineFailure::kUnreachable: return "velocity change out of reach";
  }
  return "unknown";
}

void FailureCounts::Add(RefineFailure failure) {
  switch (failure) {
    case RefineFailure::kNone: break;
    case RefineFailure::kCorridor: ++corridor; break;
    case RefineFailure::kVelocity: ++velocity; break;
    case RefineFailure::kAcceleration: ++acceleration; break;
    case RefineFailure::kJerk: ++jerk; break;
    case RefineFailure::kThrust: ++thrust; break;
    case RefineFailure::kTilt: ++tilt; break;
    case RefineFailure::kDiverged: ++diverged; break;
    case RefineFailure::kUnreachable: ++unreachable; break;
  }
}

std::string RefineOptions::Validate() const {
  auto nonneg = [](double x) { return std::isfinite(x) && x >= 0.0; };
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!nonneg(d_safe_m)) return "d_safe_m must be finite and >= 0";
  if (const std::string m = limits.Validate(); !m.empty()) return "limits." + m;
  if (!given_start_acceleration_mps2.allFinite() || !given_goal_acceleration_mps2.allFinite()) {
    return "given_start_acceleration_mps2 and given_goal_acceleration_mps2 must be finite";
  }
  if (samples_per_piece < 2) return "samples_per_piece must be >= 2";
  if (!pos(max_sample_interval_s)) return "max_sample_interval_s must be finite and > 0";
  if (!nonneg(solver_margin_m)) return "solver_margin_m must be finite and >= 0";
  if (max_sample_doublings < 0 || max_sample_doublings > kMaxSampleDoublings) {
    return "max_sample_doublings must be in [0, " + std::to_string(kMaxSampleDoublings) + "]";
  }
  if (!(std::isfinite(limit_margin_fraction) && limit_margin_fraction >= 0.0 &&
        limit_margin_fraction < kMaxLimitMarginFraction)) {
    return "limit_margin_fraction must be in [0, " + std::to_string(kMaxLimitMarginFraction) + ")";
  }
  if (!nonneg(activation_distance_m)) return "activation_distance_m must be finite and >= 0";
  if (max_constraint_rounds < 1) return "max_constraint_rounds must be >= 1";
  if (admm_max_iterations < 1) return "admm_max_iterations must be >= 1";
  if (!pos(admm_tolerance)) return "admm_tolerance must be finite and > 0";
  if (!pos(admm_rho)) return "admm_rho must be finite and > 0";
  if (!pos(admm_sigma)) return "admm_sigma must be finite and > 0";
  if (!(admm_alpha > 0.0 && admm_alpha < 2.0)) return "admm_alpha must be in (0, 2)";
  if (admm_check_interval < 1) return "admm_check_interval must be >= 1";
  if (!(std::isfinite(retime_scale_growth) && retime_scale_growth > 1.0)) {
    return "retime_scale_growth must be finite and > 1";
  }
  if (retime_admm_max_iterations < 1) return "retime_admm_max_iterations must be >= 1";
  if (!(max_retime_scale >= 1.0 && max_retime_scale <= kMaxRetimeScaleBound)) {
    return "max_retime_scale must be in [1, " + std::to_string(kMaxRetimeScaleBound) + "]";
  }
  if (finer_pieces_per_segment < 1 || finer_pieces_per_segment > kMaxFinerPieces) {
    return "finer_pieces_per_segment must be in [1, " + std::to_string(kMaxFinerPieces) + "]";
  }
  if (max_run_splits < 0 || max_run_splits > kMaxRunSplits) {
    return "max_run_splits must be in [0, " + std::to_string(kMaxRunSplits) + "]";
  }
  return {};
}

RefineResult RefineTrajectory(const Trajectory& searched, const Corridor& corridor,
                              const RefineOptions& options) {
  const auto clock_start = std::chrono::steady_clock::now();
  RefineResult result;
  auto stamp = [&] {
    result.stats.time_ms = std::chrono::duration<double, std::milli>(
                               std::chrono::steady_clock::now() - clock_start)
                               .count();
  };
  if (const std::string m = options.Validate(); !m.empty()) {
    result.message = "RefineOptions." + m;
    stamp();
    return result;
  }
  if (searched.empty()) {
    result.message = "searched trajectory is empty";
    stamp();
    return result;
  }
  const std::size_t M = searched.size();
  for (std::size_t i = 0; i < M; ++i) {
    const PolynomialSegment& seg = searched.segment(i);
    if (seg.degree() > kMaxPolynomialDegree) {
      result.message = "segment " + std::to_string(i) + " has degree above kMaxPolynomialDegree";
      stamp();
      return result;
    }
    if (seg.type() == SegmentType::kPositionOnly &&
        !(seg.corridor_index() && *seg.corridor_index() < corridor.polytopes.size())) {
      result.message = "position-only segment " + std::to_string(i) +
                       " has no corridor_index into the corridor (Eq. 25f needs its Pos-SFC)";
      stamp();
      return result;
    }
  }

  const std::vector<Run> runs = refine_internal::PositionOnlyRuns(searched);
  result.stats.runs = runs.size();
  result.stats.jerk_cost_searched = searched.JerkCost();

  // Eq. 24: every segment starts as searched; refined runs overwrite theirs.
  // Per searched segment, what replaces it: itself, or its refined piece(s).
  std::vector<std::vector<PolynomialSegment>> out(M);
  for (std::size_t i = 0; i < M; ++i) out[i].push_back(searched.segment(i));
  std::vector<char> refined(M, 0);
  std::vector<double> cost_before(M);
  for (std::size_t i = 0; i < M; ++i) cost_before[i] = searched.segment(i).JerkCost();

  refine_internal::RunSettings settings;
  settings.clearance_m = options.d_safe_m + options.solver_margin_m;
  settings.limits = options.limits;
  // The sampled limit rows keep a fraction of each limit in reserve, as solver_margin_m does
  // for the corridor: a quintic pressed against a limit at the samples overshoots between
  // them, and the exact check after the solve holds it to the limit itself.
  const double keep = 1.0 - options.limit_margin_fraction;
  settings.limits.max_velocity_mps *= keep;
  settings.limits.max_acceleration_mps2 *= keep;
  settings.limits.max_jerk_mps3 *= keep;
  settings.activation_distance_m = options.activation_distance_m;
  settings.max_constraint_rounds = options.max_constraint_rounds;
  settings.admm_max_iterations = options.admm_max_iterations;
  settings.admm_tolerance = options.admm_tolerance;
  settings.admm_rho = options.admm_rho;
  settings.admm_sigma = options.admm_sigma;
  settings.admm_alpha = options.admm_alpha;
  settings.admm_check_interval = options.admm_check_interval;
  settings.limit_rows = options.limit_policy == LimitPolicy::kEnforce;
  const bool enforce_limits = settings.limit_rows;

  settings.min_vertical_acceleration_mps2 = options.limits.min_thrust_acc_mps2 - kGravity;

  // The retiming schedule (Eq. 20-21: the searched durations are the initial allocation):
  // 1, g, g^2, ... below max_retime_scale, then max_retime_scale itself.
  const std::vector<double> scales = refine_internal::RetimeSchedule(options);

  refine_internal::MinJerkRunSolver solver;
  std::string fallbacks;
  std::vector<PolynomialSegment> pieces;
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  // A span of a run is refined as one min-jerk problem between fixed boundary states: at
  // first the whole run, then, if it fails and splitting is on, the parts on either side of
  // the segment that failed, which keeps its searched shape (its neighbours join it C2).
  struct Span {
    Run run;
    JunctionState start, goal;
    std::size_t splits = 0;  // how many splits led to it
  };
  std::vector<Span> work;
  for (const Run& whole : runs) {
    // Eq. 25b-d: the run's ends are the global start/goal or the fixed attitude-aware
    // segments' boundary states; these do not change with the retiming, so the fixed
    // segments stay bit-identical and C2-joined.
    const refine_internal::RunEnds ends = refine_internal::RunBoundaryStates(searched, whole, options);
    Span first{whole, ends.start, ends.goal, 0};
    std::size_t refined_segments = 0;
    std::string kept;  // what this run kept as searched, and why
    work.assign(1, first);
    while (!work.empty()) {
    const Span span = work.back();
    work.pop_back();
    const Run& run = span.run;
    refine_internal::RunProblem problem;
    problem.start = span.start;
    problem.goal = span.goal;
    std::vector<std::vector<std::size_t>> candidates;
    for (std::size_t k = run.begin; k < run.end; ++k) {
      candidates.push_back(CandidatePolytopes(searched, corridor, k));
    }
    // The searched junction states; the acceleration jumps there, so take the mean.
    std::vector<JunctionState> searched_junctions;
    for (std::size_t k = run.begin + 1; k < run.end; ++k) {
      const PolynomialSegment& a = searched.segment(k - 1);
      searched_junctions.push_back(0.5 * (StateOf(a, a.duration()) + StateOf(searched.segment(k), 0.0)));
    }

    // The exact certificate of one refined piece (Eq. 25f with d_safe at all times, and the
    // limits), over each stretch of the piece assigned to one polytope.
    auto certify = [&](const PolynomialSegment& piece, const std::vector<std::size_t>& zone,
                       std::size_t k) -> Verdict {
      const double T = piece.duration();
      const int n = static_cast<int>(zone.size());
      for (int j = 0; j < n;) {
        int e = j + 1;
        while (e < n && zone[e] == zone[j]) ++e;
        const double t0 = T * j / n;
        const double t1 = e == n ? T : T * e / n;
        const HPolytope& poly = corridor.polytopes[zone[j]].polytope;
        if (!IsContained(piece, poly, options.d_safe_m, t0, t1, kCertificateTolerance)) {
          return {RefineFailure::kCorridor, k,
                  CertifyContainment(piece, poly, options.d_safe_m, t0, t1).max_violation_m};
        }
        j = e;
      }
      if (!enforce_limits) return {};
      const VehicleLimits& L = options.limits;
      const bool derivatives_ok = WithinDerivativeLimits(piece, L, kCertificateTolerance);
      const DerivativeBounds d = derivatives_ok ? DerivativeBounds{} : ComputeDerivativeBounds(piece);
      if (d.max_abs_velocity_mps > L.max_velocity_mps + kCertificateTolerance) {
        return {RefineFailure::kVelocity, k, d.max_abs_velocity_mps};
      }
      if (d.max_abs_acceleration_mps2 > L.max_acceleration_mps2 + kCertificateTolerance) {
        return {RefineFailure::kAcceleration, k, d.max_abs_acceleration_mps2};
      }
      if (d.max_abs_jerk_mps3 > L.max_jerk_mps3 + kCertificateTolerance) {
        return {RefineFailure::kJerk, k, d.max_abs_jerk_mps3};
      }
      const ThrustBounds t = ComputeThrustBounds(piece, L.max_tilt_rad);
      if (t.min_thrust_acc_mps2 < L.min_thrust_acc_mps2 - kCertificateTolerance) {
        return {RefineFailure::kThrust, k, t.min_thrust_acc_mps2};
      }
      if (t.max_thrust_acc_mps2 > L.max_thrust_acc_mps2 + kCertificateTolerance) {
        return {RefineFailure::kThrust, k, t.max_thrust_acc_mps2};
      }
      if (!(t.min_vertical_thrust_acc_mps2 > 0.0) || t.max_tilt_excess > kCertificateTolerance) {
        return {RefineFailure::kTilt, k, t.max_tilt_excess};
      }
      return {};
    };

    // One attempt at a uniform time scale, each searched segment of the span as `sub` equal
    // pieces: the QP with the durations scaled, then the exact certificate of whatever the
    // solver returned (converged or not: only the certificate decides). Returns kNone on
    // success (pieces filled) or the first failing check.
    auto attempt = [&](double scale, int sub) -> Verdict {
      problem.durations_s.clear();
      problem.initial_junctions.clear();
      for (std::size_t k = run.begin; k < run.end; ++k) {
        const PolynomialSegment& seg = searched.segment(k);
        for (int q = 0; q < sub; ++q) {
          problem.durations_s.push_back(seg.duration() * scale / sub);
          if (q > 0) problem.initial_junctions.push_back(StateOf(seg, seg.duration() * q / sub));
        }
        if (k + 1 < run.end) problem.initial_junctions.push_back(searched_junctions[k - run.begin]);
      }
      // The solver's start: the searched junctions, traversed 1/scale as fast.
      for (JunctionState& j : problem.initial_junctions) {
        j.col(1) /= scale;
        j.col(2) /= scale * scale;
      }
      // Screen (a necessary condition, exact for the limits the certificate holds): can the
      // span's velocity change be reached at all within a_max and j_max at this duration?
      {
        double T = 0.0;
        for (double d : problem.durations_s) T += d;
        const double A = options.limits.max_acceleration_mps2, J = options.limits.max_jerk_mps3;
        for (int ax = 0; ax < 3; ++ax) {
          const double a0 = problem.start(ax, 2), a1 = problem.goal(ax, 2);
          const double dv = problem.goal(ax, 1) - problem.start(ax, 1);
          const double hi = MaxVelocityChange(a0, a1, T, A, J);
          const double lo = -MaxVelocityChange(-a0, -a1, T, A, J);
          const double excess = std::max(dv - hi, lo - dv);
          if (excess > kScreenTolerance) {
            ++result.stats.attempts_screened;
            return {RefineFailure::kUnreachable, run.begin, excess};
          }
        }
      }
      Verdict verdict;
      for (int doubling = 0; doubling <= options.max_sample_doublings; ++doubling) {
        const int factor = 1 << doubling;
        // Each piece's sub-intervals get the polytope holding the searched segment over the
        // same fraction of its duration (the retimed piece is parametrised alike).
        const auto t_zones = Clock::now();
        std::vector<std::vector<std::size_t>> zones;
        problem.interval_polytopes.clear();
        for (std::size_t k = run.begin; k < run.end; ++k) {
          const PolynomialSegment& seg = searched.segment(k);
          const int n = SampleCount(seg.duration() * scale / sub, options.samples_per_piece * factor,
                                    options.max_sample_interval_s / factor);
          const std::vector<std::size_t> whole =
              IntervalPolytopes(seg, corridor, candidates[k - run.begin], n * sub, options.d_safe_m);
          for (int q = 0; q < sub; ++q) {
            zones.emplace_back(whole.begin() + q * n, whole.begin() + (q + 1) * n);
            problem.interval_polytopes.emplace_back();
            for (std::size_t z : zones.back()) {
              problem.interval_polytopes.back().push_back(&corridor.polytopes[z].polytope);
            }
          }
        }
        result.stats.zones_ms += ms_since(t_zones);
        refine_internal::RunSettings attempt_settings = settings;
        if (scale > 1.0) {
          attempt_settings.admm_max_iterations =
              std::min(settings.admm_max_iterations, options.retime_admm_max_iterations);
        }
        const auto t_solve = Clock::now();
        const refine_internal::RunSolution sol = solver.Solve(problem, attempt_settings);
        result.stats.solve_ms += ms_since(t_solve);
        ++result.stats.attempts;
        result.stats.attempts_unconstrained += sol.unconstrained;
        result.stats.qp_iterations += sol.iterations;
        result.stats.qp_rows = std::max(result.stats.qp_rows, sol.working_rows);
        bool finite = true;
        for (const auto& s : sol.junctions) finite = finite && s.allFinite();
        if (!finite) return {RefineFailure::kDiverged, run.begin, 0.0};
        const auto t_certify = Clock::now();
        pieces.clear();
        verdict = {};
        for (std::size_t i = 0; i < problem.durations_s.size() && verdict.failure == RefineFailure::kNone; ++i) {
          const std::size_t k = run.begin + i / sub;
          const PolynomialSegment& seg = searched.segment(k);
          PolynomialSegment piece = QuinticPiece(sol.junctions[i], sol.junctions[i + 1], problem.durations_s[i],
                                                 seg.type(), seg.corridor_index());
          verdict = certify(piece, zones[i], k);
          if (verdict.failure == RefineFailure::kNone) pieces.push_back(std::move(piece));
        }
        result.stats.certify_ms += ms_since(t_certify);
        if (verdict.failure == RefineFailure::kNone) return verdict;
        pieces.clear();
        // More samples only help a QP solution that met every sample but not the exact
        // check; a single piece has no freedom at all.
        if (!sol.solved || problem.durations_s.size() == 1) return verdict;
      }
      return verdict;
    };

    Verdict verdict;
    std::optional<std::size_t> first_failing;  // the failing segment at the searched timing
    std::string history;  // the failing check per scale, for the message
    double used_scale = 1.0;
    Verdict previous;
    for (double scale : scales) {
      used_scale = scale;
      verdict = attempt(scale, 1);
      // Quintics that need more than j_max get a second chance with each segment split into
      // finer pieces (RefineOptions::finer_pieces_per_segment): at the searched timing, and
      // at every scale for a span of one segment, whose single quintic has no freedom at all.
      const bool finer_here = scale == 1.0 || run.end - run.begin == 1;
      if (verdict.failure == RefineFailure::kJerk && finer_here && options.finer_pieces_per_segment > 1) {
        const Verdict finer = attempt(scale, options.finer_pieces_per_segment);
        if (finer.failure == RefineFailure::kNone) {
          verdict = finer;
          ++result.stats.spans_in_finer_pieces;
          break;
        }
      }
      if (verdict.failure == RefineFailure::kNone) break;
      if (!first_failing) first_failing = verdict.segment;
      // Retiming helps a span that lacks time (its violation shrinks as it slows down). One
      // whose violation of the same limit grows with the scale is made worse by it: the
      // boundary velocities stay while the span slows, so it swings wider. Stop there. A
      // slowed span that leaves its corridor stops at once, for the same reason: between
      // fixed end velocities a longer span overshoots further (forest seeds 1..20,
      // bench/refine_bench: of 583 spans that left the corridor at a scale above 1, none
      // certified at a larger one, and their attempts took 23% of the solve time).
      const bool worse =
          scale > 1.0 &&
          (verdict.failure == RefineFailure::kCorridor ||
           (verdict.failure == previous.failure &&
            verdict.amount > kRetimeWorseningRatio * previous.amount));
      previous = verdict;
      history += std::string(history.empty() ? "" : ", ") + std::string(ToString(verdict.failure)) +
                 " (segment " + std::to_string(verdict.segment) + ", " +
                 FormatScale(verdict.amount) + ") at x" + FormatScale(scale);
      if (options.retime_stop_when_worse && worse) {
        history += ", retiming stopped (worse)";
        break;
      }
    }

    if (verdict.failure != RefineFailure::kNone) {
      const std::size_t k = std::clamp(*first_failing, run.begin, run.end - 1);
      if (options.split_failing_runs && run.end - run.begin > 1 &&
          span.splits < static_cast<std::size_t>(options.max_run_splits)) {
        // Keep segment k as searched and refine what lies on either side of it, each part
        // joined C2 to k's searched boundary states.
        const PolynomialSegment& keep = searched.segment(k);
        if (k + 1 < run.end) {
          work.push_back({{k + 1, run.end}, StateOf(keep, keep.duration()), span.goal, span.splits + 1});
        }
        if (k > run.begin) {
          work.push_back({{run.begin, k}, span.start, StateOf(keep, 0.0), span.splits + 1});
        }
        result.stats.fallback_causes.Add(verdict.failure);
        ++result.stats.segments_kept;
        kept += (kept.empty() ? "" : "; ") + RunName({k, k + 1}) + " kept as searched (split): " +
                history;
        continue;
      }
      result.stats.fallback_causes.Add(verdict.failure);
      result.stats.segments_kept += run.end - run.begin;
      kept += (kept.empty() ? "" : "; ") + RunName(run) + " kept as searched: " + history;
      continue;
    }
    refined_segments += run.end - run.begin;
    ++result.stats.spans_refined;
    if (used_scale > 1.0) ++result.stats.runs_retimed;
    result.stats.max_retime_scale = std::max(result.stats.max_retime_scale, used_scale);
    result.stats.pieces += pieces.size();
    {
      // Stats::jerk_cost_before: the solver's starting point at the returned durations.
      std::vector<JunctionState> guess{problem.start};
      guess.insert(guess.end(), problem.initial_junctions.begin(), problem.initial_junctions.end());
      guess.push_back(problem.goal);
      double guess_cost = 0.0;
      for (std::size_t i = 0; i < problem.durations_s.size(); ++i) {
        guess_cost +=
            QuinticPiece(guess[i], guess[i + 1], problem.durations_s[i], SegmentType::kPositionOnly, std::nullopt)
                .JerkCost();
      }
      cost_before[run.begin] = guess_cost;
      for (std::size_t k = run.begin + 1; k < run.end; ++k) cost_before[k] = 0.0;
    }
    for (const PolynomialSegment& piece : pieces) {
      const DerivativeBounds b = ComputeDerivativeBounds(piece);
      result.stats.max_velocity_mps = std::max(result.stats.max_velocity_mps, b.max_abs_velocity_mps);
      result.stats.max_acceleration_mps2 =
          std::max(result.stats.max_acceleration_mps2, b.max_abs_acceleration_mps2);
      result.stats.max_jerk_mps3 = std::max(result.stats.max_jerk_mps3, b.max_abs_jerk_mps3);
      result.stats.pieces_over_limits += !b.Within(options.limits, kCertificateTolerance);
    }
    const std::size_t per_segment = pieces.size() / (run.end - run.begin);
    for (std::size_t k = run.begin; k < run.end; ++k) {
      const auto first = pieces.begin() + static_cast<std::ptrdiff_t>((k - run.begin) * per_segment);
      out[k].assign(std::make_move_iterator(first),
                    std::make_move_iterator(first + static_cast<std::ptrdiff_t>(per_segment)));
      refined[k] = 1;
    }
    }  // spans of the run
    const std::size_t length = whole.end - whole.begin;
    if (refined_segments == length) {
      ++result.stats.runs_refined;
    } else if (refined_segments > 0) {
      ++result.stats.runs_split;
    } else {
      ++result.stats.runs_fallback;
    }
    if (!kept.empty()) fallbacks += (fallbacks.empty() ? "" : "; ") + kept;
  }

  std::vector<PolynomialSegment> flat;
  for (std::size_t i = 0; i < M; ++i) {
    for (PolynomialSegment& piece : out[i]) {
      flat.push_back(std::move(piece));
      result.source_segment.push_back(i);
    }
  }
  result.trajectory = Trajectory(std::move(flat));
  result.stats.duration_before_s = searched.duration();
  result.stats.duration_after_s = result.trajectory.duration();
  for (std::size_t i = 0; i < M; ++i) result.stats.jerk_cost_before += cost_before[i];
  result.stats.jerk_cost_after = result.trajectory.JerkCost();
  for (std::size_t i = 0; i + 1 < result.source_segment.size(); ++i) {
    if (!refined[result.source_segment[i]] && !refined[result.source_segment[i + 1]]) continue;
    const PolynomialSegment& a = result.trajectory.segment(i);
    const PolynomialSegment& b = result.trajectory.segment(i + 1);
    auto jump = [&](int d) { return (a.Evaluate(a.duration(), d) - b.Evaluate(0.0, d)).norm(); };
    result.stats.max_position_jump = std::max(result.stats.max_position_jump, jump(0));
    result.stats.max_velocity_jump = std::max(result.stats.max_velocity_jump, jump(1));
    result.stats.max_acceleration_jump = std::max(result.stats.max_acceleration_jump, jump(2));
  }
  result.status = Status::kSuccess;
  result.message = std::to_string(result.stats.runs_refined) + " of " +
                   std::to_string(result.stats.runs) + " position-only runs refined";
  if (result.stats.runs_split > 0) {
    result.message += ", " + std::to_string(result.stats.runs_split) + " in part";
  }
  if (!fallbacks.empty()) result.message += "; " + fallbacks;
  stamp();
  return result;
}

}  // namespace needle
