// `needle plan` and `needle corridor`.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>

#include "cli_common.hpp"
#include "needle/viz/html_report.hpp"

namespace needle::cli {
namespace {

struct PlanArgs {
  ProblemArgs problem;
  PlannerArgs planner;
  bool json = false;
  std::string trajectory_out;
  std::string html_out;
};

nlohmann::json CorridorJson(const Corridor& corridor) {
  nlohmann::json polytopes = nlohmann::json::array();
  for (const auto& p : corridor.polytopes) {
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index i = 0; i < p.polytope.num_faces(); ++i) {
      rows.push_back({p.polytope.A()(i, 0), p.polytope.A()(i, 1), p.polytope.A()(i, 2), p.polytope.b()(i)});
    }
    polytopes.push_back({{"type", std::string(ToString(p.type))},
                         {"seed_begin", {p.seed_begin.x(), p.seed_begin.y(), p.seed_begin.z()}},
                         {"seed_end", {p.seed_end.x(), p.seed_end.y(), p.seed_end.z()}},
                         {"halfspaces_Ab", rows}});
  }
  return polytopes;
}

void WriteHtml(const std::string& path, const std::string& title, const Problem& problem, const PlanResult& plan,
               const nlohmann::json& summary) {
  VizScene scene;
  scene.title = title;
  scene.cloud = problem.scenario.cloud;
  scene.bounds = problem.scenario.bounds;
  scene.guide_path = plan.guide.path;
  for (const auto& p : plan.corridor.corridor.polytopes) scene.corridors.push_back({p.polytope, p.type});
  scene.expect_corridors = plan.method != PlannerMethod::kBaseA;  // Base-A has none by design
  scene.trajectory = plan.trajectory;
  scene.body = problem.body;
  scene.start = problem.scenario.start;
  scene.goal = problem.scenario.goal;
  scene.summary_json = JsonText(summary);
  const HtmlReportResult r = WriteHtmlReport(scene, path, HtmlReportOptions{});
  if (r.status != Status::kSuccess) throw CliError(r.status, "--html: " + r.message);
  spdlog::info("wrote {}", path);
}

void PrintHuman(const nlohmann::json& s) {
  std::printf("status      %s %s\n", s["status"].get<std::string>().c_str(), s["message"].get<std::string>().c_str());
  std::printf("method      %s\n", s["method"].get<std::string>().c_str());
  const auto& t = s["timing_ms"];
  std::printf("time (ms)   guide %.2f  corridor %.2f  search %.2f  refine %.2f  total %.2f\n",
              t["guide"].get<double>(), t["corridor"].get<double>(), t["search"].get<double>(),
              t["refine"].get<double>(), t["total"].get<double>());
  std::printf("corridors   pos %zu  att %zu\n", s["corridors"]["pos"].get<std::size_t>(),
              s["corridors"]["att"].get<std::size_t>());
  std::printf("segments    pos %zu  att %zu\n", s["segments"]["pos"].get<std::size_t>(),
              s["segments"]["att"].get<std::size_t>());
  std::printf("nodes       %zu expanded\n", s["nodes_expanded"].get<std::size_t>());
  std::printf("trajectory  %.3f s, jerk cost %.1f m^2/s^5\n", s["duration_s"].get<double>(), s["jerk_cost"].get<double>());
  if (!s["verify"].is_null()) {
    std::printf("peaks       speed %.2f m/s  acc %.2f m/s^2  jerk %.1f m/s^3  tilt %.1f deg\n",
                s["max_speed"].get<double>(), s["max_acc"].get<double>(), s["max_jerk"].get<double>(),
                s["max_tilt_deg"].get<double>());
    const auto& v = s["verify"];
    std::printf("verify      collision_free %s  min clearance %s m  limits_ok %s\n",
                v["collision_free"].get<bool>() ? "yes" : "NO",
                v["min_clearance_m"].is_null() ? "inf" : fmt::format("{:.3f}", v["min_clearance_m"].get<double>()).c_str(),
                v["limits_ok"].get<bool>() ? "yes" : "NO");
  }
}

int RunPlan(const PlanArgs& args) {
  const Problem problem = ResolveProblem(args.problem);
  const PlannerOptions options = ResolvePlannerOptions(args.planner, problem);
  const Scenario& s = problem.scenario;
  PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, problem.body);
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  const PlanResult plan = PlanTrajectory(map, start, goal, problem.body, problem.limits, options);
  std::optional<VerifyResult> verify;
  if (plan.status == Status::kSuccess) verify = VerifyPlan(problem, plan.trajectory, plan.start_yaw_rad);
  const nlohmann::json summary = PlanSummary(plan, verify);
  // The files first: a file that cannot be written is the error summary, the only object on
  // stdout, not a second one after the plan's.
  if (!args.trajectory_out.empty() && plan.status == Status::kSuccess) {
    WriteTextFile(args.trajectory_out, JsonText(TrajectoryToJson(plan.trajectory, plan.start_yaw_rad), 1));
  }
  if (!args.html_out.empty()) WriteHtml(args.html_out, "needle plan " + s.name, problem, plan, summary);
  if (args.json) {
    std::printf("%s\n", JsonText(summary).c_str());
  } else {
    PrintHuman(summary);
  }
  if (plan.status != Status::kSuccess) return ExitCodeFor(plan.status);
  if (!verify->ok()) {
    spdlog::error("the planned trajectory failed the independent verifier: {}", verify->message);
    return kExitUnsafe;
  }
  return kExitOk;
}

