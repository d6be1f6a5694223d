#include "needle/optimize/window.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "needle/optimize/lbfgs_minimiser.hpp"
#include "needle/optimize/minco.hpp"
#include "needle/optimize/whole_body_objective.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "needle/refine/whole_body_certificate.hpp"

namespace needle {
namespace {



// Tolerance of the exact certificates (rounding of the polynomial maxima).
constexpr double kCertificateTolerance = 1e-9;
// A seed piece that fits no single polytope is halved at most this many times.
constexpr int kMaxHalvings = 2;
// Polytopes ahead of the previous piece's that a piece may be held in (corridor order).
constexpr std::size_t kLookahead = 3;
constexpr int kSeedSamples = 8;
// Share of the body-rate limit the certificate allows the tilt rate of a position-only piece
// (its yaw, planned later within its own limit, adds the rest); the penalty aims below it
// (kTiltRateShare of whole_body_objective.hpp).
constexpr double kTiltRateCertificateShare = 0.9;

// One piece of the seed: [t0, t1] of seed segment `source`.
struct SeedPiece {
  std::size_t source = 0;
  double t0 = 0.0;
  double t1 = 0.0;
  PieceConstraint constraint;
};

// How far the seed part [t0, t1] of `segment` (at its yaw) is from passing `check` in `poly`:
// the largest face violation at its samples (<= 0: it passes there).
double SeedViolation(const PolynomialSegment& segment, double t0, double t1, PieceCheck check, const HPolytope& poly,
                     const BodyShape& body, double centre_clearance) {
  double worst = -std::numeric_limits<double>::infinity();
  for (int k = 0; k <= kSeedSamples; ++k) {
    const double t = t0 + (t1 - t0) * k / kSeedSamples;
    const Eigen::Vector3d p = segment.Evaluate(t, 0);
    if (check == PieceCheck::kCentre) {
      worst = std::max(worst, (poly.A() * p - poly.b()).maxCoeff() + centre_clearance);
      continue;
    }
    const auto R = AttitudeFromFlatOutput(segment.Evaluate(t, 2), segment.Yaw(t));
    if (!R) return std::numeric_limits<double>::infinity();
    for (const auto& q : body.vertices()) worst = std::max(worst, (poly.A() * (*R * q + p) - poly.b()).maxCoeff());
  }
  return worst;
}

// The seed's pieces with their polytopes and checks (window.hpp).
std::vector<SeedPiece> AssignPieces(const Trajectory& seed, std::size_t first_polytope, const Corridor& corridor,
                                    const BodyShape& body, double centre_clearance,
                                    const WholeBodyWindowOptions& options, bool halve = true) {
  std::vector<SeedPiece> pieces;
  std::size_t current = first_polytope;
  for (std::size_t k = 0; k < seed.size(); ++k) {
    const PolynomialSegment& segment = seed.segment(k);
    current = std::min(current, *segment.corridor_index());
    const int parts =
        halve ? std::max(1, static_cast<int>(std::ceil(segment.duration() / options.max_piece_duration_s))) : 1;
    std::vector<std::pair<double, double>> pending;  // latest first
    std::vector<int> halvings;
    for (int part = parts - 1; part >= 0; --part) {
      const double t1 = part + 1 == parts ? segment.duration() : segment.duration() * (part + 1) / parts;
      pending.push_back({segment.duration() * part / parts, t1});
      halvings.push_back(0);
    }
    std::vector<PieceCheck> checks;
    if (segment.type() == SegmentType::kPositionOnly) checks.push_back(PieceCheck::kCentre);
    if (segment.yaw()) checks.push_back(PieceCheck::kVertices);
    while (!pending.empty()) {
      const auto [t0, t1] = pending.back();
      const int halved = halvings.back();
      pending.pop_back();
      halvings.pop_back();
      std::size_t best = current;
      PieceCheck best_check = checks.front();
      double best_violation = std::numeric_limits<double>::infinity();
      for (PieceCheck check : checks) {
        for (std::size_t index = current; index < corridor.polytopes.size() && index <= current + kLookahead; ++index) {
          const double v = SeedViolation(segment, t0, t1, check, corridor.polytopes[index].polytope, body,
                                         centre_clearance);
          if (v < best_violation) {
            best_violation = v;
            best = index;
            best_check = check;
          }
          if (v <= 0.0) break;
        }
        if (best_violation <= 0.0) break;
      }
      if (halve && best_violation > 0.0 && halved < kMaxHalvings) {
        const double middle = 0.5 * (t0 + t1);
        pending.push_back({middle, t1});
        halvings.push_back(halved + 1);
        pending.push_back({t0, middle});
        halvings.push_back(halved + 1);
        continue;
      }
      SeedPiece piece{k, t0, t1, {best, best_check, std::nullopt}};
      if (best_check == PieceCheck::kVertices) {
        piece.constraint.yaw = PieceYaw{segment.Yaw(t0), segment.Yaw(t0, 1), segment.Yaw(t1), segment.Yaw(t1, 1)};
      }
      pieces.push_back(piece);
      current = best;
    }
  }
  return pieces;
}

// The largest tilt rate |omega_xy| = |(I - z_b z_b^T) j| / c (Eq. 33) at samples every
// kRateSample_s: the part of the body rate the position trajectory asks for (the yaw adds
// its own, within its limit).
double SampledTiltRate(const PolynomialSegment& piece) {
  constexpr double kRateSample_s = 0.005;
  const int steps = std::max(1, static_cast<int>(std::ceil(piece.duration() / kRateSample_s)));
  double worst = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double t = piece.duration() * k / steps;
    const Eigen::Vector3d thrust = piece.Evaluate(t, 2) + kGravity * Eigen::Vector3d::UnitZ();
    const double c = thrust.norm();
    if (!(c > 0.0)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d z = thrust / c, j = piece.Evaluate(t, 3);
    worst = std::max(worst, (j - z.dot(j) * z).norm() / c);
  }
  return worst;
}

// The certificate of one optimised piece (window.hpp); "" when it passes.
std::string Certify(const PolynomialSegment& piece, const PieceConstraint& constraint, const Corridor& corridor,
                    const BodyShape& body, const VehicleLimits& limits, double d_safe_m,
                    const WholeBodyWindowOptions& options) {
  const HPolytope& polytope = corridor.polytopes[constraint.polytope].polytope;
  std::ostringstream why;
  if (!WithinDerivativeLimits(piece, limits, kCertificateTolerance)) {
    why << "v, a or j beyond the limits";
  } else if (!ComputeThrustBounds(piece, limits.max_tilt_rad).Within(limits, kCertificateTolerance)) {
    why << "thrust or tilt beyond the limits";
  } else if (constraint.check == PieceCheck::kCentre) {
    if (!IsContained(piece, polytope, d_safe_m, 0.0, piece.duration(), kCertificateTolerance)) {
      why << "centre within d_safe of polytope " << constraint.polytope << "'s faces";
    } else if (const double rate = SampledTiltRate(piece); rate > kTiltRateCertificateShare * limits.max_body_rate_radps) {
      why << "tilt rate " << rate << " rad/s";
    }
  } else {
    const auto cert = CertifyVertices(piece, polytope, body.vertices(), 0.0, options.certificate_step_s,
                                      options.certificate_min_step_s);
    if (!cert.contained) {
      why << "body not certified inside polytope " << constraint.polytope << " (slack " << cert.min_slack_m << " m)";
    } else if (cert.max_body_rate_radps > limits.max_body_rate_radps) {
      why << "body rate " << cert.max_body_rate_radps << " rad/s";
    } else if (cert.max_yaw_rate_radps > limits.max_yaw_rate_radps) {
      why << "yaw rate " << cert.max_yaw_rate_radps << " rad/s";
    }
  }
  return why.str();
}

}  // namespace

std::string WholeBodyWindowOptions::Validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  auto non_negative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  if (!positive(max_piece_duration_s)) return "max_piece_duration_s must be finite and > 0";
  if (!positive(time_weight)) return "time_weight must be finite and > 0";
  if (!positive(penalty_weight)) return "penalty_weight must be finite and > 0";
  if (!(std::isfinite(penalty_growth) && penalty_growth >= 1.0)) return "penalty_growth must be finite and >= 1";
  if (max_penalty_rounds < 1) return "max_penalty_rounds must be >= 1";
  if (samples_per_piece < 1) return "samples_per_piece must be >= 1";
  if (!non_negative(vertex_margin_m)) return "vertex_margin_m must be finite and >= 0";
  if (!non_negative(centre_margin_m)) return "centre_margin_m must be finite and >= 0";
  if (!(limit_margin_fraction >= 0.0 && limit_margin_fraction < 1.0)) return "limit_margin_fraction must be in [0, 1)";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!positive(initial_duration_scale)) return "initial_duration_scale must be finite and > 0";
  if (certify_every < 1) return "certify_every must be >= 1";
  if (!positive(certificate_step_s)) return "certificate_step_s must be finite and > 0";
  if (!positive(certificate_min_step_s) || certificate_min_step_s > certificate_step_s) {
    return "certificate_min_step_s must be finite, > 0 and <= certificate_step_s";
  }
  return {};
}

