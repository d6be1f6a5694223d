#include "needle/verify/verifier.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/contact_point.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "needle/core/flatness.hpp"
#include "needle/scenario/voxel_boxes.hpp"
#include "verify/convex_hull.hpp"
#include "verify/limit_checks.hpp"

namespace needle {
namespace {

using verify_detail::ComputeConvexHull;
using verify_detail::ConvexHull;

constexpr double kInf = std::numeric_limits<double>::infinity();
// The coarse seed pass steps this many times max_step_m; it only provides the initial
// "smallest clearance seen" that lets the fine pass take long steps far from obstacles.
constexpr double kSeedStepFactor = 16.0;
// Below this step (s) a pose jump is accepted as a discontinuity (both sides checked).
constexpr double kMinTimeStep_s = 1e-7;
// Step shrink per rejected trial, bounded so a discontinuity is bracketed in few trials.
constexpr double kShrinkSafety = 0.9;
constexpr double kMinShrink = 0.05;
// Any coefficient-derived bound of a trajectory's values beyond this is not a physical
// trajectory (it would overflow the sampler's arithmetic).
constexpr double kMaxTrajectoryMagnitude = 1e9;
// Rates below this (m/s of body-point speed) are treated as this, to bound the first
// trial step of a body at rest.
constexpr double kMinPointSpeed_mps = 1e-3;
// The broadphase prunes boxes whose AABB distance exceeds the running minimum; once a
// penetration is found the running minimum is held at this, so other overlapping
// primitives are still examined for a deeper penetration.
constexpr double kOverlapPruneDistance_m = 1e-12;

// ---------------------------------------------------------------------------------------
// Vehicle pose from the flat outputs (core/flatness.hpp, paper sec. 2.1).
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double speed = 0.0;      // |v|, m/s
  double body_rate = 0.0;  // |omega|, rad/s
  double thrust = 0.0;     // c = |a + g e3|, m/s^2
  double yaw = 0.0;        // rad
  bool singular = false;   // flatness had no attitude; rotation held from the last pose
};

class PoseModel {
 public:
  explicit PoseModel(const VerifyOptions& options) : options_(options) {}

  Pose At(const PolynomialSegment& segment, double t, const Eigen::Matrix3d& fallback_rotation) const {
    Pose pose;
    pose.position = segment.Evaluate(t, 0);
    const Eigen::Vector3d v = segment.Evaluate(t, 1);
    const Eigen::Vector3d a = segment.Evaluate(t, 2);
    FlatOutput flat;
    flat.acceleration = a;
    flat.jerk = segment.Evaluate(t, 3);
    if (segment.yaw()) {
      flat.yaw = segment.Yaw(t);
      flat.yaw_rate = segment.Yaw(t, 1);
    } else if (options_.yaw_follows_heading) {
      const HeadingYaw yaw =
          YawFollowingHeading(v, a, options_.yaw_fallback_rad, options_.heading_min_speed_mps);
      flat.yaw = yaw.yaw;
      flat.yaw_rate = yaw.yaw_rate;
    } else {
      flat.yaw = options_.yaw_fallback_rad;
    }
    const FlatState state = ComputeFlatState(flat);
    pose.speed = v.norm();
    pose.yaw = flat.yaw;
    if (state.status == FlatnessStatus::kOk) {
      pose.rotation = state.rotation;
      pose.body_rate = state.body_rates.norm();
      pose.thrust = state.thrust_acc;
    } else {
      pose.rotation = fallback_rotation;
      pose.singular = true;
    }
    return pose;
  }

