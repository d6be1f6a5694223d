#include "passage/crossing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "needle/control/dense_qp.hpp"
#include "needle/core/flatness.hpp"

namespace needle::passage_detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Variables: p_m (3), v_m (3), s (the room, m).
constexpr int kVariables = 7;
// Weights of the QP's cost: the room dominates up to its target, then the velocity nearest
// the search's; the position term only makes the Hessian definite.
constexpr double kRoomWeight = 1.0e4;
constexpr double kVelocityWeight = 1.0;
constexpr double kPositionWeight = 1.0e-3;
// The height of the crossing is pulled towards its reference (passage.cpp: where the motion
// before and after it needs least vertical turning) more firmly than the other axes.
constexpr double kHeightWeight = 10.0;

// Support of the rotated body along n: max over its vertices of n^T R q.
double Support(const Eigen::Vector3d& n, const Eigen::Matrix3d& R, const BodyShape& body) {
  double h = -kInf;
  for (const auto& q : body.vertices()) h = std::max(h, n.dot(R * q));
  return h;
}

// max over t in [lo, hi] of c0 + c1 t + c2 t^2.
double QuadraticMax(double c0, double c1, double c2, double lo, double hi) {
  auto f = [&](double t) { return c0 + (c1 + c2 * t) * t; };
  double best = std::max(f(lo), f(hi));
  if (c2 < 0.0) {
    const double t = -c1 / (2.0 * c2);
    if (t > lo && t < hi) best = std::max(best, f(t));
  }
  return best;
}

}  // namespace

Eigen::Vector3d Crossing::StartPosition() const {
  const double h = 0.5 * duration_s;
  return mid_position - h * mid_velocity + 0.5 * h * h * acceleration;
}
Eigen::Vector3d Crossing::StartVelocity() const { return mid_velocity - 0.5 * duration_s * acceleration; }
Eigen::Vector3d Crossing::EndPosition() const {
  const double h = 0.5 * duration_s;
  return mid_position + h * mid_velocity + 0.5 * h * h * acceleration;
}
Eigen::Vector3d Crossing::EndVelocity() const { return mid_velocity + 0.5 * duration_s * acceleration; }

PolynomialSegment Crossing::Segment(std::size_t corridor_index) const {
  Eigen::Matrix3Xd c(3, 3);
  c.col(0) = StartPosition();
  c.col(1) = StartVelocity();
  c.col(2) = 0.5 * acceleration;
  PolynomialSegment segment(c, duration_s, SegmentType::kAttitudeAware, corridor_index);
  segment.set_yaw(Eigen::Vector4d(yaw_rad, 0.0, 0.0, 0.0));
  return segment;
}

double CrossingRoom(const Crossing& crossing, const Eigen::Matrix3d& rotation, const BodyShape& body,
                    const HPolytope& polytope) {
  const double h = 0.5 * crossing.duration_s;
  double worst = -kInf;
  for (Eigen::Index f = 0; f < polytope.A().rows(); ++f) {
    const Eigen::Vector3d n = polytope.A().row(f).transpose();
    const double value = QuadraticMax(n.dot(crossing.mid_position) + Support(n, rotation, body) - polytope.b()(f),
                                      n.dot(crossing.mid_velocity), 0.5 * n.dot(crossing.acceleration), -h, h);
    worst = std::max(worst, value);
  }
  return -worst;
}

std::optional<std::pair<double, double>> ExtentAlong(const HPolytope& polytope, double clearance_m,
                                                     const Eigen::Vector3d& direction) {
  // Two LPs as QPs with a vanishing quadratic term (the region is bounded).
  constexpr double kRegularisation = 1e-9;
  const Eigen::MatrixXd H = kRegularisation * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::MatrixXd rows = polytope.A();
  DenseQpSolver solver(H, rows, Eigen::VectorXd::Constant(rows.rows(), DenseQpSolver::kHardRow));
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(rows.rows(), -kInf);
  const Eigen::VectorXd upper = polytope.b().array() - clearance_m;
  const Eigen::VectorXd free_lo = Eigen::VectorXd::Constant(3, -kInf), free_hi = Eigen::VectorXd::Constant(3, kInf);
  const DenseQpSolution& hi = solver.Solve(-direction, free_lo, free_hi, lower, upper);
  if (hi.status != DenseQpStatus::kSolved) return std::nullopt;
  const double max_value = direction.dot(hi.x);
  const DenseQpSolution& lo = solver.Solve(direction, free_lo, free_hi, lower, upper);
  if (lo.status != DenseQpStatus::kSolved) return std::nullopt;
  return std::make_pair(direction.dot(lo.x), max_value);
}

