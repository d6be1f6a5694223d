#include "needle/refine/refine.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "needle/refine/polynomial_bounds.hpp"
#include "refine/refine_test_util.hpp"

namespace needle {
namespace {

using refine_test::Case;
using refine_test::kTau;
using refine_test::AppendPrimitive;
using refine_test::RandomChain;
using refine_test::RoomyCorridor;
using refine_test::SandwichedSegment;

constexpr double kDenseStep = 1e-3;  // 1 ms samples
constexpr double kContinuityTolerance = 1e-6;

bool IsRefined(const PolynomialSegment& s) { return s.degree() == 5; }

// Whether searched segment k was replaced by refined piece(s) (RefineResult::source_segment).
bool SearchedSegmentRefined(const RefineResult& r, std::size_t k) {
  for (std::size_t i = 0; i < r.source_segment.size(); ++i) {
    if (r.source_segment[i] == k && IsRefined(r.trajectory.segment(i))) return true;
  }
  return false;
}

// Every structural promise of the stage: the searched segments in order, each standing for
// itself or for its refined piece(s) (equal pieces with its type and index); the
// attitude-aware ones bit-identical (Eq. 24); C2 at every junction touching a refined piece
// (25b-e); every position-only piece inside its polytope with d_safe at 1 ms samples and by
// the exact certificate (25f).
void ExpectValidRefinement(const Case& c, const RefineResult& r, const RefineOptions& o) {
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  const Trajectory& in = c.trajectory;
  const Trajectory& out = r.trajectory;
  ASSERT_EQ(r.source_segment.size(), out.size());
  // The pieces of searched segment k: [first[k], first[k + 1]).
  std::vector<std::size_t> first(in.size() + 1, out.size());
  for (std::size_t i = out.size(); i-- > 0;) {
    ASSERT_LT(r.source_segment[i], in.size());
    if (i > 0) {
      ASSERT_LE(r.source_segment[i - 1], r.source_segment[i]);
    }
    first[r.source_segment[i]] = i;
  }
  std::vector<char> refined(in.size(), 0);
  double run_scale = 0.0;  // retiming scale of the current run of refined segments
  std::size_t kept = 0, refined_pieces = 0;
  for (std::size_t k = 0; k < in.size(); ++k) {
    ASSERT_LT(first[k], first[k + 1]) << "searched segment " << k << " has no piece";
    const PolynomialSegment& a = in.segment(k);
    const std::size_t n = first[k + 1] - first[k];
    double duration = 0.0;
    for (std::size_t i = first[k]; i < first[k + 1]; ++i) {
      const PolynomialSegment& b = out.segment(i);
      duration += b.duration();
      EXPECT_EQ(a.type(), b.type());
      EXPECT_EQ(a.corridor_index(), b.corridor_index());
      refined[k] = refined[k] || IsRefined(b);
      EXPECT_NEAR(b.duration(), out.segment(first[k]).duration(), 1e-12) << "equal pieces, segment " << k;
    }
    if (a.type() == SegmentType::kAttitudeAware) {
      ASSERT_EQ(n, 1u) << "segment " << k;
      const PolynomialSegment& b = out.segment(first[k]);
      ASSERT_EQ(a.coefficients().cols(), b.coefficients().cols());
      EXPECT_TRUE((a.coefficients().array() == b.coefficients().array()).all()) << "segment " << k;
      run_scale = 0.0;
      continue;
    }
    if (refined[k]) {
      refined_pieces += n;
      EXPECT_TRUE(n == 1 || static_cast<int>(n) == o.finer_pieces_per_segment) << "segment " << k;
      // Retiming scales a whole run uniformly, by at least 1 and at most the maximum.
      const double scale = duration / a.duration();
      EXPECT_GE(scale, 1.0 - 1e-12) << "segment " << k;
      EXPECT_LE(scale, o.max_retime_scale + 1e-12) << "segment " << k;
      if (run_scale > 0.0) {
        EXPECT_NEAR(scale, run_scale, 1e-12) << "segment " << k;
      }
      run_scale = scale;
    } else {  // fallback: kept as searched
      ++kept;
      ASSERT_EQ(n, 1u) << "segment " << k;
      const PolynomialSegment& b = out.segment(first[k]);
      EXPECT_EQ(a.duration(), b.duration()) << "segment " << k;
      EXPECT_TRUE((a.coefficients().array() == b.coefficients().array()).all()) << "segment " << k;
      run_scale = 0.0;
    }
    for (std::size_t i = first[k]; i < first[k + 1]; ++i) {
      const PolynomialSegment& b = out.segment(i);
      const HPolytope& poly = c.corridor.polytopes[*b.corridor_index()].polytope;
      EXPECT_LE(CertifyContainment(b, poly, o.d_safe_m).max_violation_m, 1e-9) << "segment " << k;
      for (double t = 0.0; t <= b.duration(); t += kDenseStep) {
        ASSERT_TRUE(poly.Contains(b.Evaluate(t), o.d_safe_m - 1e-9)) << "segment " << k << " t " << t;
      }
      if (refined[k] && o.limit_policy == LimitPolicy::kEnforce) {
        EXPECT_TRUE(ComputeDerivativeBounds(b).Within(o.limits, 1e-9)) << "segment " << k;
        EXPECT_TRUE(ComputeThrustBounds(b, o.limits.max_tilt_rad).Within(o.limits, 1e-9))
            << "segment " << k;
      }
    }
  }
  for (std::size_t i = 0; i + 1 < out.size(); ++i) {
    if (!refined[r.source_segment[i]] && !refined[r.source_segment[i + 1]]) continue;
    for (int d = 0; d < 3; ++d) {
      const Eigen::Vector3d jump =
          out.segment(i).Evaluate(out.segment(i).duration(), d) - out.segment(i + 1).Evaluate(0.0, d);
      EXPECT_LE(jump.norm(), kContinuityTolerance) << "junction " << i << " derivative " << d;
    }
  }
  // The global start and goal position and velocity are the searched ones (Eq. 25b).
  for (int d = 0; d < 2; ++d) {
    EXPECT_LE((out.Evaluate(0.0, d) - in.Evaluate(0.0, d)).norm(), kContinuityTolerance);
    EXPECT_LE((out.Evaluate(out.duration(), d) - in.Evaluate(in.duration(), d)).norm(),
              kContinuityTolerance);
  }
  EXPECT_LE(r.stats.max_position_jump, kContinuityTolerance);
  EXPECT_LE(r.stats.max_velocity_jump, kContinuityTolerance);
  EXPECT_LE(r.stats.max_acceleration_jump, kContinuityTolerance);
  EXPECT_EQ(r.stats.runs, r.stats.runs_refined + r.stats.runs_split + r.stats.runs_fallback);
  // Every kept span is counted once by its cause.
  EXPECT_EQ(r.stats.segments_kept, kept);
  EXPECT_EQ(r.stats.fallback_causes.total() > 0, kept > 0);
  EXPECT_LE(r.stats.fallback_causes.total(), kept);
  EXPECT_EQ(r.stats.pieces, refined_pieces);
}

std::vector<int> RandomAttitudeAware(std::mt19937& rng, int count) {
  std::uniform_int_distribution<int> n(0, 3), idx(0, count - 1);
  std::vector<int> att;
  for (int k = n(rng); k > 0; --k) att.push_back(idx(rng));
  return att;
}

TEST(RefineTrajectory, RoomyCorridorsAreRefinedContinuousAndSafe) {
  std::mt19937 rng(21);
  RefineOptions o;
  o.limit_policy = LimitPolicy::kReport;
  std::size_t runs = 0, refined = 0, over = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int count = 6 + trial % 10;
    const Case c = RandomChain(rng, count, RandomAttitudeAware(rng, count), o.d_safe_m, 0.2, 0.5);
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);
    runs += r.stats.runs;
    refined += r.stats.runs_refined;
    over += r.stats.pieces_over_limits;
    // The reported maxima are those of the returned pieces.
    double jerk = 0.0;
    for (const auto& s : r.trajectory.segments()) {
      if (IsRefined(s)) jerk = std::max(jerk, ComputeDerivativeBounds(s).max_abs_jerk_mps3);
    }
    EXPECT_NEAR(r.stats.max_jerk_mps3, jerk, 1e-9 * (1 + jerk));
  }
  // With 0.2-0.5 m of slack and the limits only reported, every run is refined, so the
  // checks above bite; the random +-5 m/s^2 inputs make some 0.2 s pieces exceed j_max.
  EXPECT_EQ(refined, runs);
  EXPECT_GT(over, 0u);
}

