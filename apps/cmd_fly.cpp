// `needle fly`: plan (or load, or take the sec. 5.3 waypoint reference), verify, then fly the
// trajectory closed loop (DF-MPC + MuJoCo simulator) and report the tracking.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "cli_common.hpp"
#include "needle/explore/explore.hpp"
#include "needle/flight/closed_loop.hpp"
#include "needle/flight/waypoint_trajectory.hpp"
#include "needle/sim/vehicle_params.hpp"
#include "needle/viz/html_report.hpp"
#include "needle/viz/svg_plot.hpp"

namespace needle::cli {
namespace {

constexpr double kUsPerMs = 1e3;

struct FlyArgs {
  ProblemArgs problem;
  PlannerArgs planner;
  bool json = false;
  std::string trajectory_in;
  std::string reference;  // "", "plan" or "aggressive"
  std::string log_path;
  std::string html_out;
  std::string vehicle_path;
  double rate_hz = 100.0;
  double settle_s = 2.0;
  double observer_time_constant_s = FlightOptions{}.disturbance_observer_time_constant_s;
  std::string observer_reference = "prediction";
  double mpc_step_s = FlightOptions{}.mpc.step_s;
  int mpc_horizon_steps = FlightOptions{}.mpc.horizon_steps;
  double wind_gust_mps = 0.0;
  std::string wind_mean;
  bool noise = false;
  std::uint64_t sim_seed = 1;
  // Unknown environment (explore.hpp): sense, map and replan in flight.
  bool unknown = false;
  ExploreOptions explore;
};

// Where the reference came from, as a PlanResult so that PlanSummary applies unchanged.
struct Reference {
  PlanResult plan;
  std::string source;  // "plan", "file", "waypoints"
};

Reference MakeReference(const FlyArgs& args, const Problem& problem) {
  Reference r;
  const Scenario& s = problem.scenario;
  const bool aggressive = args.reference == "aggressive" ||
                          (args.reference.empty() && args.trajectory_in.empty() && s.name == "aggressive");
  if (!args.trajectory_in.empty()) {
    if (!args.reference.empty()) throw CliError(Status::kInvalidInput, "--trajectory and --reference exclude each other");
    const TrajectoryFile file = TrajectoryFromJson(ReadTextFile(args.trajectory_in), args.trajectory_in);
    r.plan.trajectory = file.trajectory;
    r.plan.start_yaw_rad = file.start_yaw_rad;
    r.plan.status = Status::kSuccess;
    r.plan.message = "loaded " + args.trajectory_in;
    r.source = "file";
  } else if (aggressive) {
    const WaypointTrajectoryResult w = AggressiveReference();
    if (w.status != Status::kSuccess) throw CliError(w.status, "aggressive reference: " + w.message);
    r.plan.trajectory = w.trajectory;
    r.plan.status = Status::kSuccess;
    r.plan.message = "sec. 5.3 waypoint reference (minimum jerk, 11 s)";
    r.source = "waypoints";
  } else {
    const PlannerOptions options = ResolvePlannerOptions(args.planner, problem);
    PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, problem.body);
    State start, goal;
    start.position = s.start;
    goal.position = s.goal;
    r.plan = PlanTrajectory(map, start, goal, problem.body, problem.limits, options);
    r.source = "plan";
  }
  return r;
}

ScenarioFlightOptions MakeFlightOptions(const FlyArgs& args, const Problem& problem) {
  ScenarioFlightOptions o;
  if (!args.vehicle_path.empty()) {
    try {
      o.vehicle = LoadVehicleParams(args.vehicle_path);
    } catch (const std::exception& e) {
      throw CliError(Status::kInvalidInput, "--vehicle: " + std::string(e.what()));
    }
  }
  // The simulated hull is the body the trajectory was planned (and verified) for.
  o.vehicle.body_half_extents_m = problem.body.half_extents();
  if (args.noise) o.vehicle.estimate_noise = TypicalEstimateNoise();
  o.vehicle.wind.gust_std_mps = args.wind_gust_mps;
  if (!args.wind_mean.empty()) {
    const auto w = ParseNumbers(args.wind_mean, 3, "--wind-mean");
    o.vehicle.wind.mean_mps = Eigen::Vector3d(w[0], w[1], w[2]);
  }
  o.random_seed = args.sim_seed;
  o.flight.control_rate_hz = args.rate_hz;
  o.flight.settle_s = args.settle_s;
  o.flight.disturbance_observer_time_constant_s = args.observer_time_constant_s;
  o.flight.disturbance_reference = args.observer_reference == "thrust" ? DisturbanceReference::kCommandedThrust
                                                                       : DisturbanceReference::kPrediction;
  o.flight.mpc.boxes = MpcBoxes::FromLimits(problem.limits);
  o.flight.mpc.step_s = o.flight.reference.step_s = args.mpc_step_s;
  o.flight.mpc.horizon_steps = o.flight.reference.horizon_steps = args.mpc_horizon_steps;
  if (auto m = o.Validate(); !m.empty()) throw CliError(Status::kInvalidInput, m);
  return o;
}

nlohmann::json FlightJson(const FlightResult& f, const ScenarioFlightOptions& o, const std::string& source) {
  nlohmann::json j;
  j["reference_source"] = source;
  j["tracking"] = {{"position_rmse_m", f.tracking.position_rmse_m},
                   {"position_max_m", f.tracking.position_max_m},
                   {"velocity_rmse", f.tracking.velocity_rmse_mps},
                   {"velocity_max", f.tracking.velocity_max_mps},
                   {"acceleration_rmse", f.tracking.acceleration_rmse_mps2},
                   {"acceleration_max", f.tracking.acceleration_max_mps2},
                   {"final_position_error_m", f.tracking.final_position_error_m},
                   {"samples", f.tracking.samples}};
  j["mpc"] = {{"solve_us", {{"p50", f.solve_time.p50_us}, {"p99", f.solve_time.p99_us},
                            {"max", f.solve_time.max_us}, {"mean", f.solve_time.mean_us}}},
              {"slack_active_steps", f.slack_active_steps},
              {"qp_timeouts", f.qp_timeouts},
              {"rate_hz", o.flight.control_rate_hz},
              {"observer_time_constant_s", o.flight.disturbance_observer_time_constant_s},
              {"observer_reference",
               o.flight.disturbance_reference == DisturbanceReference::kCommandedThrust ? "thrust" : "prediction"},
              {"steps", f.log.size()}};
  // Over the whole log, settle time included (tracking covers the reference's duration only).
  double max_m = 0.0, max_time_s = 0.0;
  for (const FlightSample& sample : f.log) {
    const double e = (sample.position_m - sample.reference_position_m).norm();
    if (e > max_m) max_m = e, max_time_s = sample.time_s;
  }
  j["deviation"] = {{"max_m", max_m}, {"max_time_s", max_time_s}, {"final_m", f.tracking.final_position_error_m}};
  j["exit_code_judges"] = "reference verified, flown to the end without diverging, no contact (not tracking)";
  j["contacts"] = {{"count", f.contact_count},
                   {"first_time_s", f.first_contact_time_s ? nlohmann::json(*f.first_contact_time_s) : nlohmann::json(nullptr)},
                   {"max_penetration_m", f.max_penetration_m}};
  j["flight"] = {{"status", std::string(ToString(f.status))},
                 {"message", f.message},
                 {"simulated_s", f.simulated_s},
                 {"wall_s", f.wall_s},
                 {"real_time_factor", f.real_time_factor},
                 {"obstacle_geoms", f.obstacle_geoms}};
  return j;
}

void PrintHuman(const nlohmann::json& s, const FlightResult& f) {
  std::printf("reference   %s (%s), %.3f s", s["reference_source"].get<std::string>().c_str(),
              s["message"].get<std::string>().c_str(), s["duration_s"].get<double>());
  if (!s["verify"].is_null()) {
    const auto& v = s["verify"];
    std::printf(", peaks speed %.2f m/s acc %.2f m/s^2, verify %s\n", s["max_speed"].get<double>(),
                s["max_acc"].get<double>(),
                v["collision_free"].get<bool>() && v["limits_ok"].get<bool>() ? "ok" : "FAILED");
  } else {
    std::printf("\n");
  }
  const TrackingMetrics& m = f.tracking;
  std::printf("flight      %s, %.2f s simulated in %.2f s (%.0fx real time)\n", f.message.c_str(), f.simulated_s,
              f.wall_s, f.real_time_factor);
  std::printf("tracking          RMSE      max     x RMSE   y RMSE   z RMSE\n");
  const auto row = [](const char* name, double rmse, double max, const Eigen::Vector3d& axis) {
    std::printf("  %-14s %7.3f  %7.3f    %7.3f  %7.3f  %7.3f\n", name, rmse, max, axis.x(), axis.y(), axis.z());
  };
  row("p [m]", m.position_rmse_m, m.position_max_m, m.position_axis_rmse_m);
  row("v [m/s]", m.velocity_rmse_mps, m.velocity_max_mps, m.velocity_axis_rmse_mps);
  row("a [m/s^2]", m.acceleration_rmse_mps2, m.acceleration_max_mps2, m.acceleration_axis_rmse_mps2);
  std::printf("mpc         solve p50 %.1f us  p99 %.1f us  max %.1f us  slack steps %zu / %zu\n",
              f.solve_time.p50_us, f.solve_time.p99_us, f.solve_time.max_us, f.slack_active_steps, f.log.size());
  if (f.contact_count == 0) {
    std::printf("contacts    none\n");
  } else {
    std::printf("contacts    %zu, first at t = %.3f s, max penetration %.4f m\n", f.contact_count,
                f.first_contact_time_s.value_or(0.0), f.max_penetration_m);
  }
}

void WriteHtml(const FlyArgs& args, const Problem& problem, const Reference& ref, const FlightResult& f,
               const nlohmann::json& summary) {
  VizScene scene;
  scene.title = "needle fly " + problem.scenario.name;
  scene.cloud = problem.scenario.cloud;
  scene.bounds = problem.scenario.bounds;
  scene.guide_path = ref.plan.guide.path;
  for (const auto& p : ref.plan.corridor.corridor.polytopes) scene.corridors.push_back({p.polytope, p.type});
  scene.expect_corridors = !scene.corridors.empty() || !ref.plan.guide.path.empty();
  scene.trajectory = ref.plan.trajectory;
  scene.body = problem.body;
  scene.start = problem.scenario.start;
  scene.goal = problem.scenario.goal;
  scene.summary_json = JsonText(summary);
  VizFlight flight;
  TrackingLog tracking;
  std::vector<double> solve_ms;
  for (const FlightSample& s : f.log) {
    flight.times_s.push_back(s.time_s);
    flight.positions.push_back(s.position_m);
    flight.attitudes.push_back(s.attitude);
    flight.reference_positions.push_back(s.reference_position_m);
    tracking.times_s.push_back(s.time_s);
    tracking.reference_position.push_back(s.reference_position_m);
    tracking.actual_position.push_back(s.position_m);
    tracking.reference_velocity.push_back(s.reference_velocity_mps);
    tracking.actual_velocity.push_back(s.velocity_mps);
    tracking.reference_acceleration.push_back(s.reference_acceleration_mps2);
    tracking.actual_acceleration.push_back(s.acceleration_mps2);
    solve_ms.push_back(s.solve_us / kUsPerMs);
  }
  scene.flight = std::move(flight);
  const std::filesystem::path html(args.html_out);
  const std::filesystem::path stem = html.parent_path() / html.stem();
  const std::pair<std::string, SvgFigure> figures[] = {
      {stem.string() + "_tracking.svg", TrackingFigure(tracking)},
      {stem.string() + "_solve_time.svg", SolveTimeFigure(tracking.times_s, solve_ms)}};
  for (const auto& [path, figure] : figures) {
    if (figure.status != Status::kSuccess) throw CliError(figure.status, "--html figure: " + figure.message);
    scene.svg_figures.push_back(figure.svg);
    const WriteFileResult w = needle::WriteTextFile(path, figure.svg);
    if (w.status != Status::kSuccess) throw CliError(w.status, "--html: " + w.message);
    spdlog::info("wrote {}", path);
  }
  const HtmlReportResult r = WriteHtmlReport(scene, args.html_out, HtmlReportOptions{});
  if (r.status != Status::kSuccess) throw CliError(r.status, "--html: " + r.message);
  spdlog::info("wrote {}", args.html_out);
}

// The end of both kinds of `needle fly`: the log and the page, then the summary (after the
// files, so that a file that cannot be written gives the one error object instead), then the
// verdict as the exit code. The exit code judges the verifier on the reference, the flight
// reaching its end without diverging, and MuJoCo's contacts; not the tracking error, which
// the summary reports (tracking, deviation).
int FinishFly(const FlyArgs& args, const Problem& problem, const Reference& ref, const FlightResult& flight,
              const VerifyResult& verify, const nlohmann::json& summary, const std::function<void()>& print_human) {
  if (!args.log_path.empty()) {
    const WriteFlightCsvResult w = WriteFlightCsv(flight, args.log_path);
    if (w.status != Status::kSuccess) throw CliError(w.status, "--log: " + w.message);
    spdlog::info("wrote {} ({} rows)", args.log_path, w.rows);
  }
  if (!args.html_out.empty()) WriteHtml(args, problem, ref, flight, summary);
  if (args.json) {
    std::printf("%s\n", JsonText(summary).c_str());
  } else {
    print_human();
  }

  if (!verify.ok()) spdlog::warn("the reference failed the independent verifier: {}", verify.message);
  const double off_m = summary["deviation"]["final_m"].get<double>();
  if (off_m > problem.body.bounding_radius()) {
    spdlog::warn("the flight ends {:.2f} m off its reference, more than the body's bounding radius ({:.2f} m): "
                 "the verifier's verdict on the reference does not cover where the body went (the exit code "
                 "judges contacts, not tracking)",
                 off_m, problem.body.bounding_radius());
  }
  if (flight.status != Status::kSuccess) {
    spdlog::error("flight: {}", flight.message);
    return kExitUnsafe;
  }
  if (!flight.contact_free()) {
    spdlog::error("the flown body touched an obstacle {} time(s), first at t = {:.3f} s", flight.contact_count,
                  flight.first_contact_time_s.value_or(0.0));
    return kExitUnsafe;
  }
  return verify.ok() ? kExitOk : kExitUnsafe;
}

// No reference to fly: the summary, and the failure's exit code.
int ReportNoReference(const FlyArgs& args, const nlohmann::json& summary, const std::string& message, Status status) {
  if (args.json) {
    std::printf("%s\n", JsonText(summary).c_str());
  } else {
    std::printf("status      %s %s\n", summary["status"].get<std::string>().c_str(), message.c_str());
  }
  return ExitCodeFor(status);
}

nlohmann::json ExploreJson(const ExploreResult& e) {
  nlohmann::json replans = nlohmann::json::array();
  std::vector<double> plan_ms;
  for (const ReplanRecord& r : e.replans) {
    replans.push_back({{"time_s", r.time_s}, {"start_time_s", r.start_time_s}, {"status", std::string(ToString(r.status))},
                       {"message", r.message}, {"plan_ms", r.plan_ms}, {"known_points", r.known_points},
                       {"late", r.late}, {"threatened", r.threatened}});
    plan_ms.push_back(r.plan_ms);
  }
  std::sort(plan_ms.begin(), plan_ms.end());
  const double median_ms = plan_ms.empty() ? 0.0 : plan_ms[plan_ms.size() / 2];
  return {{"replans", replans},
          {"replans_attempted", e.replans.empty() ? 0 : e.replans.size() - 1},
          {"replans_succeeded", e.replans_succeeded},
          {"replans_late", e.replans_late},
          {"emergency_stops", e.emergency_stops},
          {"planning_max_velocity_mps", e.planning_max_velocity_mps},
          {"plan_ms_median", median_ms},
          {"plan_ms_max", plan_ms.empty() ? 0.0 : plan_ms.back()},
          {"known_points", e.known_points},
          {"world_points", e.world_points}};
}

// `needle fly --unknown`: the explore stage; the flown reference is verified afterwards.
int RunFlyUnknown(const FlyArgs& args, const Problem& problem, const ScenarioFlightOptions& flight) {
  if (!args.trajectory_in.empty() || !args.reference.empty()) {
    throw CliError(Status::kInvalidInput, "--unknown plans in flight: it excludes --trajectory and --reference");
  }
  if (problem.scenario.ground_truth.empty()) {
    throw CliError(Status::kInvalidInput, "--unknown needs a scenario with ground-truth geometry (not a bare --map)");
  }
  ExploreOptions options = args.explore;
  options.planner = ResolvePlannerOptions(args.planner, problem);
  options.flight = flight;
  if (auto m = options.Validate(); !m.empty()) throw CliError(Status::kInvalidInput, m);
  const ExploreResult e = FlyUnknownScenario(problem.scenario, problem.body, problem.limits, options);
  if (e.status == Status::kInvalidInput) throw CliError(e.status, "fly --unknown: " + e.message);
  nlohmann::json summary;
  summary["status"] = std::string(ToString(e.status));
  summary["message"] = e.message;
  summary["reference_source"] = "replanned";
  summary["explore"] = ExploreJson(e);
  if (e.status != Status::kSuccess && e.reference.empty()) return ReportNoReference(args, summary, e.message, e.status);
  const VerifyResult verify = VerifyPlan(problem, e.reference, e.start_yaw_rad);
  Reference ref;  // the flown reference, as a plan for PlanSummary and the page
  ref.source = "replanned";
  ref.plan.status = e.status;
  ref.plan.message = e.message;
  ref.plan.trajectory = e.reference;
  ref.plan.start_yaw_rad = e.start_yaw_rad;
  nlohmann::json plan_summary = PlanSummary(ref.plan, verify);
  plan_summary.update(summary);
  plan_summary.update(FlightJson(e.flight, flight, "replanned"));
  const auto print_human = [&] {
    const nlohmann::json& x = plan_summary["explore"];
    std::printf("explore     sensing %.1f m%s, v_max %.2f m/s per axis, replan every %.2f s (commit %.2f s): "
                "%zu of %zu replans succeeded, %zu late, %zu emergency stops; plan median %.1f ms, max %.1f ms; "
                "saw %zu of %zu voxels\n",
                options.sensing_range_m, options.occlusion ? " in line of sight" : "", e.planning_max_velocity_mps,
                options.replan_period_s, options.commit_time_s, x["replans_succeeded"].get<std::size_t>(),
                x["replans_attempted"].get<std::size_t>(), x["replans_late"].get<std::size_t>(), e.emergency_stops,
                x["plan_ms_median"].get<double>(), x["plan_ms_max"].get<double>(), e.known_points, e.world_points);
    PrintHuman(plan_summary, e.flight);
  };
  const int code = FinishFly(args, problem, ref, e.flight, verify, plan_summary, print_human);
  // Stopped short of the goal (no replan got through): a failed plan even when flown safely.
  if (code == kExitOk && e.status != Status::kSuccess) {
    spdlog::error("fly --unknown: {}", e.message);
    return ExitCodeFor(e.status);
  }
  return code;
}

int RunFly(const FlyArgs& args) {
  const Problem problem = ResolveProblem(args.problem);
  const ScenarioFlightOptions options = MakeFlightOptions(args, problem);
  if (args.unknown) return RunFlyUnknown(args, problem, options);
  const Reference ref = MakeReference(args, problem);
  if (ref.plan.status != Status::kSuccess) {
    nlohmann::json summary = PlanSummary(ref.plan, std::nullopt);
    summary["reference_source"] = ref.source;
    return ReportNoReference(args, summary, ref.plan.message, ref.plan.status);
  }
  const VerifyResult verify = VerifyPlan(problem, ref.plan.trajectory, ref.plan.start_yaw_rad);
  const FlightResult flight = FlyScenario(problem.scenario, ref.plan.trajectory, ref.plan.start_yaw_rad, options);
  if (flight.status == Status::kInvalidInput) throw CliError(flight.status, "fly: " + flight.message);

  nlohmann::json summary = PlanSummary(ref.plan, verify);
  if (ref.source != "plan") summary["method"] = ref.source;
  summary.update(FlightJson(flight, options, ref.source));
  return FinishFly(args, problem, ref, flight, verify, summary, [&] { PrintHuman(summary, flight); });
}

}  // namespace

void RegisterFlyCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<FlyArgs>();
  CLI::App* fly = app.add_subcommand(
      "fly", "Plan (or load) a trajectory and fly it closed loop: DF-MPC on a MuJoCo quadrotor simulation. "
             "Exit 0 when the reference passes the verifier and is flown to its end without contact; the "
             "tracking error is reported (tracking, deviation), not judged");
  AddProblemOptions(*fly, args->problem, "gap");
  AddPlannerOptions(*fly, args->planner);
  fly->add_flag("--json", args->json, "Print one JSON summary object on stdout");
  fly->add_option("-t,--trajectory", args->trajectory_in, "Fly this trajectory JSON instead of planning");
  fly->add_option("--reference", args->reference,
                  "plan: plan with the planner; aggressive: the sec. 5.3 waypoint reference "
                  "(default for scenario aggressive)")
      ->check(CLI::IsMember({"plan", "aggressive"}));
  fly->add_option("--log", args->log_path, "Write the state log (CSV) to this file");
  fly->add_option("--html", args->html_out, "Write the 3-D viewer page (and its .svg figures next to it)");
  fly->add_option("--vehicle", args->vehicle_path, "Vehicle YAML (e.g. vehicles/default.yaml); default: built-in");
  fly->add_option("--rate", args->rate_hz, "MPC rate (Hz); must divide the 1 kHz rate loop")->capture_default_str();
  fly->add_option("--observer", args->observer_time_constant_s,
                  "Time constant of the acceleration-disturbance observer (s); 0 = off (the paper's MPC)")
      ->capture_default_str();
  fly->add_option("--observer-reference", args->observer_reference,
                  "What the observer compares the measured acceleration with: prediction (the MPC's, absorbs the "
                  "vehicle's lag) or thrust (the commanded thrust along the flown attitude: robust to a slower vehicle)")
      ->check(CLI::IsMember({"prediction", "thrust"}))
      ->capture_default_str();
  fly->add_option("--mpc-step", args->mpc_step_s, "DF-MPC prediction step dt (s)")->capture_default_str();
  fly->add_option("--mpc-horizon", args->mpc_horizon_steps, "DF-MPC horizon N (steps)")->capture_default_str();
  fly->add_option("--settle", args->settle_s, "Hold the final state this long after the end (s)")
      ->capture_default_str();
  fly->add_option("--wind", args->wind_gust_mps, "Wind gusts: standard deviation per axis (m/s)")->capture_default_str();
  fly->add_option("--wind-mean", args->wind_mean, "Mean wind x,y,z (m/s)");
  fly->add_flag("--noise", args->noise, "Add state-estimate noise (1 cm, 3 cm/s, 0.005 rad, 0.02 rad/s, accelerometer 0.1 m/s^2)");
  fly->add_option("--sim-seed", args->sim_seed, "Seed of the estimate noise and the gusts")->capture_default_str();
  fly->add_flag("--unknown", args->unknown,
                "Unknown environment: start knowing nothing, sense with a range sensor and replan in flight");
  fly->add_option("--sensing-range", args->explore.sensing_range_m, "--unknown: sensor range (m)")
      ->capture_default_str();
  fly->add_option("--replan-period", args->explore.replan_period_s, "--unknown: time between replans (s)")
      ->capture_default_str();
  fly->add_option("--commit-time", args->explore.commit_time_s,
                  "--unknown: a replan starts from the reference this far ahead (s)")
      ->capture_default_str();
  fly->add_flag("--occlusion", args->explore.occlusion,
                "--unknown: the sensor sees only what is in line of sight (default: every voxel in range)");
  fly->add_flag("!--no-speed-cap", args->explore.cap_speed_to_sensing,
                "--unknown: plan at the full v_max, not at the speed that can stop within the sensing range");
  fly->callback([args, &exit_code] { exit_code = RunGuarded(args->json, [&] { return RunFly(*args); }); });
}

}  // namespace needle::cli