 private:
  const VerifyOptions& options_;
};

// An upper bound of |psi'| over [t0, t1] of a segment: exact for the cubic yaw it carries;
// for the heading model |a| / |v_xy| with |v_xy| bounded below over the step (infinite where
// the heading may switch to its fallback).
double YawRateBound(const PolynomialSegment& segment, double t0, double t1, double max_acc,
                    const VerifyOptions& options) {
  if (segment.yaw()) {
    double best = std::max(std::abs(segment.Yaw(t0, 1)), std::abs(segment.Yaw(t1, 1)));
    const double curvature = segment.Yaw(0.0, 3);
    if (curvature != 0.0) {
      const double t = -segment.Yaw(0.0, 2) / curvature;
      if (t > t0 && t < t1) best = std::max(best, std::abs(segment.Yaw(t, 1)));
    }
    return best;
  }
  if (!options.yaw_follows_heading) return 0.0;
  const double s0 = segment.Evaluate(t0, 1).head<2>().norm(), s1 = segment.Evaluate(t1, 1).head<2>().norm();
  const double low = 0.5 * (s0 + s1 - max_acc * (t1 - t0)), high = 0.5 * (s0 + s1 + max_acc * (t1 - t0));
  if (high < options.heading_min_speed_mps) return 0.0;  // the fallback yaw throughout
  return low >= options.heading_min_speed_mps ? max_acc / low : kInf;  // inf: it may switch
}

// The rigorous bound of |omega| over a step between poses a and b (verifier.hpp).
double BodyRateBound(const Pose& a, const Pose& b, double h, double max_jerk, double yaw_rate) {
  // Where flatness has no attitude the last one is held (it does not turn); the step into or
  // out of such a stretch is held to the vertex displacement between its poses instead.
  if (a.singular || b.singular) return 0.0;
  if (!std::isfinite(yaw_rate)) return kInf;
  const double thrust_low = 0.5 * (a.thrust + b.thrust - max_jerk * h);
  if (!(thrust_low > 0.0)) return kInf;
  const double tilt_rate = max_jerk / thrust_low;
  auto heading_dot = [](const Pose& p) {
    return std::abs(Eigen::Vector3d(std::cos(p.yaw), std::sin(p.yaw), 0.0).dot(p.rotation.col(2)));
  };
  const double s = std::max(heading_dot(a), heading_dot(b)) + 0.5 * (tilt_rate + yaw_rate) * h;
  if (!(s < 1.0)) return kInf;
  return tilt_rate + (yaw_rate + s * tilt_rate) / std::sqrt(1.0 - s * s);
}

// ---------------------------------------------------------------------------------------
// FCL world: the ground-truth primitives in a dynamic AABB tree.
struct ObstacleInfo {
  ObstacleRef ref;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // cylinder: (r, r, height / 2)
};

// Distance from a point to the primitive (0 inside): with the body's bounding radius,
// a cheap lower bound on the body's clearance that skips most GJK calls.
double PointDistance(const ObstacleInfo& o, const Eigen::Vector3d& x) {
  const Eigen::Vector3d q = o.rotation.transpose() * (x - o.center);
  if (o.ref.kind == ObstacleRef::Kind::kBox) {
    return (q.cwiseAbs() - o.half_extents).cwiseMax(0.0).norm();
  }
  const double radial = std::max(q.head<2>().norm() - o.half_extents.x(), 0.0);
  const double axial = std::max(std::abs(q.z()) - o.half_extents.z(), 0.0);
  return std::hypot(radial, axial);
}

// The body as a collision object whose world AABB is the exact box of its rotated
// vertices, not FCL's sphere-based bound for rotated objects: far fewer broadphase hits.
class BodyObject : public fcl::CollisionObjectd {
 public:
  BodyObject(const std::shared_ptr<fcl::Convexd>& convex, std::vector<Eigen::Vector3d> vertices)
      : fcl::CollisionObjectd(convex), convex_(convex), vertices_(std::move(vertices)) {
    setUserData(nullptr);  // FCL leaves it uninitialised
  }

  void SetPose(const Pose& pose) {
    setTransform(pose.rotation, pose.position);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf);
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-kInf);
    for (const auto& v : vertices_) {
      const Eigen::Vector3d w = pose.rotation * v + pose.position;
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    aabb.min_ = lo;
    aabb.max_ = hi;
  }
  const fcl::Convexd& convex() const { return *convex_; }
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }

 private:
  std::shared_ptr<fcl::Convexd> convex_;
  std::vector<Eigen::Vector3d> vertices_;
};

struct Clearance {
  double distance = kInf;
  std::optional<ObstacleRef> obstacle;
};