TEST(RefineTrajectory, EnforcedLimitsHoldOnGentleChains) {
  std::mt19937 rng(29);
  RefineOptions o;
  std::size_t runs = 0, refined = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int count = 6 + trial % 10;
    const Case c = RandomChain(rng, count, RandomAttitudeAware(rng, count), o.d_safe_m, 0.2, 0.5,
                               /*max_input=*/2.0);
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);  // includes the exact limit check of refined pieces
    EXPECT_EQ(r.stats.pieces_over_limits, 0u);
    runs += r.stats.runs;
    refined += r.stats.runs_refined;
  }
  EXPECT_GE(refined, runs * 8 / 10);
}

// Search-like input: lattice inputs (a_max = 10, Delta a = 5) over tau = 0.1 s, two fixed
// attitude-aware segments, roomy boxes per piece. With the limits enforced, the searched
// durations almost never admit a C2 path (jumps of 5-20 m/s^2 every 0.1 s); with the
// retiming most runs are refined, and every refined run meets the limits exactly (checked
// in ExpectValidRefinement), while without it nearly all fall back.
TEST(RefineTrajectory, SearchLikeLatticeChainsAreRefinedWithinLimitsByRetiming) {
  std::mt19937 rng(41);
  RefineOptions o;
  RefineOptions fixed_time = o;
  fixed_time.retime_enabled = false;
  std::size_t runs = 0, refined = 0, retimed = 0, refined_fixed_time = 0;
  constexpr int kTrials = 40;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int count = 16 + trial % 8;
    const Case c = refine_test::LatticeChain(rng, count, {count / 3, 2 * count / 3}, o.d_safe_m,
                                             0.0, 0.1, /*tau=*/0.1);
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);
    EXPECT_EQ(r.stats.pieces_over_limits, 0u);
    EXPECT_GE(r.stats.duration_after_s, r.stats.duration_before_s);
    EXPECT_LE(r.stats.duration_after_s,
              r.stats.duration_before_s * o.max_retime_scale + 1e-9);
    runs += r.stats.runs;
    refined += r.stats.runs_refined;
    retimed += r.stats.runs_retimed;
    const RefineResult f = RefineTrajectory(c.trajectory, c.corridor, fixed_time);
    ExpectValidRefinement(c, f, fixed_time);
    EXPECT_EQ(f.stats.runs_retimed, 0u);
    EXPECT_EQ(f.stats.duration_after_s, f.stats.duration_before_s);
    refined_fixed_time += f.stats.runs_refined;
  }
  std::printf("[ lattice chains ] runs %zu refined %zu (retimed %zu); without retiming %zu\n",
              runs, refined, retimed, refined_fixed_time);
  // Measured: 86 of 120 runs wholly refined (78 retimed), 17 without the retiming. The rest
  // fail mostly at the corridor at x3: slower runs with the same boundary velocities bulge
  // out of these per-piece boxes.
  EXPECT_GE(refined, runs * 65 / 100);
  EXPECT_GT(retimed, 0u);
  EXPECT_GE(refined, 3 * refined_fixed_time);
}

