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
  bool verbose = false;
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

// Refinement's per-run causes ("segment 4 kept as searched: ...") are the long part of a
// plan's message; the first screen counts them, -v lists them.
bool IsRunDiagnostic(const std::string& item) { return item.rfind("segment", 0) == 0; }

// A stage's note starts with its name; any other item continues the note before it.
bool StartsNote(const std::string& item) {
  for (const char* stage : {"guide:", "corridor:", "search:", "refine:", "optimizer:", "planned along", "along the"}) {
    if (item.rfind(stage, 0) == 0) return true;
  }
  return false;
}

// "3 segments kept as searched (corridor 1, jerk 2; -v lists each)": the causes counted per
// kept span, the first check its last attempt failed.
std::string KeptSegmentsNote(const RefineResult::Stats& stats) {
  const FailureCounts& c = stats.fallback_causes;
  if (stats.segments_kept == 0 || c.total() == 0) return "";
  std::string causes;
  const std::pair<const char*, std::size_t> counts[] = {
      {"corridor", c.corridor}, {"velocity", c.velocity}, {"acceleration", c.acceleration}, {"jerk", c.jerk},
      {"thrust", c.thrust},     {"tilt", c.tilt},         {"diverged", c.diverged},
      {"velocity change out of reach", c.unreachable}};
  for (const auto& [name, n] : counts) {
    if (n > 0) causes += fmt::format("{}{} {}", causes.empty() ? "" : ", ", name, n);
  }
  return fmt::format("{} {} kept as searched ({}; -v lists each)", stats.segments_kept,
                     stats.segments_kept == 1 ? "segment" : "segments", causes);
}

// The first screen: line 1 is the status alone, then the notes wrapped, then one row per
// quantity. A failed plan shows only what its stages produced.
void PrintHuman(const PlanResult& plan, const nlohmann::json& s, bool verbose) {
  std::printf("%s\n", s["status"].get<std::string>().c_str());
  std::vector<std::string> notes, diagnostics;
  for (const std::string& item : SplitTopLevel(plan.message)) {
    if (IsRunDiagnostic(item)) diagnostics.push_back(item);
    else if (notes.empty() || StartsNote(item)) notes.push_back(item);
    else notes.back() += "; " + item;
  }
  if (!diagnostics.empty() && !verbose && plan.refine) {
    const std::string kept = KeptSegmentsNote(*plan.refine);
    if (!kept.empty()) {
      bool appended = false;
      for (auto& note : notes) {
        if (note.rfind("refine:", 0) == 0) {
          note += "; " + kept;
          appended = true;
        }
      }
      if (!appended) notes.push_back("refine: " + kept);
    }
  }
  for (const auto& note : notes) PrintField("note", note);
  if (verbose) {
    for (const auto& d : diagnostics) PrintField("refine run", d);
  }
  PrintField("method", s["method"].get<std::string>());
  const PlanResult::Timing& t = plan.timing;
  std::string times;
  for (const auto& [name, ms] : {std::pair{"guide", t.guide_ms}, std::pair{"corridor", t.corridor_ms},
                                 std::pair{"search", t.search_ms}, std::pair{"passage", t.passage_ms},
                                 std::pair{"refine", t.refine_ms}, std::pair{"smooth", t.smooth_ms}}) {
    if (ms > 0.0) times += fmt::format("{} {:.2f}  ", name, ms);
  }
  PrintField("time (ms)", times + fmt::format("total {:.2f}", t.total_ms));
  const std::size_t pos_sfc = s["corridors"]["pos"].get<std::size_t>();
  const std::size_t att_sfc = s["corridors"]["att"].get<std::size_t>();
  if (pos_sfc + att_sfc > 0) PrintField("corridors", fmt::format("pos {}  att {}", pos_sfc, att_sfc));
  if (plan.search.nodes_expanded > 0) PrintField("nodes", fmt::format("{} expanded", plan.search.nodes_expanded));
  if (verbose && plan.search.nodes_expanded > 0) {
    PrintField("search", fmt::format("{} attitude-critical expansions, {} primitives checked, {} shots, "
                                     "furthest region {} of {}",
                                     plan.search.att_expansions, plan.search.primitives_checked,
                                     plan.search.shots_attempted, plan.search.max_region_reached,
                                     plan.corridor.corridor.polytopes.size()));
  }
  if (verbose && plan.refine) {
    const RefineResult::Stats& r = *plan.refine;
    PrintField("refine", fmt::format("{} runs: {} refined, {} in part, {} kept; {} retimed (largest scale {:g}); "
                                     "{} spans in finer pieces; {:.2f} ms",
                                     r.runs, r.runs_refined, r.runs_split, r.runs_fallback, r.runs_retimed,
                                     r.max_retime_scale, r.spans_in_finer_pieces, r.time_ms));
  }
  if (plan.status != Status::kSuccess) return;
  PrintField("segments", fmt::format("pos {}  att {}", s["segments"]["pos"].get<std::size_t>(),
                                     s["segments"]["att"].get<std::size_t>()));
  PrintField("trajectory", fmt::format("{:.3f} s, jerk cost {:.1f} m^2/s^5", s["duration_s"].get<double>(),
                                       s["jerk_cost_m2ps5"].get<double>()));
  if (!s["verify"].is_null()) {
    PrintField("peaks", fmt::format("speed {:.2f} m/s  acc {:.2f} m/s^2  jerk {:.1f} m/s^3  tilt {:.1f} deg",
                                    s["max_speed_mps"].get<double>(), s["max_acc_mps2"].get<double>(),
                                    s["max_jerk_mps3"].get<double>(), s["max_tilt_deg"].get<double>()));
    const auto& v = s["verify"];
    PrintField("verify", fmt::format("collision_free {}  min clearance {} m  limits_ok {}",
                                     v["collision_free"].get<bool>() ? "yes" : "NO",
                                     v["min_clearance_m"].is_null() ? std::string("inf")
                                                                    : fmt::format("{:.3f}", v["min_clearance_m"].get<double>()),
                                     v["limits_ok"].get<bool>() ? "yes" : "NO"));
    PrintField("flyable", v["flyable"].get<bool>() ? "yes (C2, the yaw C1 within its rate)"
                                                   : "no: " + v["discontinuity"].get<std::string>());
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
    // The file names its problem, so that `needle verify -t` checks it against the same one.
    nlohmann::json file = nlohmann::json::parse(TrajectoryToJson(plan.trajectory, plan.start_yaw_rad));
    file["scenario"] = ProblemArgsToJson(args.problem);
    WriteTextFile(args.trajectory_out, JsonText(file, 1));
  }
  if (!args.html_out.empty()) WriteHtml(args.html_out, "needle plan " + s.name, problem, plan, summary);
  if (args.json) {
    std::printf("%s\n", JsonText(summary).c_str());
  } else {
    PrintHuman(plan, summary, args.verbose);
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
    std::printf("%s\n", summary["status"].get<std::string>().c_str());
    for (const std::string& note : SplitTopLevel(plan.message)) PrintField("note", note);
    if (plan.guide.status == Status::kSuccess) {
      PrintField("corridors", fmt::format("pos {}  att {}", summary["corridors"]["pos"].get<std::size_t>(),
                                          summary["corridors"]["att"].get<std::size_t>()));
    }
    PrintField("time (ms)", plan.guide.status == Status::kSuccess
                                ? fmt::format("guide {:.2f}  corridor {:.2f}", plan.timing.guide_ms, plan.timing.corridor_ms)
                                : fmt::format("guide {:.2f}", plan.timing.guide_ms));
  }
  return ExitCodeFor(plan.status);
}

}  // namespace