WholeBodyWindowResult ReplanWindow(const Trajectory& seed, const State& head, const State& tail,
                                   std::size_t first_polytope, const Corridor& corridor, const BodyShape& body,
                                   const VehicleLimits& limits, double d_safe_m,
                                   const WholeBodyWindowOptions& options,
                                   std::chrono::steady_clock::time_point deadline) {
  WholeBodyWindowResult result;
  if (auto m = options.Validate(); !m.empty()) {
    result.failure = m;
    return result;
  }
  const double centre_clearance = d_safe_m + options.centre_margin_m;
  const std::vector<SeedPiece> pieces = AssignPieces(seed, first_polytope, corridor, body, centre_clearance, options);
  std::vector<PieceConstraint> constraints;
  std::vector<SegmentType> types;
  std::vector<std::size_t> indices;
  for (const auto& piece : pieces) {
    constraints.push_back(piece.constraint);
    types.push_back(piece.constraint.check == PieceCheck::kVertices ? SegmentType::kAttitudeAware
                                                                    : SegmentType::kPositionOnly);
    indices.push_back(piece.constraint.polytope);
  }
  WholeBodyOptimizerOptions solver;
  solver.time_weight = options.time_weight;
  solver.samples_per_piece = options.samples_per_piece;
  solver.corridor_margin_m = options.vertex_margin_m;
  solver.limit_margin_fraction = options.limit_margin_fraction;
  solver.max_iterations = options.max_iterations;
  WholeBodyObjective objective(corridor, head, tail, body, limits, solver, constraints, centre_clearance,
                               /*limit_body_rates=*/true);
  const int count = objective.pieces();
  std::vector<double> x(static_cast<std::size_t>(objective.variables()));
  for (int i = 0; i < count; ++i) x[i] = TauFromDuration(options.initial_duration_scale * (pieces[i].t1 - pieces[i].t0));
  for (int i = 0; i + 1 < count; ++i) {
    const Eigen::Vector3d q = seed.segment(pieces[i].source).Evaluate(pieces[i].t1, 0);
    for (int axis = 0; axis < 3; ++axis) x[count + 3 * i + axis] = q(axis);
  }
  objective.set_penalty_weight(options.penalty_weight);
  // The certificate of the pieces at x; "" when they pass (and then they are in `certified`).
  std::vector<PolynomialSegment> certified;
  auto certify = [&](const double* at) {
    objective.Evaluate(at, nullptr);  // leaves the pieces in the MINCO
    const Trajectory candidate = objective.minco().ToTrajectory(types, indices);
    certified.clear();
    for (std::size_t i = 0; i < candidate.size(); ++i) {
      PolynomialSegment piece = candidate.segment(i);
      if (const auto& y = constraints[i].yaw) {
        piece.set_yaw(PolynomialSegment::HermiteYaw(y->yaw0, y->rate0, y->yaw1, y->rate1, piece.duration()));
      }
      const std::string why = Certify(piece, constraints[i], corridor, body, limits, d_safe_m, options);
      if (!why.empty()) return "piece " + std::to_string(i) + ": " + why;
      certified.push_back(std::move(piece));
    }
    return std::string();
  };
  // The optimiser stops at the first certified iterate it is tested at.
  std::string failure = certify(x.data());
  const std::function<bool(const double*)> passes = [&](const double* at) {
    failure = certify(at);
    return failure.empty();
  };
  for (int round = 0; round < options.max_penalty_rounds && !failure.empty(); ++round) {
    const LbfgsOutcome outcome = MinimiseLbfgs(objective, x.data(), solver, deadline, passes, options.certify_every);
    result.iterations += outcome.iterations;
    if (!outcome.stopped) failure = certify(x.data());
    if (failure.empty()) break;
    if (outcome.timed_out) {
      result.timed_out = true;
      failure += " (time budget)";
      break;
    }
    // Continue from where the pieces are now: each held in the polytope (and by the check) its
    // current motion fits best, in corridor order.
    std::vector<PolynomialSegment> now;
    const Trajectory candidate = objective.minco().ToTrajectory(types, indices);
    for (std::size_t i = 0; i < candidate.size(); ++i) {
      PolynomialSegment piece(candidate.segment(i).coefficients(), candidate.segment(i).duration(),
                              seed.segment(pieces[i].source).type(), indices[i]);
      if (seed.segment(pieces[i].source).yaw()) {
        const PieceYaw y = constraints[i].yaw.value_or(PieceYaw{
            seed.segment(pieces[i].source).Yaw(pieces[i].t0), seed.segment(pieces[i].source).Yaw(pieces[i].t0, 1),
            seed.segment(pieces[i].source).Yaw(pieces[i].t1), seed.segment(pieces[i].source).Yaw(pieces[i].t1, 1)});
        piece.set_yaw(PolynomialSegment::HermiteYaw(y.yaw0, y.rate0, y.yaw1, y.rate1, piece.duration()));
      }
      now.push_back(std::move(piece));
    }
    const std::vector<SeedPiece> reassigned =
        AssignPieces(Trajectory(now), first_polytope, corridor, body, centre_clearance, options, /*halve=*/false);
    for (std::size_t i = 0; i < reassigned.size(); ++i) {
      PieceConstraint c = reassigned[i].constraint;
      if (c.check == PieceCheck::kVertices) c.yaw = constraints[i].yaw.value_or(*c.yaw);
      constraints[i] = c;
      types[i] = c.check == PieceCheck::kVertices ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
      indices[i] = c.polytope;
    }
    objective.set_piece_constraints(constraints);
    objective.set_penalty_weight(objective.penalty_weight() * options.penalty_growth);
  }
  if (!failure.empty()) {
    result.failure = failure;
    return result;
  }
  result.trajectory = Trajectory(std::move(certified));
  for (const auto& piece : pieces) result.source_segment.push_back(piece.source);
  return result;
}

}  // namespace needle