TEST(RefineTrajectory, TightCorridorsStaySafeWithActiveConstraints) {
  std::mt19937 rng(22);
  RefineOptions o;
  std::size_t runs = 0, refined = 0, active = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int count = 6 + trial % 10;
    const Case c = RandomChain(rng, count, RandomAttitudeAware(rng, count), o.d_safe_m, 0.0, 0.03);
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);
    runs += r.stats.runs;
    refined += r.stats.runs_refined;
    for (const auto& s : r.trajectory.segments()) {
      if (!IsRefined(s)) continue;
      const auto cert = CertifyContainment(s, c.corridor.polytopes[*s.corridor_index()].polytope,
                                           o.d_safe_m);
      // Pressed against the tightened wall: the corridor constraint is active.
      active += cert.max_violation_m > -o.solver_margin_m - 1e-3;
    }
  }
  EXPECT_GT(refined, 0u);
  EXPECT_GT(active, 0u);
}

TEST(RefineTrajectory, JerkCostDoesNotIncreaseFromTheSearchedJunctions) {
  std::mt19937 rng(23);
  RefineOptions o;
  // Loose limits: the solver's starting point (the searched junctions joined C2) is then
  // feasible, so the QP optimum cannot cost more.
  o.limits.max_jerk_mps3 = 1e4;
  o.limits.max_acceleration_mps2 = 1e3;
  o.limits.max_velocity_mps = 1e3;
  for (int trial = 0; trial < 40; ++trial) {
    const int count = 6 + trial % 12;
    const Case c = RandomChain(rng, count, RandomAttitudeAware(rng, count), o.d_safe_m, 0.3, 0.6);
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);
    EXPECT_EQ(r.stats.runs_fallback, 0u);
    EXPECT_LE(r.stats.jerk_cost_after, r.stats.jerk_cost_before * (1 + 1e-6) + 1e-9);
    EXPECT_NEAR(r.stats.jerk_cost_after, r.trajectory.JerkCost(), 1e-9 * (1 + r.trajectory.JerkCost()));
  }
}