double RecoveryDrop(double speed_mps, double vertical_acceleration_mps2, double recovery_acceleration_mps2,
                    double jerk_mps3) {
  const double ramp = (std::abs(vertical_acceleration_mps2) + recovery_acceleration_mps2) / jerk_mps3;
  return speed_mps * ramp + speed_mps * speed_mps / (2.0 * recovery_acceleration_mps2);
}

struct CrossingDesigner::Impl {
  const HPolytope& passage;
  const HPolytope& entry;
  const HPolytope& exit;
  double entry_clearance_m;
  double duration_s;
  std::vector<double> sample_times;
  std::unique_ptr<DenseQpSolver> solver;
  Eigen::VectorXd row_lower, row_upper, gradient, x_lower, x_upper;
};

CrossingDesigner::CrossingDesigner(const HPolytope& passage, const HPolytope& entry, const HPolytope& exit,
                                   double entry_clearance_m, double duration_s, int face_samples)
    : impl_(new Impl{passage, entry, exit, entry_clearance_m, duration_s, {}, nullptr, {}, {}, {}, {}, {}}) {
  const double h = 0.5 * duration_s;
  for (int k = 0; k <= face_samples; ++k) impl_->sample_times.push_back(-h + duration_s * k / face_samples);
  const Eigen::Index m_passage = passage.A().rows() * static_cast<Eigen::Index>(impl_->sample_times.size());
  const Eigen::Index rows = m_passage + entry.A().rows() + exit.A().rows();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(rows, kVariables);
  Eigen::Index r = 0;
  // n^T p_m + t n^T v_m + s <= b - h_f - t^2 n^T a / 2 - (concavity allowance)
  for (Eigen::Index f = 0; f < passage.A().rows(); ++f) {
    for (double t : impl_->sample_times) {
      C.block<1, 3>(r, 0) = passage.A().row(f);
      C.block<1, 3>(r, 3) = t * passage.A().row(f);
      C(r, 6) = 1.0;
      ++r;
    }
  }
  // Ends: n^T (p_m -+ h v_m) <= b - clearance - h^2 n^T a / 2.
  for (Eigen::Index f = 0; f < entry.A().rows(); ++f, ++r) {
    C.block<1, 3>(r, 0) = entry.A().row(f);
    C.block<1, 3>(r, 3) = -h * entry.A().row(f);
  }
  for (Eigen::Index f = 0; f < exit.A().rows(); ++f, ++r) {
    C.block<1, 3>(r, 0) = exit.A().row(f);
    C.block<1, 3>(r, 3) = h * exit.A().row(f);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kVariables, kVariables);
  H.diagonal() << kPositionWeight, kPositionWeight, kHeightWeight, kVelocityWeight, kVelocityWeight,
      kVelocityWeight, kRoomWeight;
  impl_->solver = std::make_unique<DenseQpSolver>(H, C, Eigen::VectorXd::Constant(rows, DenseQpSolver::kHardRow));
  impl_->row_lower = Eigen::VectorXd::Constant(rows, -kInf);
  impl_->row_upper.resize(rows);
  impl_->gradient.resize(kVariables);
  impl_->x_lower.resize(kVariables);
  impl_->x_upper.resize(kVariables);
}

CrossingDesigner::~CrossingDesigner() = default;

