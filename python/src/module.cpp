// needle._needle: the library's entry points for Python (python/needle/__init__.py wraps
// them). Arrays are float64 numpy arrays, one row per sample; units are the library's (m, s,
// rad). Errors: a broken precondition or invalid input is ValueError with the library's
// message (std::invalid_argument, IoError, a plan or option that fails its Validate());
// expected failures (no path, timeout) are values (Plan.status). Planning, verification and
// flight release the GIL; every call builds its own map and workspace, so calls from
// several threads share no mutable state.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "needle/core/flatness.hpp"
#include "needle/flight/closed_loop.hpp"
#include "needle/io/planner_config.hpp"
#include "needle/io/point_cloud_io.hpp"
#include "needle/io/scenario_file.hpp"
#include "needle/io/trajectory_file.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace py = pybind11;

namespace needle::python {
namespace {

// A problem as Python holds it: the world, the vehicle and a scenario file's planner section.
struct Problem {
  Scenario scenario;
  bool ground_truth_from_cloud = false;  // a bare cloud: the verifier uses its voxels
  BodyShape body;
  VehicleLimits limits;
  std::string planner_yaml;
  std::string file;  // the scenario file, if any
};

struct Plan {
  PlanResult result;
  BodyShape body;
  VehicleLimits limits;
};

using Array = py::array_t<double>;

// An (n, columns) array (columns 0: an (n,) array) filled row by row by `row(i, out)`.
template <class Row>
Array Rows(std::size_t n, std::size_t columns, Row row) {
  const auto rows = static_cast<py::ssize_t>(n);
  Array out = columns == 0 ? Array({rows}) : Array({rows, static_cast<py::ssize_t>(columns)});
  double* data = out.mutable_data();
  for (std::size_t i = 0; i < n; ++i) row(i, data + i * std::max<std::size_t>(columns, 1));
  return out;
}

void Put(const Eigen::Vector3d& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

// w, x, y, z.
void Put(const Eigen::Quaterniond& q, double* out) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

Array PointsArray(const std::vector<Eigen::Vector3d>& points) {
  return Rows(points.size(), 3, [&](std::size_t i, double* out) { Put(points[i], out); });
}

std::vector<Eigen::Vector3d> PointsFromArray(const Eigen::Ref<const Eigen::MatrixX3d>& points) {
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) out[static_cast<std::size_t>(i)] = points.row(i).transpose();
  return out;
}

GroundTruth VerifierGroundTruth(const Problem& problem) {
  if (problem.ground_truth_from_cloud) {
    return GroundTruthFromCloud(problem.scenario.cloud, problem.scenario.resolution_m);
  }
  return problem.scenario.ground_truth;
}

Problem GeneratedProblem(const std::string& name, const ScenarioParameters& parameters) {
  if (auto m = parameters.Validate(); !m.empty()) throw std::invalid_argument(m);
  Problem problem;
  problem.scenario = GenerateScenario(name, parameters);
  return problem;
}

Problem FileProblem(const std::string& path) {
  const ScenarioSpec spec = LoadScenarioFile(path);
  Problem problem;
  problem.scenario = MaterialiseScenario(spec);
  problem.ground_truth_from_cloud = std::holds_alternative<CloudSource>(spec.source);
  problem.body = spec.body;
  problem.limits = spec.limits;
  problem.planner_yaml = spec.planner_yaml;
  problem.file = spec.file;
  return problem;
}

Problem CloudProblem(const std::string& path, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                     double resolution_m, const std::optional<Eigen::Matrix<double, 2, 3>>& bounds) {
  ScenarioSpec spec;
  spec.name = path;
  CloudSource cloud;
  cloud.path = path;
  cloud.resolution_m = resolution_m;
  if (bounds) cloud.bounds = Eigen::AlignedBox3d(bounds->row(0).transpose(), bounds->row(1).transpose());
  spec.source = cloud;
  spec.start = start;
  spec.goal = goal;
  Problem problem;
  problem.scenario = MaterialiseScenario(spec);
  problem.ground_truth_from_cloud = true;
  return problem;
}

// The trajectory sampled at `times` (s, clamped to [0, duration]): flat outputs and the
// attitude, thrust and body rates of the vehicle model (core/flatness.hpp).
py::dict Sample(const Trajectory& trajectory, const std::vector<double>& times) {
  if (trajectory.empty()) throw std::invalid_argument("the trajectory is empty");
  const std::size_t n = times.size();
  std::vector<State> states(n);
  std::vector<FlatState> flat(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(times[i])) throw std::invalid_argument("times: every time must be finite");
    states[i] = trajectory.StateAt(times[i]);
    flat[i] = ComputeFlatState({states[i].acceleration, states[i].jerk, states[i].yaw, states[i].yaw_rate});
  }
  py::dict out;
  out["t"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = times[i]; });
  out["p"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(states[i].position, o); });
  out["v"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(states[i].velocity, o); });
  out["a"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(states[i].acceleration, o); });
  out["j"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(states[i].jerk, o); });
  out["yaw"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = states[i].yaw; });
  out["yaw_rate"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = states[i].yaw_rate; });
  out["q"] = Rows(n, 4, [&](std::size_t i, double* o) { Put(Eigen::Quaterniond(flat[i].rotation), o); });
  out["omega"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(flat[i].body_rates, o); });
  out["thrust"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = flat[i].thrust_acc; });
  py::array_t<bool> singular({static_cast<py::ssize_t>(n)});
  for (std::size_t i = 0; i < n; ++i) singular.mutable_at(i) = flat[i].status != FlatnessStatus::kOk;
  out["singular"] = singular;
  return out;
}