// Reference: the same min-jerk problem over all quintic coefficients of a run, with the
// boundary (25b-d) and C2 junction (25e) equalities, as one dense KKT system.
std::vector<Eigen::Matrix3Xd> BruteForceMinJerk(const std::vector<double>& durations,
                                                const Eigen::Matrix3d& start,
                                                const Eigen::Matrix3d& goal) {
  const int n = static_cast<int>(durations.size());
  const int nv = 6 * n, ne = 3 * (n + 1);
  auto row = [](double t, int d) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(6);
    for (int k = d; k < 6; ++k) {
      double f = 1;
      for (int i = 0; i < d; ++i) f *= k - i;
      r(k) = f * std::pow(t, k - d);
    }
    return r;
  };
  std::vector<Eigen::Matrix3Xd> out(n, Eigen::Matrix3Xd::Zero(3, 6));
  for (int ax = 0; ax < 3; ++ax) {
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(nv + ne, nv + ne);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nv + ne);
    for (int k = 0; k < n; ++k) {
      const double T = durations[k];
      for (int i = 3; i < 6; ++i) {
        for (int j = 3; j < 6; ++j) {
          const int p = i + j - 5;
          kkt(6 * k + i, 6 * k + j) =
              2.0 * (i * (i - 1) * (i - 2)) * (j * (j - 1) * (j - 2)) * std::pow(T, p) / p;
        }
      }
    }
    int e = nv;
    for (int d = 0; d < 3; ++d, ++e) {
      kkt.block(e, 0, 1, 6) = row(0.0, d);
      rhs(e) = start(ax, d);
    }
    for (int d = 0; d < 3; ++d, ++e) {
      kkt.block(e, 6 * (n - 1), 1, 6) = row(durations[n - 1], d);
      rhs(e) = goal(ax, d);
    }
    for (int k = 0; k + 1 < n; ++k) {
      for (int d = 0; d < 3; ++d, ++e) {
        kkt.block(e, 6 * k, 1, 6) = row(durations[k], d);
        kkt.block(e, 6 * (k + 1), 1, 6) = -row(0.0, d);
      }
    }
    kkt.bottomLeftCorner(ne, nv) = kkt.block(nv, 0, ne, nv);
    kkt.topRightCorner(nv, ne) = kkt.block(nv, 0, ne, nv).transpose();
    kkt.bottomRightCorner(ne, ne).setZero();
    const Eigen::VectorXd sol = kkt.fullPivLu().solve(rhs);
    EXPECT_LE((kkt * sol - rhs).norm(), 1e-8 * (1 + rhs.norm()));
    for (int k = 0; k < n; ++k) out[k].row(ax) = sol.segment(6 * k, 6).transpose();
  }
  return out;
}

Eigen::Matrix3d StateMatrix(const PolynomialSegment& s, double t) {
  Eigen::Matrix3d m;
  for (int d = 0; d < 3; ++d) m.col(d) = s.Evaluate(t, d);
  return m;
}