void RegisterPlanCommands(CLI::App& app, int& exit_code) {
  auto plan_args = std::make_shared<PlanArgs>();
  CLI::App* plan = app.add_subcommand("plan", "Plan a whole-body trajectory (guide, corridors, search, refinement) and verify it");
  AddProblemOptions(*plan, plan_args->problem, "gap");
  AddPlannerOptions(*plan, plan_args->planner);
  plan->add_flag("--json", plan_args->json, "Print one JSON summary object on stdout")->group(kOutputGroup);
  plan->add_flag("-v,--verbose", plan_args->verbose, "Also list refinement's causes per run and the stage statistics")
      ->group(kOutputGroup);
  plan->add_option("--trajectory-out", plan_args->trajectory_out,
                   "Write the trajectory (JSON, with the scenario it was planned in) to this file")
      ->group(kOutputGroup);
  plan->add_option("--html", plan_args->html_out, "Write a self-contained 3-D viewer page to this file")
      ->group(kOutputGroup);
  plan->footer(HelpFooter({"needle plan window --window-angle 35 --html window.html",
                           "needle plan forest --seed 3 --trajectory-out forest.json && needle verify -t forest.json"}));
  plan->callback([plan_args, &exit_code] {
    exit_code = RunGuarded(plan_args->json, [&] { return RunPlan(*plan_args); });
  });

  auto corridor_args = std::make_shared<CorridorArgs>();
  CLI::App* corridor = app.add_subcommand("corridor", "Build the guide path and the spatial-scale corridors only");
  AddProblemOptions(*corridor, corridor_args->problem, "gap");
  corridor->add_flag("--json", corridor_args->json, "Print one JSON summary object on stdout")->group(kOutputGroup);
  corridor->add_option("--output", corridor_args->output, "Write the guide path and polytopes (JSON) to this file")
      ->group(kOutputGroup);
  corridor->footer(HelpFooter({"needle corridor gap --gap-width 0.5", "needle corridor office --output corridor.json"}));
  corridor->callback([corridor_args, &exit_code] {
    exit_code = RunGuarded(corridor_args->json, [&] { return RunCorridor(*corridor_args); });
  });
}

}  // namespace needle::cli