std::optional<Crossing> CrossingDesigner::Design(const Eigen::Vector3d& acceleration, double yaw_rad,
                                                 const BodyShape& body, const Eigen::Vector3d& reference_position,
                                                 const Eigen::Vector3d& reference_velocity, double max_speed_mps,
                                                 double target_margin_m, double min_margin_m,
                                                 double recovery_drop_m) {
  Impl& d = *impl_;
  const std::optional<Eigen::Matrix3d> R = AttitudeFromFlatOutput(acceleration, yaw_rad);
  if (!R) return std::nullopt;
  const double h = 0.5 * d.duration_s;
  const double sample_step = d.duration_s / static_cast<double>(d.sample_times.size() - 1);
  Eigen::Index r = 0;
  for (Eigen::Index f = 0; f < d.passage.A().rows(); ++f) {
    const Eigen::Vector3d n = d.passage.A().row(f).transpose();
    const double support = Support(n, *R, body);
    const double curvature = n.dot(acceleration);
    // A concave face row can exceed its chord between samples by |g''| dt^2 / 8.
    const double allowance = std::max(0.0, -curvature) * sample_step * sample_step / 8.0;
    for (double t : d.sample_times) {
      d.row_upper(r++) = d.passage.b()(f) - support - 0.5 * t * t * curvature - allowance;
    }
  }
  // The ends keep the recovery room below (a_z < 0) or above (a_z > 0) them.
  const double side = acceleration.z() < 0.0 ? -1.0 : 1.0;
  auto room = [&](const HPolytope& P, Eigen::Index f) {
    return d.entry_clearance_m + recovery_drop_m * std::max(0.0, side * P.A()(f, 2));
  };
  for (Eigen::Index f = 0; f < d.entry.A().rows(); ++f) {
    d.row_upper(r++) = d.entry.b()(f) - room(d.entry, f) - 0.5 * h * h * d.entry.A().row(f).dot(acceleration);
  }
  for (Eigen::Index f = 0; f < d.exit.A().rows(); ++f) {
    d.row_upper(r++) = d.exit.b()(f) - room(d.exit, f) - 0.5 * h * h * d.exit.A().row(f).dot(acceleration);
  }
  // Cost 1/2 x^T H x + g^T x with targets: g = -H x_target.
  d.gradient << -kPositionWeight * reference_position.x(), -kPositionWeight * reference_position.y(),
      -kHeightWeight * reference_position.z(), -kVelocityWeight * reference_velocity,
      -kRoomWeight * target_margin_m;
  // |v_m -+ h a| <= max speed per axis; 0 <= s <= target.
  for (int axis = 0; axis < 3; ++axis) {
    const double slack = max_speed_mps - h * std::abs(acceleration(axis));
    if (slack < 0.0) return std::nullopt;
    d.x_lower(axis) = -kInf;
    d.x_upper(axis) = kInf;
    d.x_lower(3 + axis) = -slack;
    d.x_upper(3 + axis) = slack;
  }
  d.x_lower(6) = 0.0;
  d.x_upper(6) = target_margin_m;
  const DenseQpSolution& solution = d.solver->Solve(d.gradient, d.x_lower, d.x_upper, d.row_lower, d.row_upper);
  if (solution.status != DenseQpStatus::kSolved) return std::nullopt;
  Crossing crossing;
  crossing.acceleration = acceleration;
  crossing.mid_position = solution.x.head<3>();
  crossing.mid_velocity = solution.x.segment<3>(3);
  crossing.duration_s = d.duration_s;
  crossing.yaw_rad = yaw_rad;
  // The exact certificate: the passage's faces over the whole crossing, and both ends.
  crossing.margin_m = CrossingRoom(crossing, *R, body, d.passage);
  if (!(crossing.margin_m >= min_margin_m)) return std::nullopt;
  auto inside = [&](const HPolytope& P, const Eigen::Vector3d& x) {
    return ((P.A() * x - P.b()).array() + d.entry_clearance_m <= 1e-9).all();
  };
  if (!inside(d.entry, crossing.StartPosition()) || !inside(d.exit, crossing.EndPosition())) return std::nullopt;
  return crossing;
}

}  // namespace needle::passage_detail