std::vector<double> UniformTimes(const Trajectory& trajectory, double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("dt: must be finite and > 0");
  if (trajectory.empty()) throw std::invalid_argument("the trajectory is empty");
  const double duration = trajectory.duration();
  const auto steps = static_cast<std::size_t>(std::floor(duration / dt));
  std::vector<double> times;
  times.reserve(steps + 2);
  for (std::size_t k = 0; k <= steps; ++k) times.push_back(static_cast<double>(k) * dt);
  if (duration - times.back() > 1e-12) times.push_back(duration);
  return times;
}

py::dict FlightLog(const FlightResult& flight) {
  const auto& log = flight.log;
  const std::size_t n = log.size();
  py::dict out;
  out["t"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = log[i].time_s; });
  out["reference_p"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].reference_position_m, o); });
  out["reference_v"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].reference_velocity_mps, o); });
  out["reference_a"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].reference_acceleration_mps2, o); });
  out["reference_yaw"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = log[i].reference_yaw_rad; });
  out["p"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].position_m, o); });
  out["v"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].velocity_mps, o); });
  out["a"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].acceleration_mps2, o); });
  out["q"] = Rows(n, 4, [&](std::size_t i, double* o) { Put(log[i].attitude, o); });
  out["omega"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].body_rates_radps, o); });
  out["thrust_command"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = log[i].thrust_command_mps2; });
  out["rate_command"] = Rows(n, 3, [&](std::size_t i, double* o) { Put(log[i].rate_command_radps, o); });
  out["solve_us"] = Rows(n, 0, [&](std::size_t i, double* o) { *o = log[i].solve_us; });
  return out;
}

BodyShape BodyFrom(const Eigen::Ref<const Eigen::MatrixX3d>& body) {
  try {
    if (body.rows() == 1) return BodyShape::Cuboid(body(0, 0), body(0, 1), body(0, 2));
    return BodyShape(PointsFromArray(body));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("body: ") + e.what());
  }
}

}  // namespace
}  // namespace needle::python

