#include "needle/verify/verifier.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/contact_point.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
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
    if (options_.yaw_follows_heading) {
      const HeadingYaw yaw =
          YawFollowingHeading(v, a, options_.yaw_fallback_rad, options_.heading_min_speed_mps);
      flat.yaw = yaw.yaw;
      flat.yaw_rate = yaw.yaw_rate;
    } else {
      flat.yaw = options_.yaw_fallback_rad;
    }
    const FlatState state = ComputeFlatState(flat);
    pose.speed = v.norm();
    if (state.status == FlatnessStatus::kOk) {
      pose.rotation = state.rotation;
      pose.body_rate = state.body_rates.norm();
    } else {
      pose.rotation = fallback_rotation;
      pose.singular = true;
    }
    return pose;
  }

 private:
  const VerifyOptions& options_;
};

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
                   BodyObject& body, double body_radius, FclWorld& world,
                   const VerifyOptions& options, VerifyResult& result)
      : trajectory_(trajectory),
        segment_max_acc_(segment_max_acc),
        body_(body),
        body_radius_(body_radius),
        world_(world),
        options_(options),
        poses_(options),
        result_(result) {}

  // One pass over the whole trajectory with minimum step `step_m`. Returns false when
  // the sample cap was hit.
  bool Run(double step_m) {
    Eigen::Matrix3d last_rotation = Eigen::Matrix3d::Identity();
    for (std::size_t s = 0; s < trajectory_.size(); ++s) {
      const PolynomialSegment& segment = trajectory_.segment(s);
      const double start = trajectory_.StartTime(s);
      const double T = segment.duration();
      const double max_acc = segment_max_acc_[s];
      double t = 0.0;
      Pose pose = poses_.At(segment, t, last_rotation);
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
          const Pose mid = poses_.At(segment, t + 0.5 * h, pose.rotation);
          const double speed_bound = 0.5 * (pose.speed + next.speed + max_acc * h);
          const double rate_bound = std::max({pose.body_rate, mid.body_rate, next.body_rate});
          const double motion = h * (speed_bound + body_radius_ * rate_bound);
          const double jump = VertexDisplacement(pose, next);
          if (motion <= target && jump <= target) {
            t = t1;
            pose = next;
            break;
          }
          if (h <= kMinTimeStep_s) {
            ++result_.attitude_discontinuities;
            t = t1;
            pose = next;
            break;
          }
          const double ratio = target / std::max({motion, jump, target});
          h *= std::clamp(kShrinkSafety * ratio, kMinShrink, kShrinkSafety);
        }
      }
      last_rotation = pose.rotation;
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

  // Limits, exact per segment; the per-segment max |a| also bounds the sampler's steps.
  std::vector<double> segment_max_acc;
  segment_max_acc.reserve(trajectory.size());
  std::vector<LimitViolation> all_violations;
  result.min_thrust_acc_mps2 = kInf;
  for (std::size_t s = 0; s < trajectory.size(); ++s) {
    const auto e = verify_detail::ComputeSegmentExtremes(trajectory.segment(s));
    segment_max_acc.push_back(e.max_acc_norm);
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
  }
  for (std::size_t s = 0; s + 1 < trajectory.size(); ++s) {
    const PolynomialSegment& before = trajectory.segment(s);
    const double jump = (trajectory.segment(s + 1).Evaluate(0.0, 2) -
                         before.Evaluate(before.duration(), 2)).norm();
    if (jump > result.max_acceleration_jump_mps2) {
      result.max_acceleration_jump_mps2 = jump;
      result.max_acceleration_jump_time_s = trajectory.StartTime(s + 1);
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
    ClearanceSampler sampler(trajectory, segment_max_acc, body_object, body.bounding_radius(), world,
                             options, result);
    const bool complete = sampler.Run(kSeedStepFactor * options.max_step_m) &&
                          sampler.Run(options.max_step_m);
    if (!complete) {
      result.status = Status::kInvalidInput;
      result.message = "VerifyTrajectory: more than max_samples collision samples needed";
      return finish();
    }
  }
  result.clearance_ok = result.min_clearance_m >= options.min_clearance_required_m;

  if (!result.collision_free) {
    result.message = "collision at t = " + std::to_string(*result.first_collision_time_s) + " s";
  } else if (!result.clearance_ok) {
    result.message = "clearance " + std::to_string(result.min_clearance_m) + " m below required " +
                     std::to_string(options.min_clearance_required_m) + " m";
  } else if (!result.limits_ok) {
    result.message = "limit violated: " + all_violations.front().quantity;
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