TEST(RefineTrajectory, MatchesDenseKktReferenceWithoutActiveConstraints) {
  std::mt19937 rng(24);
  RefineOptions o;
  o.limits.max_jerk_mps3 = 1e5;
  o.limits.max_acceleration_mps2 = 1e4;
  o.limits.max_velocity_mps = 1e4;
  // The reference takes the searched boundary states, accelerations included.
  o.start_acceleration = o.goal_acceleration = BoundaryAcceleration::kSearched;
  std::uniform_int_distribution<int> pieces(2, 5);
  for (int trial = 0; trial < 30; ++trial) {
    // Two runs: [0, n1) and [n1 + 1, n1 + 1 + n2) around one fixed attitude-aware segment.
    const int n1 = pieces(rng), n2 = pieces(rng);
    Case c = RandomChain(rng, n1 + 1 + n2, {n1}, o.d_safe_m, 0.1, 0.2);
    // One huge polytope for every position-only piece: no corridor row can be active.
    const std::size_t huge = c.corridor.polytopes.size();
    c.corridor.polytopes.push_back({HPolytope::FromBox(Eigen::AlignedBox3d(
                                        Eigen::Vector3d::Constant(-1e3), Eigen::Vector3d::Constant(1e3))),
                                    SegmentType::kPositionOnly});
    Trajectory t;
    for (const auto& s : c.trajectory.segments()) {
      t.Append(PolynomialSegment(s.coefficients(), s.duration(), s.type(),
                                 s.type() == SegmentType::kPositionOnly ? huge : *s.corridor_index()));
    }
    c.trajectory = t;
    const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
    ExpectValidRefinement(c, r, o);
    ASSERT_EQ(r.stats.runs_refined, 2u);

    const PolynomialSegment& att = c.trajectory.segment(n1);
    const std::vector<double> d1(n1, kTau), d2(n2, kTau);
    const auto ref1 = BruteForceMinJerk(d1, StateMatrix(c.trajectory.segment(0), 0.0), StateMatrix(att, 0.0));
    const PolynomialSegment& last = c.trajectory.segment(n1 + n2);
    const auto ref2 = BruteForceMinJerk(d2, StateMatrix(att, att.duration()),
                                        StateMatrix(last, last.duration()));
    for (int k = 0; k < n1; ++k) {
      const Eigen::Matrix3Xd& got = r.trajectory.segment(k).coefficients();
      EXPECT_LE((got - ref1[k]).norm(), 1e-6 * (1 + ref1[k].norm())) << "trial " << trial << " piece " << k;
    }
    for (int k = 0; k < n2; ++k) {
      const Eigen::Matrix3Xd& got = r.trajectory.segment(n1 + 1 + k).coefficients();
      EXPECT_LE((got - ref2[k]).norm(), 1e-6 * (1 + ref2[k].norm())) << "trial " << trial << " piece " << k;
    }
  }
}

// The run after a fixed segment must start with a sideways acceleration of 5 m/s^2 at rest
// sideways, inside a slab only 1 mm wider than d_safe: no C2 trajectory with the jerk limit
// fits, so the run falls back to the searched segments, which are safe.
TEST(RefineTrajectory, InfeasibleRunFallsBackToTheSearchedSegments) {
  RefineOptions o;
  const double slab = o.d_safe_m + 1e-3;
  Corridor corridor;
  corridor.polytopes.push_back({HPolytope::FromBox(Eigen::AlignedBox3d(
                                    Eigen::Vector3d(-10, -1, -10), Eigen::Vector3d(10, 1, 10))),
                                SegmentType::kAttitudeAware});
  corridor.polytopes.push_back({HPolytope::FromBox(Eigen::AlignedBox3d(
                                    Eigen::Vector3d(-10, -slab, -10), Eigen::Vector3d(10, slab, 10))),
                                SegmentType::kPositionOnly});
  // Attitude-aware segment: decelerating sideways to rest at y = 0 at its end.
  State s;
  s.position = Eigen::Vector3d(0, 0.1, 1);
  s.velocity = Eigen::Vector3d(1, -1, 0);
  const Eigen::Vector3d u_att(0, 5, 0);  // v_y: -1 -> 0 over 0.2 s; y: 0.1 -> 0
  Trajectory t;
  t.Append(PolynomialSegment::FromConstantInput(s, u_att, 2, kTau, SegmentType::kAttitudeAware, 0));
  State s2;
  s2.position = t.segment(0).Evaluate(kTau);
  s2.velocity = t.segment(0).Evaluate(kTau, 1);
  ASSERT_NEAR(s2.position.y(), 0.0, 1e-12);
  ASSERT_NEAR(s2.velocity.y(), 0.0, 1e-12);
  for (int i = 0; i < 4; ++i) {
    t.Append(PolynomialSegment::FromConstantInput(s2, Eigen::Vector3d::Zero(), 2, kTau,
                                                  SegmentType::kPositionOnly, 1));
    s2.position = t.segment(t.size() - 1).Evaluate(kTau);
  }
  const Case c{t, corridor};
  // Whole runs only: the run falls back.
  RefineOptions whole = o;
  whole.split_failing_runs = false;
  const RefineResult w = RefineTrajectory(c.trajectory, c.corridor, whole);
  ExpectValidRefinement(c, w, whole);
  EXPECT_EQ(w.stats.runs, 1u);
  EXPECT_EQ(w.stats.runs_fallback, 1u);
  EXPECT_EQ(w.stats.runs_refined, 0u);
  EXPECT_NE(w.message.find("kept as searched"), std::string::npos) << w.message;
  // With splitting (default) the segment next to the fixed one is kept as searched and the
  // rest may be refined; either way nothing unsafe is returned (checked above).
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  EXPECT_EQ(r.stats.runs_refined, 0u);
  EXPECT_EQ(r.stats.runs_split + r.stats.runs_fallback, 1u);
  EXPECT_FALSE(SearchedSegmentRefined(r, 1));
  EXPECT_NE(r.message.find("kept as searched"), std::string::npos) << r.message;
}

