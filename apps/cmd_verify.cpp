// `needle verify`: the independent verifier on a trajectory file, against the scenario the
// file names (its `scenario` object, written by `plan --trajectory-out`) or the one given.
#include <fmt/core.h>

#include <cstdio>
#include <numbers>

#include "cli_common.hpp"

namespace needle::cli {
namespace {

struct VerifyArgs {
  ProblemArgs problem;
  std::string trajectory;
  bool json = false;
};

const char* UnitOf(const std::string& quantity) {
  if (quantity == "velocity") return "m/s";
  if (quantity == "acceleration" || quantity == "thrust_min" || quantity == "thrust_max") return "m/s^2";
  if (quantity == "jerk") return "m/s^3";
  if (quantity == "tilt") return "rad";
  return "";
}

// The problem to check against: the command line's when it names a scenario (the positional
// or --map); otherwise the file's `scenario`, with any scenario option given on the command
// line on top; neither is invalid input.
ProblemArgs ProblemToVerify(const CLI::App& app, const VerifyArgs& args, const nlohmann::json& file,
                            std::string* source) {
  const bool named = app.get_option("scenario")->count() > 0 || app.get_option("--map")->count() > 0;
  if (named) {
    *source = "command line";
    return args.problem;
  }
  if (!file.contains("scenario")) {
    throw CliError(Status::kInvalidInput,
                   "'" + args.trajectory +
                       "' names no scenario: give the one it was planned in, e.g. `needle verify gap "
                       "--gap-width 0.5 -t " + args.trajectory + "`");
  }
  ProblemArgs problem = ProblemArgsFromJson(file["scenario"], args.problem);
  const ProblemArgs& given = args.problem;
  auto given_on_command_line = [&](const char* name) { return app.get_option(name)->count() > 0; };
  if (given_on_command_line("--start")) problem.start = given.start;
  if (given_on_command_line("--goal")) problem.goal = given.goal;
  if (given_on_command_line("--bounds")) problem.bounds = given.bounds;
  if (given_on_command_line("--voxel-size-m")) problem.resolution_m = given.resolution_m;
  if (given_on_command_line("--seed")) problem.parameters.seed = given.parameters.seed;
  if (given_on_command_line("--gap-width")) problem.parameters.gap_width_m = given.parameters.gap_width_m;
  if (given_on_command_line("--window-angle")) problem.parameters.window_angle_deg = given.parameters.window_angle_deg;
  if (given_on_command_line("--forest-obstacles")) problem.parameters.forest_obstacles = given.parameters.forest_obstacles;
  if (given_on_command_line("--body")) problem.body = given.body;
  *source = "trajectory file";
  return problem;
}

// The one-word verdict: the first thing that fails, or safe and flyable (C2, the yaw C1).
const char* Verdict(const VerifyResult& v) {
  if (!v.collision_free) return "collision";
  if (!v.limits_ok) return "limits_exceeded";
  if (!v.ok()) return "discontinuous";  // a jump in position or velocity
  return v.flyable() ? "safe" : "safe_not_flyable";
}

int RunVerify(const CLI::App& app, const VerifyArgs& args) {
  const std::string text = ReadTextFile(args.trajectory);
  const TrajectoryFile loaded = TrajectoryFromJson(text, args.trajectory);
  const Trajectory& trajectory = loaded.trajectory;
  const double start_yaw = loaded.start_yaw_rad;
  const nlohmann::json file = ParseJson(text, args.trajectory);  // the scenario it names
  std::string source;
  const ProblemArgs problem_args = ProblemToVerify(app, args, file, &source);
  const Problem problem = ResolveProblem(problem_args);
  const VerifyResult v = VerifyPlan(problem, trajectory, start_yaw);
  if (v.status != Status::kSuccess) throw CliError(v.status, v.message);
  nlohmann::json violations = nlohmann::json::array();
  for (const auto& x : v.violations) {
    violations.push_back({{"quantity", x.quantity}, {"time_s", x.time_s}, {"value", x.value}, {"limit", x.limit},
                          {"unit", UnitOf(x.quantity)}});
  }
  nlohmann::json j = {
      {"status", "success"},
      {"message", v.message},
      {"verdict", Verdict(v)},
      {"scenario", DescribeProblem(problem_args)},
      {"scenario_source", source},
      {"duration_s", trajectory.duration()},
      {"verify", {{"collision_free", v.collision_free},
                  {"min_clearance_m", std::isfinite(v.min_clearance_m) ? nlohmann::json(v.min_clearance_m) : nlohmann::json(nullptr)},
                  {"min_clearance_time_s", v.min_clearance_time_s},
                  {"limits_ok", v.limits_ok},
                  {"violations", violations},
                  {"continuous", v.continuous},
                  {"discontinuity", v.discontinuity},
                  {"starts_at_rest", v.starts_at_rest},
                  {"ends_at_rest", v.ends_at_rest},
                  {"ok", v.ok()},
                  {"flyable", v.flyable()}}},
      {"max_speed_mps", v.max_speed_mps},
      {"max_acc_mps2", v.max_acc_mps2},
      {"max_jerk_mps3", v.max_jerk_mps3},
      {"max_tilt_deg", v.max_tilt_rad * 180.0 / std::numbers::pi}};
  AddUnitlessAliases(j);
  if (args.json) {
    std::printf("%s\n", JsonText(j).c_str());
  } else {
    std::printf("%s\n", j["verdict"].get<std::string>().c_str());
    PrintField("scenario", DescribeProblem(problem_args) + ", from the " + source);
    PrintField("collision", fmt::format("{}  min clearance {:.4f} m at t = {:.3f} s  ({} samples)",
                                        v.collision_free ? "free" : "YES", v.min_clearance_m, v.min_clearance_time_s,
                                        v.samples));
    PrintField("limits", v.limits_ok ? "within" : "EXCEEDED");
    PrintField("continuity", v.continuous ? "C2, yaw C1" : v.discontinuity);
    for (const auto& x : v.violations) {
      PrintField("violation", fmt::format("{} = {:.3f} {} > {:.3f} at t = {:.3f} s", x.quantity, x.value,
                                          UnitOf(x.quantity), x.limit, x.time_s));
    }
  }
  return v.ok() ? kExitOk : kExitUnsafe;
}

}  // namespace

void RegisterVerifyCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<VerifyArgs>();
  CLI::App* verify = app.add_subcommand(
      "verify", "Check a trajectory file against its scenario's ground truth and the limits (independent verifier)");
  AddProblemOptions(*verify, args->problem, "gap");
  verify->get_option("scenario")
      ->description("Scenario to check against; default: the one the trajectory file names")
      ->default_str("");
  verify->add_option("-t,--trajectory", args->trajectory, "Trajectory JSON (from needle plan --trajectory-out)")
      ->required();
  verify->add_flag("--json", args->json, "Print one JSON summary object on stdout")->group(kOutputGroup);
  verify->footer(HelpFooter({"needle plan window --trajectory-out w.json && needle verify -t w.json",
                             "needle verify gap --gap-width 0.5 -t other.json   # a file that names no scenario"}));
  verify->callback([args, verify, &exit_code] {
    exit_code = RunGuarded(args->json, [&] { return RunVerify(*verify, *args); });
  });
}

}  // namespace needle::cli