struct QueryContext {
  const BodyObject* body = nullptr;
  Eigen::Vector3d body_center = Eigen::Vector3d::Zero();
  double body_radius = 0.0;
  const fcl::detail::GJKSolver_indep<double>* solver = nullptr;
  std::vector<fcl::ContactPointd> contacts;  // reused between queries
  Clearance best;
};

// Separation distance and penetration depth both from FCL's own GJK/EPA
// (GJKSolver_indep). libccd is not used: with FCL 0.7 + libccd 2.1 its GJK distance
// overestimates between face-aligned boxes beyond about one box size (measured here:
// 1.54 m for a true 1.15 m; FCL issue #508), which would break conservative advancement,
// and its EPA can assert or loop forever near touching contact (FCL issues #578, #493).
// The indep EPA has an iteration cap; it is exact for shallow penetrations and can
// understate deep ones (measured: 0.39 m for a true 0.55 m), which never hides a collision.
template <typename Shape>
double SignedDistance(QueryContext& ctx, const fcl::CollisionObjectd& obstacle) {
  const auto& shape = static_cast<const Shape&>(*obstacle.collisionGeometry());
  const fcl::Convexd& body = ctx.body->convex();
  double d = kInf;
  Eigen::Vector3d p1, p2;
  const bool separated = ctx.solver->shapeDistance(body, ctx.body->getTransform(), shape,
                                                   obstacle.getTransform(), &d, &p1, &p2);
  if (separated && d >= 0.0) return d;
  ctx.contacts.clear();
  ctx.solver->shapeIntersect(body, ctx.body->getTransform(), shape, obstacle.getTransform(),
                             &ctx.contacts);
  double depth = 0.0;  // touching, or EPA without an answer: still a collision
  for (const auto& contact : ctx.contacts) {
    if (std::isfinite(contact.penetration_depth)) {
      depth = std::max(depth, std::abs(contact.penetration_depth));
    }
  }
  return -depth;
}

bool DistanceCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
  auto& ctx = *static_cast<QueryContext*>(data);
  const fcl::CollisionObjectd* obstacle = o1 == ctx.body ? o2 : o1;
  const auto& info = *static_cast<const ObstacleInfo*>(obstacle->getUserData());
  const double lower_bound = PointDistance(info, ctx.body_center) - ctx.body_radius;
  if (lower_bound >= ctx.best.distance) return false;
  const double d = info.ref.kind == ObstacleRef::Kind::kBox
                       ? SignedDistance<fcl::Boxd>(ctx, *obstacle)
                       : SignedDistance<fcl::Cylinderd>(ctx, *obstacle);
  if (d < ctx.best.distance) {
    ctx.best.distance = d;
    ctx.best.obstacle = info.ref;
  }
  dist = std::max(ctx.best.distance, kOverlapPruneDistance_m);
  return false;  // keep searching: a deeper penetration may follow
}

class FclWorld {
 public:
  explicit FclWorld(const GroundTruth& truth) {
    infos_.reserve(truth.boxes.size() + truth.cylinders.size());
    objects_.reserve(infos_.capacity());
    // Voxel maps have thousands of equal boxes: share one geometry per size.
    std::map<std::array<double, 3>, std::shared_ptr<fcl::Boxd>> box_shapes;
    for (std::size_t i = 0; i < truth.boxes.size(); ++i) {
      const GroundTruthBox& b = truth.boxes[i];
      const Eigen::Vector3d size = 2.0 * b.half_extents;
      auto& shape = box_shapes[{size.x(), size.y(), size.z()}];
      if (!shape) shape = std::make_shared<fcl::Boxd>(size);
      infos_.push_back({{ObstacleRef::Kind::kBox, i}, b.rotation, b.center, b.half_extents});
      objects_.emplace_back(shape, b.rotation, b.center);
    }
    for (std::size_t i = 0; i < truth.cylinders.size(); ++i) {
      const GroundTruthCylinder& c = truth.cylinders[i];
      // FCL's cylinder is centred on its origin, axis along its z.
      const Eigen::Vector3d center(c.center_xy.x(), c.center_xy.y(), c.base_z + 0.5 * c.height);
      auto shape = std::make_shared<fcl::Cylinderd>(c.radius, c.height);
      infos_.push_back({{ObstacleRef::Kind::kCylinder, i},
                        Eigen::Matrix3d::Identity(),
                        center,
                        Eigen::Vector3d(c.radius, c.radius, 0.5 * c.height)});
      objects_.emplace_back(shape, Eigen::Matrix3d::Identity(), center);
    }
    std::vector<fcl::CollisionObjectd*> raw;
    raw.reserve(objects_.size());
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      objects_[i].setUserData(&infos_[i]);
      raw.push_back(&objects_[i]);
    }
    manager_.registerObjects(raw);
    manager_.setup();
  }

  Clearance Query(BodyObject& body, const Pose& pose, double body_radius) {
    body.SetPose(pose);
    QueryContext ctx;
    ctx.body = &body;
    ctx.body_center = pose.position;
    ctx.body_radius = body_radius;
    ctx.solver = &solver_;
    manager_.distance(&body, &ctx, DistanceCallback);
    return ctx.best;
  }

 private:
  std::vector<ObstacleInfo> infos_;
  // Contiguous (one allocation for 1e5 voxels); reserved up front, so the pointers the
  // broadphase holds stay valid.
  std::vector<fcl::CollisionObjectd> objects_;
  fcl::DynamicAABBTreeCollisionManagerd manager_;
  fcl::detail::GJKSolver_indep<double> solver_;
};