// A 0.4 s position-only segment accelerating at 5 m/s^2 between two fixed hovering ones:
// the one quintic from a = 0 to a = 0 with its velocity change peaks at 1.5 x 5 m/s^2 and
// needs a jerk of 6 x 5 / 0.4 = 75 > 60 m/s^3; two C2 pieces (a free state in the middle)
// spread the ramp and stay within j_max, so the junctions become continuous. Without finer
// pieces the span is retimed instead (slower, so it swings wider) and kept as searched.
TEST(RefineTrajectory, FinerPiecesRefineWhatOneQuinticPerSegmentCannot) {
  RefineOptions o;
  const Trajectory t = SandwichedSegment(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d(5, 0, 0), 0.4, Eigen::Vector3d::Zero());
  const Case c{t, RoomyCorridor()};

  RefineOptions one = o;
  one.finer_pieces_per_segment = 1;
  const RefineResult kept = RefineTrajectory(c.trajectory, c.corridor, one);
  ExpectValidRefinement(c, kept, one);
  EXPECT_EQ(kept.stats.runs_fallback, 1u) << kept.message;
  EXPECT_NE(kept.message.find("jerk (segment 1, 75)"), std::string::npos) << kept.message;
  EXPECT_EQ(kept.trajectory.size(), 3u);

  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);  // C2 at both fixed junctions, limits, containment
  EXPECT_EQ(r.stats.runs_refined, 1u) << r.message;
  EXPECT_EQ(r.stats.spans_in_finer_pieces, 1u);
  EXPECT_EQ(r.stats.runs_retimed, 0u);
  ASSERT_EQ(r.trajectory.size(), 2u + static_cast<std::size_t>(o.finer_pieces_per_segment));
  EXPECT_EQ(r.source_segment, (std::vector<std::size_t>{0, 1, 1, 2}));
  EXPECT_LE(r.stats.max_jerk_mps3, o.limits.max_jerk_mps3 + 1e-9);
  EXPECT_LE(r.trajectory.MaxJunctionJump(2), 1e-6);
}

// The screen's bound is attained (trapezoid and triangle profiles in closed form) and never
// beaten: random jerk-limited acceleration profiles within a_max stay inside the range.
TEST(MaxVelocityChange, IsTheLargestIntegralOfAJerkLimitedAcceleration) {
  constexpr double kA = 10.0, kJ = 60.0;
  // Trapezoid: 0 -> 10 in 1/6 s, hold, 10 -> 0 in 1/6 s over 1 s: 10 - 2 * 10 / 12.
  EXPECT_NEAR(MaxVelocityChange(0.0, 0.0, 1.0, kA, kJ), 10.0 - 2.0 * 100.0 / 120.0, 1e-12);
  // Triangle: 0 -> 3 -> 0 over 0.1 s (the peak 3 < a_max): area 0.15.
  EXPECT_NEAR(MaxVelocityChange(0.0, 0.0, 0.1, kA, kJ), 0.15, 1e-12);
  // Accelerations 10 apart need 1/6 s of jerk at the limit.
  EXPECT_EQ(MaxVelocityChange(-5.0, 5.0, 0.1, kA, kJ), -std::numeric_limits<double>::infinity());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), duration(0.05, 1.0);
  constexpr int kSteps = 400;
  for (int trial = 0; trial < 500; ++trial) {
    const double T = duration(rng), dt = T / kSteps;
    double a = kA * unit(rng), integral = 0.0;
    const double a0 = a;
    for (int i = 0; i < kSteps; ++i) {  // a random walk with |da/dt| <= J, |a| <= A
      const double next = std::clamp(a + kJ * dt * unit(rng), -kA, kA);
      integral += 0.5 * (a + next) * dt;
      a = next;
    }
    const double hi = MaxVelocityChange(a0, a, T, kA, kJ);
    const double lo = -MaxVelocityChange(-a0, -a, T, kA, kJ);
    EXPECT_LE(integral, hi + 1e-9) << "trial " << trial;
    EXPECT_GE(integral, lo - 1e-9) << "trial " << trial;
  }
}