struct CorridorArgs {
  ProblemArgs problem;
  bool json = false;
  std::string output;
};

int RunCorridor(const CorridorArgs& args) {
  const Problem problem = ResolveProblem(args.problem);
  const Scenario& s = problem.scenario;
  PlannerOptions options;
  PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, problem.body);
  PlanResult plan;  // only the guide and corridor stages run
  const auto guide_start = std::chrono::steady_clock::now();
  plan.guide = PlanGuide(map, s.start, s.goal, options);
  plan.timing.guide_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - guide_start).count();
  plan.status = plan.guide.status;
  plan.message = plan.guide.message;
  if (plan.guide.status == Status::kSuccess) {
    plan.corridor = BuildCorridor(map.map(), plan.guide.path, problem.body, options.corridor);
    plan.timing.corridor_ms = plan.corridor.stats.total_ms;
    plan.status = plan.corridor.status;
    plan.message = plan.corridor.message;
  }
  plan.timing.total_ms = plan.timing.guide_ms + plan.timing.corridor_ms;
  nlohmann::json summary = {{"status", std::string(ToString(plan.status))},
                            {"message", plan.message},
                            {"timing_ms", {{"guide", plan.timing.guide_ms},
                                           {"corridor", plan.timing.corridor_ms},
                                           {"total", plan.timing.total_ms}}},
                            {"corridors", {{"pos", plan.corridor.corridor.count(SegmentType::kPositionOnly)},
                                           {"att", plan.corridor.corridor.count(SegmentType::kAttitudeAware)}}},
                            {"guide_points", plan.guide.path.size()}};
  if (!args.output.empty()) {  // before the summary, as in RunPlan
    nlohmann::json full = summary;
    nlohmann::json guide = nlohmann::json::array();
    for (const auto& p : plan.guide.path) guide.push_back({p.x(), p.y(), p.z()});
    full["guide_path"] = guide;
    full["polytopes"] = CorridorJson(plan.corridor.corridor);
    WriteTextFile(args.output, JsonText(full, 1));
  }
  if (args.json) {
    std::printf("%s\n", JsonText(summary).c_str());
  } else {
    std::printf("status     %s %s\n", summary["status"].get<std::string>().c_str(), plan.message.c_str());
    std::printf("corridors  pos %zu  att %zu\n", summary["corridors"]["pos"].get<std::size_t>(),
                summary["corridors"]["att"].get<std::size_t>());
    std::printf("time (ms)  guide %.2f  corridor %.2f\n", plan.timing.guide_ms, plan.timing.corridor_ms);
  }
  return ExitCodeFor(plan.status);
}

}  // namespace

void RegisterPlanCommands(CLI::App& app, int& exit_code) {
  auto plan_args = std::make_shared<PlanArgs>();
  CLI::App* plan = app.add_subcommand("plan", "Plan a whole-body trajectory (guide, corridors, search, refinement) and verify it");
  AddProblemOptions(*plan, plan_args->problem, "gap");
  AddPlannerOptions(*plan, plan_args->planner);
  plan->add_flag("--json", plan_args->json, "Print one JSON summary object on stdout");
  plan->add_option("--trajectory-out", plan_args->trajectory_out, "Write the trajectory (JSON) to this file");
  plan->add_option("--html", plan_args->html_out, "Write a self-contained 3-D viewer page to this file");
  plan->callback([plan_args, &exit_code] {
    exit_code = RunGuarded(plan_args->json, [&] { return RunPlan(*plan_args); });
  });

  auto corridor_args = std::make_shared<CorridorArgs>();
  CLI::App* corridor = app.add_subcommand("corridor", "Build the guide path and the spatial-scale corridors only");
  AddProblemOptions(*corridor, corridor_args->problem, "gap");
  corridor->add_flag("--json", corridor_args->json, "Print one JSON summary object on stdout");
  corridor->add_option("--output", corridor_args->output, "Write the guide path and polytopes (JSON) to this file");
  corridor->callback([corridor_args, &exit_code] {
    exit_code = RunGuarded(corridor_args->json, [&] { return RunCorridor(*corridor_args); });
  });
}

}  // namespace needle::cli