// ---------------------------------------------------------------------------------------
// Sampling with the motion bound and conservative advancement (header comment).
class ClearanceSampler {
 public:
  ClearanceSampler(const Trajectory& trajectory, const std::vector<double>& segment_max_acc,
                   const std::vector<double>& segment_max_jerk, BodyObject& body, double body_radius,
                   FclWorld& world, const VerifyOptions& options, VerifyResult& result)
      : trajectory_(trajectory),
        segment_max_acc_(segment_max_acc),
        segment_max_jerk_(segment_max_jerk),
        body_(body),
        body_radius_(body_radius),
        world_(world),
        options_(options),
        poses_(options),
        result_(result) {}

  // One pass over the whole trajectory with minimum step `step_m`. Returns false when
  // the sample cap was hit.
  bool Run(double step_m, bool count_sweeps) {
    Eigen::Matrix3d last_rotation = Eigen::Matrix3d::Identity();
    std::optional<Pose> previous_end;
    for (std::size_t s = 0; s < trajectory_.size(); ++s) {
      const PolynomialSegment& segment = trajectory_.segment(s);
      const double start = trajectory_.StartTime(s);
      const double T = segment.duration();
      const double max_acc = segment_max_acc_[s];
      const double max_jerk = segment_max_jerk_[s];
      double t = 0.0;
      Pose pose = poses_.At(segment, t, last_rotation);
      // A pose jump at the junction: sweep the shortest rotation (and the straight line
      // between the positions) so that the flip itself is checked.
      if (options_.sweep_attitude_jumps && previous_end && VertexDisplacement(*previous_end, pose) > step_m) {
        if (count_sweeps) ++result_.swept_junctions;
        if (!Sweep(*previous_end, pose, start, step_m)) return false;
      }
      while (true) {
        if (result_.samples >= options_.max_samples) return false;
        Record(start + t, pose);
        if (t >= T) break;
        const double target = std::max(step_m, last_distance_ - std::max(smallest_, 0.0));
        const double point_speed =
            std::max(pose.speed + body_radius_ * pose.body_rate, kMinPointSpeed_mps);
        double h = std::min(target / point_speed, T - t);
        while (true) {
          const double t1 = (t + h >= T) ? T : t + h;
          h = t1 - t;
          const Pose next = poses_.At(segment, t1, pose.rotation);
          const double speed_bound = 0.5 * (pose.speed + next.speed + max_acc * h);
          const double rate_bound =
              BodyRateBound(pose, next, h, max_jerk, YawRateBound(segment, t, t1, max_acc, options_));
          const double motion = h * (speed_bound + body_radius_ * rate_bound);
          const double jump = VertexDisplacement(pose, next);
          if (motion <= target && jump <= target) {
            t = t1;
            pose = next;
            break;
          }
          if (h <= kMinTimeStep_s) {
            // No bound at this scale (a jump of the yaw model, or a thrust singularity, which
            // the limits report): both sides are checked.
            ++result_.attitude_discontinuities;
            t = t1;
            pose = next;
            break;
          }
          const double worst = std::max({motion, jump, target});
          const double ratio = std::isfinite(worst) ? target / worst : 0.0;
          h *= std::clamp(kShrinkSafety * ratio, kMinShrink, kShrinkSafety);
        }
      }
      last_rotation = pose.rotation;
      previous_end = pose;
    }
    return true;
  }