// A single position-only segment between two fixed ones whose acceleration is +10 m/s^2
// while its own is -10: the only C2 piece (the quintic Hermite of the fixed states) must
// average -10 over 0.1 s starting and ending at +10, so its acceleration dips far below
// -a_max at every scale. The screen before the QP sees it: no acceleration profile from +10
// to +10 within a_max and j_max integrates to the segment's velocity change of -1 m/s
// (the least it reaches is +0.85 m/s at 0.1 s), so the fallback is counted as
// "unreachable" and named, without a QP.
TEST(RefineTrajectory, FallbackCauseIsCountedAndNamed) {
  RefineOptions o;
  const Trajectory t = SandwichedSegment(Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(10, 0, 0),
                                         Eigen::Vector3d(-10, 0, 0), 0.1, Eigen::Vector3d(10, 0, 0));
  const Case c{t, RoomyCorridor()};
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  EXPECT_EQ(r.stats.runs_fallback, 1u);
  EXPECT_EQ(r.stats.segments_kept, 1u);
  EXPECT_EQ(r.stats.fallback_causes.unreachable, 1u);
  EXPECT_EQ(r.stats.fallback_causes.total(), 1u);
  EXPECT_GE(r.stats.attempts_screened, 1u);
  EXPECT_EQ(r.stats.attempts, 0u);  // no QP was solved
  EXPECT_NE(r.message.find("velocity change out of reach (segment 1, 1.85)"), std::string::npos)
      << r.message;
  // Retiming makes it worse (the same boundary velocities over a longer time), so the
  // schedule stops early, and says so.
  EXPECT_NE(r.message.find("retiming stopped"), std::string::npos) << r.message;
}

// The fixed segment before the run ends at v_x = v_max while still accelerating, so every
// C2 continuation exceeds v_max at once: the first position-only segment cannot be refined
// at any scale. Splitting keeps that segment as searched (it decelerates) and refines the
// gentle rest of the run, joined C2 to it; without splitting the whole run is lost.
TEST(RefineTrajectory, SplitRunKeepsTheFailingSegmentAndRefinesTheRest) {
  RefineOptions o;
  State s;
  s.position = Eigen::Vector3d(0, 0, 1);
  s.velocity = Eigen::Vector3d(o.limits.max_velocity_mps - 0.5, 0, 0);
  Trajectory t;
  t.Append(PolynomialSegment::FromConstantInput(s, Eigen::Vector3d(5, 0, 0), 2, 0.1,
                                                SegmentType::kAttitudeAware, 0));
  ASSERT_NEAR(t.segment(0).Evaluate(0.1, 1).x(), o.limits.max_velocity_mps, 1e-12);
  AppendPrimitive(t, Eigen::Vector3d(-5, 0, 0), SegmentType::kPositionOnly);
  for (int i = 0; i < 6; ++i) AppendPrimitive(t, Eigen::Vector3d(-5, 0, 0), SegmentType::kPositionOnly);
  const Case c{t, RoomyCorridor()};
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);  // C2 at the kept/refined junction, limits, containment
  EXPECT_EQ(r.stats.runs, 1u);
  EXPECT_EQ(r.stats.runs_split, 1u) << r.message;
  EXPECT_EQ(r.stats.segments_kept, 1u);
  EXPECT_EQ(r.stats.fallback_causes.velocity, 1u) << r.message;
  EXPECT_FALSE(SearchedSegmentRefined(r, 1));
  for (std::size_t i = 2; i < t.size(); ++i) EXPECT_TRUE(SearchedSegmentRefined(r, i)) << i;
  EXPECT_NE(r.message.find("segments [1, 2) kept as searched (split)"), std::string::npos)
      << r.message;

  RefineOptions whole = o;
  whole.split_failing_runs = false;
  const RefineResult w = RefineTrajectory(c.trajectory, c.corridor, whole);
  ExpectValidRefinement(c, w, whole);
  EXPECT_EQ(w.stats.runs_fallback, 1u);
  EXPECT_EQ(w.stats.segments_kept, t.size() - 1);
}

