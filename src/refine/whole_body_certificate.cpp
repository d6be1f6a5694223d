#include "needle/refine/whole_body_certificate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/polynomial_basis.hpp"
#include "needle/refine/polynomial_bounds.hpp"

namespace needle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// What a sample of the piece gives the bound: the pose, its slack and the quantities that
// bound the motion to the next sample.
struct Sample {
  double t = 0.0;
  bool defined = false;  // flatness and the yaw gave an attitude
  double slack = -kInf;
  double speed = 0.0;        // |v|
  double speed_xy = 0.0;     // |v_xy|
  double thrust = 0.0;       // c
  double heading_dot = 0.0;  // |x_c . z_b|
  double body_rate = 0.0;    // |omega|
  double yaw_rate = 0.0;     // |psi'|
};

}  // namespace

double MaxDerivativeNorm(const PolynomialSegment& piece, int derivative) {
  // |p^(d)(t)|^2 as one polynomial: the sum over the axes of the squared derivative.
  const int degree = piece.degree() - derivative;
  if (degree < 0) return 0.0;
  std::vector<double> square(static_cast<std::size_t>(2 * degree + 1), 0.0);
  const Eigen::Matrix3Xd& c = piece.coefficients();
  for (int axis = 0; axis < 3; ++axis) {
    for (int i = 0; i <= degree; ++i) {
      const double ci = FallingFactorial(i + derivative, derivative) * c(axis, i + derivative);
      for (int k = 0; k <= degree; ++k) {
        square[static_cast<std::size_t>(i + k)] +=
            ci * FallingFactorial(k + derivative, derivative) * c(axis, k + derivative);
      }
    }
  }
  return std::sqrt(std::max(0.0, MaximizePolynomial(square, 0.0, piece.duration()).value));
}

double YawRateBound(const PolynomialSegment& piece, double t0, double t1) {
  // psi' is quadratic: extreme at the ends or at its vertex.
  double best = std::max(std::abs(piece.Yaw(t0, 1)), std::abs(piece.Yaw(t1, 1)));
  const double curvature = piece.Yaw(0.0, 3);  // 6 y3
  if (curvature != 0.0) {
    const double t = -piece.Yaw(0.0, 2) / curvature;
    if (t > t0 && t < t1) best = std::max(best, std::abs(piece.Yaw(t, 1)));
  }
  return best;
}

VertexCertificate CertifyVertices(const PolynomialSegment& piece, const HPolytope& polytope,
                                  const std::vector<Eigen::Vector3d>& vertices, double margin_m, double step_s,
                                  double min_step_s) {
  const double T = piece.duration();
  const double max_acc = MaxDerivativeNorm(piece, 2);
  const double max_jerk = MaxDerivativeNorm(piece, 3);
  double radius = 0.0;
  for (const auto& q : vertices) radius = std::max(radius, q.norm());
  const auto& A = polytope.A();
  const auto& b = polytope.b();

  VertexCertificate out;
  out.min_slack_m = kInf;
  auto sample = [&](double t) {
    Sample s;
    s.t = t;
    const Eigen::Vector3d p = piece.Evaluate(t, 0), v = piece.Evaluate(t, 1),
                          a = piece.Evaluate(t, 2), j = piece.Evaluate(t, 3);
    s.speed = v.norm();
    s.speed_xy = v.head<2>().norm();
    const double psi = piece.Yaw(t);
    FlatOutput flat;
    flat.acceleration = a;
    flat.jerk = j;
    flat.yaw = psi;
    flat.yaw_rate = piece.Yaw(t, 1);
    const FlatState state = ComputeFlatState(flat);
    if (state.status != FlatnessStatus::kOk) return s;
    s.defined = true;
    s.slack = kInf;  // a polytope without faces bounds nothing
    s.thrust = state.thrust_acc;
    const Eigen::Vector3d x_c(std::cos(psi), std::sin(psi), 0.0);
    s.heading_dot = std::abs(x_c.dot(state.rotation.col(2)));
    s.body_rate = state.body_rates.norm();
    s.yaw_rate = std::abs(flat.yaw_rate);
    for (const auto& q : vertices) {
      const Eigen::Vector3d x = state.rotation * q + p;
      s.slack = std::min(s.slack, (b - A * x).minCoeff() - margin_m);
    }
    out.max_body_rate_radps = std::max(out.max_body_rate_radps, s.body_rate);
    out.max_yaw_rate_radps = std::max(out.max_yaw_rate_radps, s.yaw_rate);
    if (s.slack < out.min_slack_m) {
      out.min_slack_m = s.slack;
      out.time_s = t;
    }
    return s;
  };
  // Lower bound of the slack over [s0.t, s1.t] (header comment); -inf when unbounded.
  auto interval_bound = [&](const Sample& s0, const Sample& s1) {
    if (!s0.defined || !s1.defined) return -kInf;
    const double h = s1.t - s0.t;
    const double thrust_low = 0.5 * (s0.thrust + s1.thrust - max_jerk * h);
    const double yaw_rate = YawRateBound(piece, s0.t, s1.t);
    if (!(thrust_low > 0.0) || !std::isfinite(yaw_rate)) return -kInf;
    const double tilt_rate = max_jerk / thrust_low;
    const double s_hi = std::max(s0.heading_dot, s1.heading_dot) + 0.5 * (tilt_rate + yaw_rate) * h;
    if (!(s_hi < 1.0)) return -kInf;
    const double body_rate = tilt_rate + (yaw_rate + s_hi * tilt_rate) / std::sqrt(1.0 - s_hi * s_hi);
    const double speed = 0.5 * (s0.speed + s1.speed + max_acc * h);
    return 0.5 * (s0.slack + s1.slack - (speed + body_rate * radius) * h);
  };

  // Depth-first over the intervals, halving where the bound is not met.
  const int steps = std::max(1, static_cast<int>(std::ceil(T / step_s)));
  Sample left = sample(0.0);
  std::vector<Sample> stack;
  for (int k = 1; k <= steps; ++k) {
    stack.push_back(sample(T * k / steps));
    while (!stack.empty()) {
      const Sample& right = stack.back();
      if (left.defined && left.slack < 0.0) return out;  // a sampled vertex is outside
      if (interval_bound(left, right) >= 0.0) {
        left = right;
        stack.pop_back();
        continue;
      }
      if (right.t - left.t <= min_step_s) {
        out.time_s = left.t;
        return out;
      }
      stack.push_back(sample(0.5 * (left.t + right.t)));
    }
  }
  if (left.defined && left.slack < 0.0) return out;
  out.contained = true;
  return out;
}

}  // namespace needle