 private:
  double VertexDisplacement(const Pose& a, const Pose& b) const {
    double worst = 0.0;
    for (const auto& v : body_.vertices()) {
      const Eigen::Vector3d d = (a.rotation - b.rotation) * v + (a.position - b.position);
      worst = std::max(worst, d.norm());
    }
    return worst;
  }

  // Poses from a to b along the shortest rotation, each within step_m of vertex motion.
  bool Sweep(const Pose& a, const Pose& b, double time, double step_m) {
    const Eigen::Quaterniond qa(a.rotation), qb(b.rotation);
    const int steps = std::max(1, static_cast<int>(std::ceil(VertexDisplacement(a, b) / step_m)));
    for (int k = 1; k < steps; ++k) {
      if (result_.samples >= options_.max_samples) return false;
      const double f = static_cast<double>(k) / steps;
      Pose mid = a;
      mid.rotation = qa.slerp(f, qb).toRotationMatrix();
      mid.position = (1.0 - f) * a.position + f * b.position;
      Record(time, mid);
    }
    return true;
  }

  void Record(double time, const Pose& pose) {
    const Clearance c = world_.Query(body_, pose, body_radius_);
    ++result_.samples;
    if (pose.singular) ++result_.singular_attitude_samples;
    last_distance_ = c.distance;
    smallest_ = std::min(smallest_, c.distance);
    if (c.distance < result_.min_clearance_m) {
      result_.min_clearance_m = c.distance;
      result_.min_clearance_time_s = time;
      result_.min_clearance_position = pose.position;
      result_.min_clearance_obstacle = c.obstacle;
    }
    if (c.distance <= 0.0) {
      result_.collision_free = false;
      if (!result_.first_collision_time_s || time < *result_.first_collision_time_s) {
        result_.first_collision_time_s = time;
      }
    }
  }

  const Trajectory& trajectory_;
  const std::vector<double>& segment_max_acc_;
  const std::vector<double>& segment_max_jerk_;
  BodyObject& body_;
  double body_radius_;
  FclWorld& world_;
  const VerifyOptions& options_;
  PoseModel poses_;
  VerifyResult& result_;
  double last_distance_ = kInf;
  double smallest_ = kInf;  // smallest clearance seen, kept across passes
};