// Limits no C2 trajectory can meet (the run must change its acceleration by several m/s^2
// with |j| <= 0.5 m/s^3) force the fallback too.
TEST(RefineTrajectory, UnreachableLimitsFallBack) {
  std::mt19937 rng(25);
  RefineOptions o;
  o.limits.max_jerk_mps3 = 0.5;
  const Case c = RandomChain(rng, 8, {}, o.d_safe_m, 0.3, 0.5);
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  EXPECT_EQ(r.stats.runs_fallback, 1u);
}

TEST(RefineTrajectory, ZeroBoundaryAccelerationIsImposed) {
  std::mt19937 rng(26);
  RefineOptions o;
  o.start_acceleration = BoundaryAcceleration::kZero;
  o.goal_acceleration = BoundaryAcceleration::kZero;
  const Case c = RandomChain(rng, 10, {4}, o.d_safe_m, 0.4, 0.6);
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  ASSERT_EQ(r.stats.runs_refined, 2u);
  EXPECT_LE(r.trajectory.Evaluate(0.0, 2).norm(), 1e-9);
  EXPECT_LE(r.trajectory.Evaluate(r.trajectory.duration(), 2).norm(), 1e-9);
}

// kGiven (the default): the planner's start and goal accelerations, e.g. a replan's in flight.
TEST(RefineTrajectory, GivenBoundaryAccelerationIsImposed) {
  std::mt19937 rng(26);
  RefineOptions o;
  o.given_start_acceleration_mps2 = Eigen::Vector3d(1.0, -0.5, 0.25);
  o.given_goal_acceleration_mps2 = Eigen::Vector3d(-0.5, 0.0, 0.5);
  const Case c = RandomChain(rng, 10, {4}, o.d_safe_m, 0.4, 0.6);
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  ASSERT_EQ(r.stats.runs_refined, 2u);
  EXPECT_LE((r.trajectory.Evaluate(0.0, 2) - o.given_start_acceleration_mps2).norm(), 1e-9);
  EXPECT_LE((r.trajectory.Evaluate(r.trajectory.duration(), 2) - o.given_goal_acceleration_mps2).norm(), 1e-9);
  RefineOptions bad;
  bad.given_start_acceleration_mps2.x() = std::nan("");
  EXPECT_EQ(RefineTrajectory(c.trajectory, c.corridor, bad).status, Status::kInvalidInput);
}

TEST(RefineTrajectory, OnlyAttitudeAwareSegmentsIsANoOp) {
  std::mt19937 rng(27);
  RefineOptions o;
  const Case c = RandomChain(rng, 4, {0, 1, 2, 3}, o.d_safe_m, 0.1, 0.2);
  const RefineResult r = RefineTrajectory(c.trajectory, c.corridor, o);
  ExpectValidRefinement(c, r, o);
  EXPECT_EQ(r.stats.runs, 0u);
}

TEST(RefineTrajectory, InvalidInputIsReportedNotThrown) {
  std::mt19937 rng(28);
  const Case c = RandomChain(rng, 4, {}, 0.1, 0.1, 0.2);
  RefineOptions bad;
  bad.samples_per_piece = 1;
  RefineResult r = RefineTrajectory(c.trajectory, c.corridor, bad);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("samples_per_piece"), std::string::npos);
  bad = {};
  bad.admm_alpha = 2.0;
  EXPECT_NE(RefineTrajectory(c.trajectory, c.corridor, bad).message.find("admm_alpha"), std::string::npos);

  bad = {};
  bad.limit_margin_fraction = 0.6;
  EXPECT_NE(RefineTrajectory(c.trajectory, c.corridor, bad).message.find("limit_margin_fraction"),
            std::string::npos);
  bad = {};
  bad.max_run_splits = -1;
  EXPECT_NE(RefineTrajectory(c.trajectory, c.corridor, bad).message.find("max_run_splits"),
            std::string::npos);

  r = RefineTrajectory(Trajectory{}, c.corridor, {});
  EXPECT_EQ(r.status, Status::kInvalidInput);

  Trajectory no_index;
  no_index.Append(PolynomialSegment(c.trajectory.segment(0).coefficients(), kTau));
  r = RefineTrajectory(no_index, c.corridor, {});
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("corridor_index"), std::string::npos);
}

}  // namespace
}  // namespace needle