PYBIND11_MODULE(_needle, m) {
  using namespace needle;
  using namespace needle::python;
  m.doc() = "needle: whole-body quadrotor planning (C++ library bindings)";
  py::register_exception<IoError>(m, "IoError", PyExc_ValueError);

  py::class_<VehicleLimits>(m, "VehicleLimits")
      .def(py::init<>())
      .def_readwrite("max_velocity_mps", &VehicleLimits::max_velocity_mps)
      .def_readwrite("max_acceleration_mps2", &VehicleLimits::max_acceleration_mps2)
      .def_readwrite("max_jerk_mps3", &VehicleLimits::max_jerk_mps3)
      .def_readwrite("min_thrust_acc_mps2", &VehicleLimits::min_thrust_acc_mps2)
      .def_readwrite("max_thrust_acc_mps2", &VehicleLimits::max_thrust_acc_mps2)
      .def_readwrite("max_tilt_rad", &VehicleLimits::max_tilt_rad)
      .def_readwrite("max_body_rate_radps", &VehicleLimits::max_body_rate_radps)
      .def_readwrite("max_yaw_rate_radps", &VehicleLimits::max_yaw_rate_radps)
      .def("validate", &VehicleLimits::Validate, "Empty when valid, else the field and the broken constraint.");

  py::class_<BodyShape>(m, "BodyShape")
      .def(py::init<>())
      .def_static("from_array", &BodyFrom, py::arg("body"),
                  "A (1, 3) array of cuboid half-lengths dx, dy, dz (m), or (n, 3) convex-hull vertices.")
      .def_property_readonly("vertices", [](const BodyShape& b) { return PointsArray(b.vertices()); })
      .def_property_readonly("bounding_radius_m", &BodyShape::bounding_radius);

  py::class_<Problem>(m, "Scenario")
      .def_property_readonly("name", [](const Problem& p) { return p.scenario.name; })
      .def_property_readonly("bounds",
                             [](const Problem& p) {
                               Eigen::Matrix<double, 2, 3> b;
                               b.row(0) = p.scenario.bounds.min().transpose();
                               b.row(1) = p.scenario.bounds.max().transpose();
                               return b;
                             })
      .def_property_readonly("resolution_m", [](const Problem& p) { return p.scenario.resolution_m; })
      .def_property_readonly("cloud", [](const Problem& p) { return PointsArray(p.scenario.cloud); })
      .def_property("start", [](const Problem& p) { return p.scenario.start; },
                    [](Problem& p, const Eigen::Vector3d& v) { p.scenario.start = v; })
      .def_property("goal", [](const Problem& p) { return p.scenario.goal; },
                    [](Problem& p, const Eigen::Vector3d& v) { p.scenario.goal = v; })
      .def_readwrite("body", &Problem::body)
      .def_readwrite("limits", &Problem::limits)
      .def_readonly("planner_yaml", &Problem::planner_yaml)
      .def_property_readonly("has_ground_truth", [](const Problem& p) { return !p.scenario.ground_truth.empty(); });

  m.def("names", &ScenarioNames, "The built-in scenarios.");
  m.def(
      "load_trajectory",
      [](const std::string& path) {
        TrajectoryFile file = ReadTrajectoryFile(path);
        return py::make_tuple(std::move(file.trajectory), file.start_yaw_rad);
      },
      py::arg("path"), "A needle trajectory file: (Trajectory, start_yaw_rad).");
  m.def(
      "generate",
      [](const std::string& name, std::uint64_t seed, double resolution_m, int forest_obstacles, double gap_width_m,
         double window_angle_deg) {
        ScenarioParameters parameters;
        parameters.seed = seed;
        parameters.resolution_m = resolution_m;
        parameters.forest_obstacles = forest_obstacles;
        parameters.gap_width_m = gap_width_m;
        parameters.window_angle_deg = window_angle_deg;
        return GeneratedProblem(name, parameters);
      },
      py::arg("name"), py::arg("seed") = ScenarioParameters{}.seed,
      py::arg("resolution_m") = ScenarioParameters{}.resolution_m,
      py::arg("forest_obstacles") = ScenarioParameters{}.forest_obstacles,
      py::arg("gap_width_m") = ScenarioParameters{}.gap_width_m,
      py::arg("window_angle_deg") = ScenarioParameters{}.window_angle_deg);
  m.def("load_scenario", &FileProblem, py::arg("path"), "A scenario .yaml file (io/scenario_file.hpp).");
  m.def("load_cloud", &CloudProblem, py::arg("path"), py::arg("start"), py::arg("goal"),
        py::arg("resolution_m") = CloudSource::kDefaultResolutionM, py::arg("bounds") = std::nullopt,
        "A .pcd or .ply cloud; bounds (2, 3) [min; max], default the cloud's box grown to hold start and goal.");

  py::class_<PolynomialSegment>(m, "Segment")
      .def_property_readonly("coefficients", &PolynomialSegment::coefficients,
                             "(3, degree + 1): column k is the t^k coefficient, local time")
      .def_property_readonly("duration_s", &PolynomialSegment::duration)
      .def_property_readonly("type", [](const PolynomialSegment& s) { return std::string(ToString(s.type())); })
      .def_property_readonly("yaw_coefficients", &PolynomialSegment::yaw);

  py::class_<Trajectory>(m, "Trajectory")
      .def_property_readonly("duration_s", &Trajectory::duration)
      .def_property_readonly("segments", &Trajectory::segments)
      .def("__len__", &Trajectory::size)
      .def("jerk_cost", &Trajectory::JerkCost)
      .def("sample_at", &Sample, py::arg("times"))
      .def(
          "save", [](const Trajectory& t, const std::string& path, double start_yaw_rad) {
            WriteTrajectoryFile(path, t, start_yaw_rad);
          },
          py::arg("path"), py::arg("start_yaw_rad") = 0.0, "A needle trajectory file (JSON).")
      .def(
          "sample", [](const Trajectory& t, double dt) { return Sample(t, UniformTimes(t, dt)); },
          py::arg("dt") = 0.01);

  py::class_<Plan>(m, "Plan")
      .def_property_readonly("status", [](const Plan& p) { return std::string(ToString(p.result.status)); })
      .def_property_readonly("ok", [](const Plan& p) { return p.result.status == Status::kSuccess; })
      .def_property_readonly("message", [](const Plan& p) { return p.result.message; })
      .def_property_readonly("method", [](const Plan& p) { return std::string(ToString(p.result.method)); })
      .def_property_readonly("trajectory", [](const Plan& p) { return p.result.trajectory; })
      .def_property_readonly("start_yaw_rad", [](const Plan& p) { return p.result.start_yaw_rad; })
      .def_property_readonly("body", [](const Plan& p) { return p.body; })
      .def_property_readonly("limits", [](const Plan& p) { return p.limits; })
      .def_property_readonly("timing_ms", [](const Plan& p) {
        const auto& t = p.result.timing;
        py::dict d;
        d["guide"] = t.guide_ms;
        d["corridor"] = t.corridor_ms;
        d["search"] = t.search_ms;
        d["passage"] = t.passage_ms;
        d["refine"] = t.refine_ms;
        d["smooth"] = t.smooth_ms;
        d["total"] = t.total_ms;
        return d;
      });

  m.def(
      "plan",
      [](const Problem& problem, const std::string& method, const std::string& options_yaml, const BodyShape& body,
         const VehicleLimits& limits) {
        const auto parsed = ParsePlannerMethod(method);
        if (!parsed) throw std::invalid_argument("method: '" + method + "' is not one of needle, base-a, base-b");
        // The method's defaults, the scenario file's planner section, then the caller's.
        PlannerOptions options = PlannerOptions::ForMethod(*parsed);
        if (!problem.planner_yaml.empty()) ApplyPlannerConfig(problem.planner_yaml, problem.file, &options);
        ApplyPlannerConfig(options_yaml, "options", &options);
        if (auto msg = options.Validate(); !msg.empty()) throw std::invalid_argument(msg);
        if (auto msg = limits.Validate(); !msg.empty()) throw std::invalid_argument("limits." + msg);
        Plan plan{PlanResult{}, body, limits};
        {
          py::gil_scoped_release release;
          const Scenario& s = problem.scenario;
          const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, body);
          State start, goal;
          start.position = s.start;
          goal.position = s.goal;
          plan.result = PlanTrajectory(map, start, goal, body, limits, options);
        }
        if (plan.result.status == Status::kInvalidInput) throw std::invalid_argument(plan.result.message);
        return plan;
      },
      py::arg("problem"), py::arg("method"), py::arg("options_yaml"), py::arg("body"), py::arg("limits"));

  py::class_<VerifyResult>(m, "Verification")
      .def_property_readonly("ok", &VerifyResult::ok)
      .def_property_readonly("flyable", &VerifyResult::flyable)
      .def_readonly("message", &VerifyResult::message)
      .def_readonly("collision_free", &VerifyResult::collision_free)
      .def_readonly("min_clearance_m", &VerifyResult::min_clearance_m)
      .def_readonly("min_clearance_time_s", &VerifyResult::min_clearance_time_s)
      .def_readonly("first_collision_time_s", &VerifyResult::first_collision_time_s)
      .def_readonly("limits_ok", &VerifyResult::limits_ok)
      .def_readonly("continuous", &VerifyResult::continuous)
      .def_readonly("discontinuity", &VerifyResult::discontinuity)
      .def_readonly("starts_at_rest", &VerifyResult::starts_at_rest)
      .def_readonly("ends_at_rest", &VerifyResult::ends_at_rest)
      .def_readonly("max_speed_mps", &VerifyResult::max_speed_mps)
      .def_readonly("max_acc_mps2", &VerifyResult::max_acc_mps2)
      .def_readonly("max_jerk_mps3", &VerifyResult::max_jerk_mps3)
      .def_readonly("max_tilt_rad", &VerifyResult::max_tilt_rad)
      .def_readonly("max_body_rate_radps", &VerifyResult::max_body_rate_radps)
      .def_readonly("max_yaw_rate_radps", &VerifyResult::max_yaw_rate_radps)
      .def_readonly("samples", &VerifyResult::samples);

  m.def(
      "verify",
      [](const Trajectory& trajectory, const Problem& problem, const BodyShape& body, const VehicleLimits& limits,
         double start_yaw_rad) {
        if (trajectory.empty()) throw std::invalid_argument("trajectory: empty");
        VerifyOptions options;
        options.limits = limits;
        options.yaw_fallback_rad = start_yaw_rad;
        VerifyResult result;
        {
          py::gil_scoped_release release;
          result = VerifyTrajectory(trajectory, body, VerifierGroundTruth(problem), options);
        }
        if (result.status == Status::kInvalidInput) throw std::invalid_argument(result.message);
        return result;
      },
      py::arg("trajectory"), py::arg("problem"), py::arg("body"), py::arg("limits"), py::arg("start_yaw_rad"));

  py::class_<FlightResult>(m, "Flight")
      .def_property_readonly("status", [](const FlightResult& f) { return std::string(ToString(f.status)); })
      .def_readonly("message", &FlightResult::message)
      .def_property_readonly("contact_free", &FlightResult::contact_free)
      .def_readonly("contact_count", &FlightResult::contact_count)
      .def_readonly("max_penetration_m", &FlightResult::max_penetration_m)
      .def_property_readonly("position_rmse_m", [](const FlightResult& f) { return f.tracking.position_rmse_m; })
      .def_property_readonly("position_max_m", [](const FlightResult& f) { return f.tracking.position_max_m; })
      .def_property_readonly("final_position_error_m",
                             [](const FlightResult& f) { return f.tracking.final_position_error_m; })
      .def_readonly("simulated_s", &FlightResult::simulated_s)
      .def_readonly("wall_s", &FlightResult::wall_s)
      .def_property_readonly("log", &FlightLog, "The control steps as arrays (FlightSample's fields).");

  m.def(
      "fly",
      [](const Problem& problem, const Trajectory& trajectory, double start_yaw_rad, const BodyShape& body,
         double control_rate_hz, double settle_s, std::uint64_t random_seed, bool disturbance_observer) {
        ScenarioFlightOptions options;
        options.vehicle.body_half_extents_m = body.half_extents();  // the hull MuJoCo collides
        options.flight.control_rate_hz = control_rate_hz;
        options.flight.settle_s = settle_s;
        options.random_seed = random_seed;
        if (!disturbance_observer) options.flight.disturbance_observer_time_constant_s = 0.0;
        if (auto msg = options.Validate(); !msg.empty()) throw std::invalid_argument(msg);
        if (trajectory.empty()) throw std::invalid_argument("trajectory: empty");
        FlightResult result;
        {
          py::gil_scoped_release release;
          result = FlyScenario(problem.scenario, trajectory, start_yaw_rad, options);
        }
        if (result.status == Status::kInvalidInput) throw std::invalid_argument(result.message);
        return result;
      },
      py::arg("problem"), py::arg("trajectory"), py::arg("start_yaw_rad"), py::arg("body"),
      py::arg("control_rate_hz") = FlightOptions{}.control_rate_hz, py::arg("settle_s") = FlightOptions{}.settle_s,
      py::arg("random_seed") = ScenarioFlightOptions{}.random_seed, py::arg("disturbance_observer") = true);
}