bool FiniteNonNegative(double x) { return std::isfinite(x) && x >= 0.0; }
bool FinitePositive(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

std::string VerifyOptions::Validate() const {
  if (!FinitePositive(max_step_m)) return "max_step_m must be finite and > 0";
  if (!std::isfinite(min_clearance_required_m)) return "min_clearance_required_m must be finite";
  if (check_limits) {
    const std::string limits_message = limits.Validate();
    if (!limits_message.empty()) return "limits." + limits_message;
  }
  if (!FiniteNonNegative(limit_tolerance)) return "limit_tolerance must be finite and >= 0";
  if (!std::isfinite(yaw_fallback_rad)) return "yaw_fallback_rad must be finite";
  if (!FinitePositive(heading_min_speed_mps)) return "heading_min_speed_mps must be finite and > 0";
  if (max_violations_per_quantity < 1) return "max_violations_per_quantity must be >= 1";
  if (max_samples < 1) return "max_samples must be >= 1";
  if (!FinitePositive(continuity_tolerance)) return "continuity_tolerance must be finite and > 0";
  if (!FinitePositive(rate_sample_step_s)) return "rate_sample_step_s must be finite and > 0";
  return {};
}

VerifyResult VerifyTrajectory(const Trajectory& trajectory, const BodyShape& body,
                              const GroundTruth& ground_truth, const VerifyOptions& options) {
  if (trajectory.empty()) throw std::invalid_argument("VerifyTrajectory: empty trajectory");
  const auto start_clock = std::chrono::steady_clock::now();
  VerifyResult result;
  auto finish = [&]() {
    result.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                               start_clock)
                         .count();
    return result;
  };
  const std::string invalid = options.Validate();
  if (!invalid.empty()) {
    result.status = Status::kInvalidInput;
    result.message = "VerifyOptions." + invalid;
    return finish();
  }

  // The trajectory must be one the vehicle model can evaluate: finite and of a physical size
  // everywhere (a bound of every derivative from the coefficients), and its yaw given on every
  // segment or on none.
  std::size_t with_yaw = 0;
  for (std::size_t s = 0; s < trajectory.size(); ++s) {
    const PolynomialSegment& segment = trajectory.segment(s);
    double magnitude = 0.0, power = 1.0;
    for (int k = 0; k <= segment.degree(); ++k) {
      magnitude += segment.coefficients().col(k).cwiseAbs().maxCoeff() * power * (k + 1) * (k + 1) * (k + 1);
      power *= std::max(1.0, segment.duration());
    }
    if (!(magnitude <= kMaxTrajectoryMagnitude)) {
      result.status = Status::kInvalidInput;
      result.message = "segment " + std::to_string(s) + ": its coefficients and duration give values beyond " +
                       std::to_string(kMaxTrajectoryMagnitude) + " (not a physical trajectory)";
      return finish();
    }
    with_yaw += segment.yaw().has_value();
  }
  if (with_yaw != 0 && with_yaw != trajectory.size()) {
    result.status = Status::kInvalidInput;
    result.message = "the yaw is given on " + std::to_string(with_yaw) + " of " + std::to_string(trajectory.size()) +
                     " segments: give it on every segment or on none";
    return finish();
  }
  result.yaw_given = with_yaw > 0;

  // Limits, exact per segment; the per-segment max |a| and |j| also bound the sampler's steps.
  std::vector<double> segment_max_acc, segment_max_jerk;
  segment_max_acc.reserve(trajectory.size());
  segment_max_jerk.reserve(trajectory.size());
  std::vector<LimitViolation> all_violations;
  result.min_thrust_acc_mps2 = kInf;
  for (std::size_t s = 0; s < trajectory.size(); ++s) {
    const PolynomialSegment& segment = trajectory.segment(s);
    const auto e = verify_detail::ComputeSegmentExtremes(segment);
    segment_max_acc.push_back(e.max_acc_norm);
    segment_max_jerk.push_back(e.max_jerk_norm);
    result.max_speed_mps = std::max(result.max_speed_mps, e.max_speed);
    result.max_acc_mps2 = std::max(result.max_acc_mps2, e.max_acc_norm);
    result.max_jerk_mps3 = std::max(result.max_jerk_mps3, e.max_jerk_norm);
    result.max_tilt_rad = std::max(result.max_tilt_rad, e.max_tilt);
    result.min_thrust_acc_mps2 = std::min(result.min_thrust_acc_mps2, e.min_thrust);
    result.max_thrust_acc_mps2 = std::max(result.max_thrust_acc_mps2, e.max_thrust);
    if (options.check_limits) {
      verify_detail::AppendViolations(e, trajectory.StartTime(s), options.limits,
                                      options.limit_tolerance, all_violations);
    }
    if (segment.yaw()) {
      const double T = segment.duration();
      double yaw_rate = YawRateBound(segment, 0.0, T, 0.0, options);  // exact for the cubic
      result.max_yaw_rate_radps = std::max(result.max_yaw_rate_radps, yaw_rate);
      if (options.check_limits && yaw_rate > options.limits.max_yaw_rate_radps * (1.0 + options.limit_tolerance)) {
        all_violations.push_back({"yaw_rate", trajectory.StartTime(s), yaw_rate, options.limits.max_yaw_rate_radps});
      }
    }
  }
  // Continuity at the junctions (verifier.hpp).
  auto gap = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).cwiseAbs().maxCoeff(); };
  const char* names[3] = {"position", "velocity", "acceleration"};
  for (std::size_t s = 0; s + 1 < trajectory.size(); ++s) {
    const PolynomialSegment& before = trajectory.segment(s);
    const PolynomialSegment& after = trajectory.segment(s + 1);
    const double T = before.duration();
    const double jump = (after.Evaluate(0.0, 2) - before.Evaluate(T, 2)).norm();
    if (jump > result.max_acceleration_jump_mps2) {
      result.max_acceleration_jump_mps2 = jump;
      result.max_acceleration_jump_time_s = trajectory.StartTime(s + 1);
    }
    if (!result.continuous) {
      for (int d = 0; d <= 1; ++d) {
        if (gap(before.Evaluate(T, d), after.Evaluate(0.0, d)) > options.continuity_tolerance) {
          result.motion_continuous = false;
        }
      }
      continue;
    }
    std::ostringstream where;
    for (int d = 0; d <= 2 && where.str().empty(); ++d) {
      const double g = gap(before.Evaluate(T, d), after.Evaluate(0.0, d));
      if (g > options.continuity_tolerance) {
        where << names[d] << " jumps by " << g << " at t = " << trajectory.StartTime(s + 1) << " s (segments " << s
              << ", " << s + 1 << ")";
      }
    }
    if (where.str().empty() && result.yaw_given) {
      const double g0 = std::abs(after.Yaw(0.0) - before.Yaw(T)), g1 = std::abs(after.Yaw(0.0, 1) - before.Yaw(T, 1));
      if (g0 > options.continuity_tolerance || g1 > options.continuity_tolerance) {
        where << (g0 > options.continuity_tolerance ? "yaw" : "yaw rate") << " jumps by " << std::max(g0, g1)
              << " at t = " << trajectory.StartTime(s + 1) << " s (segments " << s << ", " << s + 1 << ")";
      }
    }
    if (!where.str().empty()) {
      result.continuous = false;
      result.discontinuity = where.str();
    }
    for (int d = 0; d <= 1; ++d) {
      if (gap(before.Evaluate(T, d), after.Evaluate(0.0, d)) > options.continuity_tolerance) {
        result.motion_continuous = false;
      }
    }
  }
  {
    const PolynomialSegment& first = trajectory.segment(0);
    const PolynomialSegment& last = trajectory.segment(trajectory.size() - 1);
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    result.starts_at_rest = gap(first.Evaluate(0.0, 1), zero) <= options.continuity_tolerance &&
                            gap(first.Evaluate(0.0, 2), zero) <= options.continuity_tolerance;
    result.ends_at_rest = gap(last.Evaluate(last.duration(), 1), zero) <= options.continuity_tolerance &&
                          gap(last.Evaluate(last.duration(), 2), zero) <= options.continuity_tolerance;
  }
  // Body rate and attitude change, sampled (not polynomial).
  {
    const PoseModel poses(options);
    const double duration = trajectory.duration();
    const int steps = std::max(1, static_cast<int>(std::ceil(duration / options.rate_sample_step_s)));
    constexpr double kAttitudeWindow_s = 0.01;
    Eigen::Matrix3d held = Eigen::Matrix3d::Identity();
    double worst_rate = 0.0, worst_rate_time = 0.0;
    for (int k = 0; k <= steps; ++k) {
      const double t = duration * k / steps;
      const Trajectory::Location at = trajectory.Locate(t);
      const Pose pose = poses.At(trajectory.segment(at.segment_index), at.local_time, held);
      const Trajectory::Location later = trajectory.Locate(std::min(duration, t + kAttitudeWindow_s));
      const Pose ahead = poses.At(trajectory.segment(later.segment_index), later.local_time, pose.rotation);
      held = pose.rotation;
      if (pose.body_rate > worst_rate) {
        worst_rate = pose.body_rate;
        worst_rate_time = t;
      }
      const double cosine = std::clamp(0.5 * ((pose.rotation.transpose() * ahead.rotation).trace() - 1.0), -1.0, 1.0);
      result.max_attitude_change_per_10ms_rad = std::max(result.max_attitude_change_per_10ms_rad, std::acos(cosine));
    }
    // At a junction the attitude can jump within no time at all.
    for (std::size_t s = 0; s + 1 < trajectory.size(); ++s) {
      const PolynomialSegment& before = trajectory.segment(s);
      const Pose a = poses.At(before, before.duration(), held);
      const Pose b = poses.At(trajectory.segment(s + 1), 0.0, a.rotation);
      const double cosine = std::clamp(0.5 * ((a.rotation.transpose() * b.rotation).trace() - 1.0), -1.0, 1.0);
      result.max_attitude_change_per_10ms_rad = std::max(result.max_attitude_change_per_10ms_rad, std::acos(cosine));
    }
    result.max_body_rate_radps = worst_rate;
    // Judged only for a trajectory that carries its yaw: the heading model's rate is unbounded
    // near rest, and such a trajectory is a stage's output, not a plan to fly.
    if (options.check_limits && result.yaw_given &&
        worst_rate > options.limits.max_body_rate_radps * (1.0 + options.limit_tolerance)) {
      all_violations.push_back({"body_rate", worst_rate_time, worst_rate, options.limits.max_body_rate_radps});
    }
  }
  std::map<std::string, std::size_t> per_quantity;
  for (const auto& v : all_violations) {
    if (per_quantity[v.quantity]++ < options.max_violations_per_quantity) {
      result.violations.push_back(v);
    }
  }
  result.limits_ok = all_violations.empty();

  // Collision and clearance.
  result.min_clearance_m = kInf;
  if (!ground_truth.empty()) {
    const ConvexHull hull = ComputeConvexHull(body.vertices());
    auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(hull.vertices);
    auto faces = std::make_shared<std::vector<int>>();
    for (const auto& face : hull.faces) {
      faces->push_back(static_cast<int>(face.size()));
      faces->insert(faces->end(), face.begin(), face.end());
    }
    auto convex = std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.faces.size()), faces);
    BodyObject body_object(convex, hull.vertices);
    FclWorld world(ground_truth);
    ClearanceSampler sampler(trajectory, segment_max_acc, segment_max_jerk, body_object, body.bounding_radius(),
                             world, options, result);
    const bool complete = sampler.Run(kSeedStepFactor * options.max_step_m, /*count_sweeps=*/false) &&
                          sampler.Run(options.max_step_m, /*count_sweeps=*/true);
    if (!complete) {
      result.status = Status::kInvalidInput;
      result.message = "VerifyTrajectory: more than max_samples collision samples needed";
      return finish();
    }
  }
  result.clearance_ok = result.min_clearance_m >= options.min_clearance_required_m;

  if (!result.collision_free) {
    result.message = "collision at t = " + std::to_string(*result.first_collision_time_s) + " s";
  } else if (!result.motion_continuous) {
    result.message = "not continuous: " + result.discontinuity;
  } else if (!result.clearance_ok) {
    result.message = "clearance " + std::to_string(result.min_clearance_m) + " m below required " +
                     std::to_string(options.min_clearance_required_m) + " m";
  } else if (!result.limits_ok) {
    result.message = "limit violated: " + all_violations.front().quantity;
  } else if (!result.continuous) {
    result.message = "safe, not flyable: " + result.discontinuity;
  } else {
    result.message = "ok";
  }
  return finish();
}

GroundTruth GroundTruthFromCloud(const std::vector<Eigen::Vector3d>& points, double resolution_m) {
  if (!FinitePositive(resolution_m)) {
    throw std::invalid_argument("GroundTruthFromCloud: resolution_m must be finite and > 0");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw std::invalid_argument("GroundTruthFromCloud: non-finite point");
    if ((points[i].array().abs() > kMaxVoxelCoordinateM).any()) {
      // FCL squares coordinates: far beyond this its distances overflow (and crash).
      throw std::invalid_argument("GroundTruthFromCloud: point " + std::to_string(i) +
                                  " has a coordinate beyond +-1e9 m");
    }
  }
  // One box per run of voxels, not per point: the union is the same, FCL's tree far smaller.
  GroundTruth truth;
  truth.boxes = MergeVoxels(points, resolution_m).boxes;
  return truth;
}

}  // namespace needle
