// `needle verify`: the independent verifier on a trajectory file.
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

int RunVerify(const VerifyArgs& args) {
  const Problem problem = ResolveProblem(args.problem);
  const nlohmann::json file = ParseJson(ReadTextFile(args.trajectory), args.trajectory);
  double start_yaw = 0.0;
  const Trajectory trajectory = TrajectoryFromJson(file, &start_yaw);
  const VerifyResult v = VerifyPlan(problem, trajectory, start_yaw);
  if (v.status != Status::kSuccess) throw CliError(v.status, v.message);
  nlohmann::json violations = nlohmann::json::array();
  for (const auto& x : v.violations) {
    violations.push_back({{"quantity", x.quantity}, {"time_s", x.time_s}, {"value", x.value}, {"limit", x.limit}});
  }
  const nlohmann::json j = {
      {"status", "success"},
      {"message", v.message},
      {"duration_s", trajectory.duration()},
      {"verify", {{"collision_free", v.collision_free},
                  {"min_clearance_m", std::isfinite(v.min_clearance_m) ? nlohmann::json(v.min_clearance_m) : nlohmann::json(nullptr)},
                  {"min_clearance_time_s", v.min_clearance_time_s},
                  {"limits_ok", v.limits_ok},
                  {"violations", violations}}},
      {"max_speed", v.max_speed_mps},
      {"max_acc", v.max_acc_mps2},
      {"max_jerk", v.max_jerk_mps3},
      {"max_tilt_deg", v.max_tilt_rad * 180.0 / std::numbers::pi}};
  if (args.json) {
    std::printf("%s\n", JsonText(j).c_str());
  } else {
    std::printf("collision_free %s  min clearance %.4f m at t = %.3f s  limits_ok %s  (%zu samples)\n",
                v.collision_free ? "yes" : "NO", v.min_clearance_m, v.min_clearance_time_s,
                v.limits_ok ? "yes" : "NO", v.samples);
    for (const auto& x : v.violations) {
      std::printf("  violation: %s = %.3f > %.3f at t = %.3f s\n", x.quantity.c_str(), x.value, x.limit, x.time_s);
    }
  }
  return v.ok() ? kExitOk : kExitUnsafe;
}

}  // namespace

void RegisterVerifyCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<VerifyArgs>();
  CLI::App* verify = app.add_subcommand("verify", "Check a trajectory file against a scenario's ground truth and the limits");
  AddProblemOptions(*verify, args->problem, "gap");
  verify->add_option("-t,--trajectory", args->trajectory, "Trajectory JSON (from needle plan --trajectory-out)")
      ->required();
  verify->add_flag("--json", args->json, "Print one JSON summary object on stdout");
  verify->callback([verify, args, &exit_code] {
    exit_code = RunGuarded(args->json, [&] {
      // A trajectory is safe or not only in the world it was planned for: checking it against
      // the default scenario because none was named would be a verdict on the wrong map.
      if (verify->get_option("scenario")->count() == 0 && args->problem.map_path.empty()) {
        throw CliError(Status::kInvalidInput,
                       "verify needs the world of the trajectory: a scenario (name or .yaml file) or --map");
      }
      return RunVerify(*args);
    });
  });
}

}  // namespace needle::cli
