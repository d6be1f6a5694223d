#include "cli_common.hpp"

#include <fmt/core.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "needle/core/flatness.hpp"
#include "needle/io/point_cloud_io.hpp"
#include "needle/map/cloud_voxels.hpp"
#include "needle/io/scenario_file.hpp"
#include "needle/io/planner_config.hpp"

namespace needle::cli {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& what) {
  const auto v = ParseNumbers(text, 3, what);
  return {v[0], v[1], v[2]};
}

std::string Describe(const Eigen::Vector3d& p) { return fmt::format("({:g}, {:g}, {:g})", p.x(), p.y(), p.z()); }

std::string Describe(const Eigen::AlignedBox3d& b) {
  return fmt::format("[{:g}, {:g}] x [{:g}, {:g}] x [{:g}, {:g}]", b.min().x(), b.max().x(), b.min().y(),
                     b.max().y(), b.min().z(), b.max().z());
}

// Refuses a map too large to plan in before anything is allocated for it.
// `derived`: the bounds are the cloud's box (no bounds were given).
void CheckMapSize(const Eigen::AlignedBox3d& bounds, double resolution_m, const std::string& bounds_name,
                  const std::string& resolution_name, bool derived) {
  const double voxels = VoxelCount(bounds, resolution_m);
  if (voxels > kMaxMapVoxels) {
    throw CliError(Status::kInvalidInput,
                   fmt::format("the map would have {:.3g} voxels ({} {}{} at {} {:g} m), more than the {:.0e} "
                               "needle plans in (~13 bytes each): give smaller {} or a coarser {}",
                               voxels, bounds_name, Describe(bounds),
                               derived ? ", the cloud's box with start and goal" : "", resolution_name, resolution_m,
                               kMaxMapVoxels, bounds_name, resolution_name));
  }
}

Scenario ScenarioFromCloudFile(const ProblemArgs& args) {
  if (args.start.empty() || args.goal.empty()) {
    throw CliError(Status::kInvalidInput, "--map needs --start and --goal");
  }
  Scenario s;
  s.name = args.map_path;
  s.resolution_m = args.resolution_m.value_or(kDefaultCloudResolutionM);
  if (!std::isfinite(s.resolution_m) || s.resolution_m <= 0.0) {
    throw CliError(Status::kInvalidInput, fmt::format("--resolution must be finite and > 0, got {:g}", s.resolution_m));
  }
  s.start = ParseVector3(args.start, "--start");
  s.goal = ParseVector3(args.goal, "--goal");
  if (!args.bounds.empty()) {
    const auto b = ParseNumbers(args.bounds, 6, "--bounds");
    s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(b[0], b[1], b[2]), Eigen::Vector3d(b[3], b[4], b[5]));
    if (!(s.bounds.min().array() < s.bounds.max().array()).all()) {
      throw CliError(Status::kInvalidInput, "--bounds: each min must be below its max");
    }
    CheckMapSize(s.bounds, s.resolution_m, "--bounds", "--resolution", false);
  }
  s.cloud = ReadPointCloud(args.map_path);
  if (args.bounds.empty()) {
    if (s.cloud.empty()) {
      throw CliError(Status::kInvalidInput, "the point cloud '" + args.map_path +
                                                "' is empty: give --bounds for an empty map");
    }
    s.bounds = CloudBounds(s.cloud, {s.start, s.goal}, s.resolution_m);
    CheckMapSize(s.bounds, s.resolution_m, "--bounds", "--resolution", true);
  }
  return s;
}

// A cloud as the planner, the verifier and the simulator use it: one point per occupied voxel
// inside the bounds (CloudVoxels), so that memory and time go with the voxels, not the points.
void ReduceToVoxels(Scenario* s) {
  CloudVoxels v = VoxelizeCloud(s->cloud, s->bounds, s->resolution_m);
  if (v.outside_bounds > 0) {
    spdlog::warn("map: {} of {} points lie outside the bounds {} and are dropped", v.outside_bounds, v.input_points,
                 Describe(s->bounds));
  }
  spdlog::info("map: {} points, {} occupied voxels of {:g} m ({} points in an occupied voxel merged)", v.input_points,
               v.centers.size(), s->resolution_m, v.duplicates);
  s->cloud = std::move(v.centers);
}

}  // namespace

int ExitCodeFor(Status status) {
  switch (status) {
    case Status::kSuccess: return kExitOk;
    case Status::kInvalidInput: return kExitInvalidInput;
    default: return kExitPlanningFailed;
  }
}

std::vector<double> ParseNumbers(const std::string& text, std::size_t n, const std::string& what) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() && item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(item);
      if (!std::isfinite(v)) {
        throw CliError(Status::kInvalidInput, what + ": '" + item + "' is not a finite number");
      }
      values.push_back(v);
    } catch (const CliError&) {
      throw;
    } catch (const std::exception&) {
      throw CliError(Status::kInvalidInput, what + ": '" + item + "' is not a number");
    }
  }
  if (values.size() != n) {
    throw CliError(Status::kInvalidInput,
                   what + ": expected " + std::to_string(n) + " comma-separated numbers, got '" + text + "'");
  }
  return values;
}

void AddProblemOptions(CLI::App& app, ProblemArgs& args, const std::string& default_scenario) {
  args.scenario = default_scenario;
  app.add_option("scenario", args.scenario,
                 "Built-in scenario (forest, office, gap, window, aggressive) or a scenario .yaml file")
      ->capture_default_str();
  const std::string group = kScenarioGroup;
  app.add_option("--map", args.map_path, "Point-cloud map (.pcd or .ply) instead of a scenario")->group(group);
  app.add_option("--start", args.start, "Start position x,y,z (m)")->group(group);
  app.add_option("--goal", args.goal, "Goal position x,y,z (m)")->group(group);
  app.add_option("--bounds", args.bounds,
                 "--map: bounds xmin,ymin,zmin,xmax,ymax,zmax (m); default: the cloud's box with start and goal")
      ->group(group);
  app.add_option("--voxel-size-m,--resolution", args.resolution_m, "--map: voxel edge of the cloud (m)")
      ->capture_default_str()
      ->group(group);
  app.add_option("--seed", args.parameters.seed, "Scenario seed (a non-negative integer)")
      ->check(CLI::Validator(
          [](const std::string& text) {
            return text.empty() || text.find_first_not_of("0123456789") != std::string::npos
                       ? std::string("must be a non-negative integer, got '") + text + "'"
                       : std::string();
          },
          "UINT", "non-negative integer"))
      ->capture_default_str()
      ->group(group);
  app.add_option("--gap-width", args.parameters.gap_width_m, "gap: slot width (m)")->capture_default_str()->group(group);
  app.add_option("--window-angle", args.parameters.window_angle_deg, "window: rotation about the flight axis (deg)")
      ->capture_default_str()
      ->group(group);
  app.add_option("--forest-obstacles", args.parameters.forest_obstacles, "forest: number of obstacles")
      ->capture_default_str()
      ->group(group);
  app.add_option("--body", args.body, "Body cuboid half-lengths dx,dy,dz (m); default 0.35,0.35,0.075")->group(group);
}

nlohmann::json ProblemArgsToJson(const ProblemArgs& args) {
  nlohmann::json j;
  if (args.map_path.empty()) {
    j["name"] = args.scenario;
  } else {
    j["map"] = args.map_path;
    j["voxel_size_m"] = args.resolution_m.value_or(kDefaultCloudResolutionM);
  }
  j["seed"] = args.parameters.seed;
  j["gap_width_m"] = args.parameters.gap_width_m;
  j["window_angle_deg"] = args.parameters.window_angle_deg;
  j["forest_obstacles"] = args.parameters.forest_obstacles;
  if (!args.start.empty()) j["start"] = args.start;
  if (!args.goal.empty()) j["goal"] = args.goal;
  if (!args.bounds.empty()) j["bounds"] = args.bounds;
  if (!args.body.empty()) j["body"] = args.body;
  return j;
}

ProblemArgs ProblemArgsFromJson(const nlohmann::json& j, const ProblemArgs& defaults) {
  if (!j.is_object() || (!j.contains("name") && !j.contains("map"))) {
    throw CliError(Status::kInvalidInput, "the trajectory file's 'scenario' must be an object with 'name' or 'map'");
  }
  ProblemArgs args = defaults;
  try {
    if (j.contains("map")) {
      args.map_path = j.at("map").get<std::string>();
      if (j.contains("voxel_size_m")) args.resolution_m = j.at("voxel_size_m").get<double>();
    } else {
      args.scenario = j.at("name").get<std::string>();
    }
    args.parameters.seed = j.value("seed", args.parameters.seed);
    args.parameters.gap_width_m = j.value("gap_width_m", args.parameters.gap_width_m);
    args.parameters.window_angle_deg = j.value("window_angle_deg", args.parameters.window_angle_deg);
    args.parameters.forest_obstacles = j.value("forest_obstacles", args.parameters.forest_obstacles);
    args.start = j.value("start", args.start);
    args.goal = j.value("goal", args.goal);
    args.bounds = j.value("bounds", args.bounds);
    args.body = j.value("body", args.body);
  } catch (const nlohmann::json::exception& e) {
    throw CliError(Status::kInvalidInput, std::string("the trajectory file's 'scenario': ") + e.what());
  }
  return args;
}

std::string DescribeProblem(const ProblemArgs& args) {
  if (!args.map_path.empty()) return args.map_path;
  const ScenarioParameters& p = args.parameters;
  if (args.scenario == "gap") return fmt::format("gap (width {:g} m)", p.gap_width_m);
  if (args.scenario == "window") return fmt::format("window ({:g} deg)", p.window_angle_deg);
  if (args.scenario == "forest") return fmt::format("forest (seed {}, {} obstacles)", p.seed, p.forest_obstacles);
  if (args.scenario == "office") return fmt::format("office (seed {})", p.seed);
  return args.scenario;
}

std::vector<std::string> WrapText(const std::string& text, std::size_t width) {
  // Words are separated by one space; a longer run of spaces (a column gap) stays inside the
  // word before it, so that it survives when the line does not break there.
  std::vector<std::string> words;
  for (std::size_t begin = 0; begin < text.size();) {
    std::size_t end = text.find(' ', begin);
    if (end == std::string::npos) end = text.size();
    std::size_t next = end;
    while (next + 1 < text.size() && text[next + 1] == ' ') ++next;
    words.push_back(text.substr(begin, next - begin));
    begin = next + 1;
  }
  std::vector<std::string> lines;
  std::string line;
  for (const std::string& word : words) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      while (!line.empty() && line.back() == ' ') line.pop_back();
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  if (!line.empty() || lines.empty()) lines.push_back(line);
  return lines;
}

void PrintField(const std::string& label, const std::string& text) {
  constexpr std::size_t kLabelWidth = 12;
  const std::vector<std::string> lines = WrapText(text, kTerminalWidth - kLabelWidth);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::printf("%-*s%s\n", static_cast<int>(kLabelWidth), i == 0 ? label.c_str() : "", lines[i].c_str());
  }
}

std::vector<std::string> SplitTopLevel(const std::string& message) {
  std::vector<std::string> items;
  int depth = 0;
  std::string item;
  for (std::size_t i = 0; i < message.size(); ++i) {
    const char c = message[i];
    if (c == '(' || c == '[') ++depth;
    if ((c == ')' || c == ']') && depth > 0) --depth;
    if (depth == 0 && c == ';' && i + 1 < message.size() && message[i + 1] == ' ') {
      items.push_back(item);
      item.clear();
      ++i;
      continue;
    }
    item += c;
  }
  if (!item.empty()) items.push_back(item);
  return items;
}

std::string HelpFooter(const std::vector<std::string>& examples) {
  std::string footer =
      "Exit codes: 0 success; 1 planning failed (no path, timeout, start or goal in collision);\n"
      "  2 invalid input (bad file, option, number or name); 3 unsafe (the trajectory failed the\n"
      "  independent verifier, or the flown vehicle touched an obstacle).\n"
      "Examples:\n";
  for (const auto& e : examples) footer += "  " + e + "\n";
  return footer + "Documentation: docs/cli.md";
}

Problem ResolveProblem(const ProblemArgs& args) {
  Problem problem;
  if (args.map_path.empty() && (args.resolution_m || !args.bounds.empty())) {
    throw CliError(Status::kInvalidInput, std::string(args.resolution_m ? "--resolution" : "--bounds") +
                                              " applies to a --map cloud only: scenario '" + args.scenario +
                                              "' has its own (a scenario file sets generator.resolution_m or "
                                              "cloud.resolution_m and cloud.bounds)");
  }
  try {
    if (!args.map_path.empty()) {
      problem.scenario = ScenarioFromCloudFile(args);
      problem.ground_truth_from_cloud = true;
    } else if (EndsWith(args.scenario, ".yaml") || EndsWith(args.scenario, ".yml")) {
      const ScenarioSpec spec = LoadScenarioFile(args.scenario);
      problem.ground_truth_from_cloud = std::holds_alternative<CloudSource>(spec.source);
      if (const auto* cloud = std::get_if<CloudSource>(&spec.source); cloud && cloud->bounds) {
        CheckMapSize(*cloud->bounds, cloud->resolution_m, args.scenario + ": cloud.bounds", "cloud.resolution_m",
                     false);
      }
      problem.scenario = MaterialiseScenario(spec);
      if (problem.ground_truth_from_cloud) {
        CheckMapSize(problem.scenario.bounds, problem.scenario.resolution_m, args.scenario + ": cloud.bounds",
                     "cloud.resolution_m", !std::get<CloudSource>(spec.source).bounds.has_value());
      }
      problem.body = spec.body;
      problem.limits = spec.limits;
      problem.planner_yaml = spec.planner_yaml;
      problem.planner_file = spec.file;
    } else {
      if (auto m = args.parameters.Validate(); !m.empty()) throw CliError(Status::kInvalidInput, m);
      problem.scenario = GenerateScenario(args.scenario, args.parameters);
    }
    if (problem.ground_truth_from_cloud) ReduceToVoxels(&problem.scenario);
  } catch (const IoError& e) {
    throw CliError(Status::kInvalidInput, e.what());
  } catch (const std::invalid_argument& e) {
    throw CliError(Status::kInvalidInput, e.what());
  }
  if (!args.start.empty()) problem.scenario.start = ParseVector3(args.start, "--start");
  if (!args.goal.empty()) problem.scenario.goal = ParseVector3(args.goal, "--goal");
  // Before any map is built: a point outside the bounds is a wrong input, not a search.
  const Eigen::AlignedBox3d& bounds = problem.scenario.bounds;
  for (const auto& [name, p] : {std::pair<const char*, Eigen::Vector3d>{"start", problem.scenario.start},
                                std::pair<const char*, Eigen::Vector3d>{"goal", problem.scenario.goal}}) {
    if (!bounds.contains(p)) {
      throw CliError(Status::kInvalidInput,
                     fmt::format("{} {} is outside the map bounds {}", name, Describe(p), Describe(bounds)));
    }
  }
  if (!args.body.empty()) {
    const auto d = ParseNumbers(args.body, 3, "--body");
    try {
      problem.body = BodyShape::Cuboid(d[0], d[1], d[2]);
    } catch (const std::invalid_argument& e) {
      throw CliError(Status::kInvalidInput, std::string("--body: ") + e.what());
    }
  }
  if (auto m = problem.limits.Validate(); !m.empty()) throw CliError(Status::kInvalidInput, "limits: " + m);
  return problem;
}

void AddPlannerOptions(CLI::App& app, PlannerArgs& args) {
  app.add_option("--method", args.method,
                 "needle (the paper's planner), base-a (search, Liu et al. 2018) or base-b "
                 "(optimisation, Fast-Racing style)")
      ->check(CLI::IsMember({"needle", "base-a", "base-b"}))
      ->capture_default_str();
  app.add_option("--time-resolution-s,--res", args.time_resolution_s,
                 "Collision-check time resolution (s), >= 1e-4; default: the method's (0.02); paper: 0.02 or 0.05");
  app.add_flag("--no-refine", args.no_refine, "Return the searched trajectory without refinement");
  app.add_option("--time-budget-ms", args.time_budget_ms, "Time budget of the whole plan (ms); 0 = stage defaults");
  app.add_option("--planner-config", args.config_path,
                 "YAML file with a 'planner' section: any guide/corridor/search/refine option by name");
  for (const char* name : {"--method", "--time-resolution-s", "--no-refine", "--time-budget-ms", "--planner-config"}) {
    app.get_option(name)->group(kPlannerGroup);
  }
}

PlannerOptions ResolvePlannerOptions(const PlannerArgs& args, const Problem& problem) {
  const auto method = ParsePlannerMethod(args.method);
  if (!method) throw CliError(Status::kInvalidInput, "--method: unknown method '" + args.method + "'");
  PlannerOptions options = PlannerOptions::ForMethod(*method);
  // The scenario file's planner section, then --planner-config, then the flags.
  if (!problem.planner_file.empty()) {
    ApplyPlannerConfigFile(ReadTextFile(problem.planner_file), problem.planner_file, false, &options);
  } else if (!problem.planner_yaml.empty()) {
    ApplyPlannerConfig(problem.planner_yaml, "scenario file", &options);
  }
  if (!args.config_path.empty()) {
    std::ifstream file(args.config_path);
    if (!file) throw CliError(Status::kInvalidInput, "--planner-config: cannot read " + args.config_path);
    std::stringstream text;
    text << file.rdbuf();
    ApplyPlannerConfigFile(text.str(), args.config_path, true, &options);
  }
  if (args.time_resolution_s) options.search.time_resolution_s = *args.time_resolution_s;
  if (args.no_refine) options.refine_enabled = false;
  if (args.time_budget_ms != 0.0) options.time_budget_ms = args.time_budget_ms;
  if (auto m = options.Validate(); !m.empty()) throw CliError(Status::kInvalidInput, m);
  return options;
}

GroundTruth VerifierGroundTruth(const Problem& problem) {
  if (problem.ground_truth_from_cloud) {
    return GroundTruthFromCloud(problem.scenario.cloud, problem.scenario.resolution_m);
  }
  return problem.scenario.ground_truth;
}

EstimateNoiseParams TypicalEstimateNoise() {
  EstimateNoiseParams noise;
  noise.position_std_m = 0.01;
  noise.velocity_std_mps = 0.03;
  noise.attitude_std_rad = 0.005;
  noise.body_rate_std_radps = 0.02;
  noise.accelerometer_std_mps2 = 0.1;
  return noise;
}

VerifyResult VerifyPlan(const Problem& problem, const Trajectory& trajectory, double start_yaw_rad) {
  VerifyOptions options;
  options.limits = problem.limits;
  options.yaw_fallback_rad = start_yaw_rad;
  return VerifyTrajectory(trajectory, problem.body, VerifierGroundTruth(problem), options);
}

void AddUnitlessAliases(nlohmann::json& j) {
  for (const auto& [key, alias] : {std::pair{"max_speed_mps", "max_speed"}, std::pair{"max_acc_mps2", "max_acc"},
                                   std::pair{"max_jerk_mps3", "max_jerk"}, std::pair{"max_acc_jump_mps2", "max_acc_jump"}}) {
    if (j.contains(key)) j[alias] = j[key];
  }
}

nlohmann::json PlanSummary(const PlanResult& plan, const std::optional<VerifyResult>& verify) {
  nlohmann::json j;
  j["status"] = std::string(ToString(plan.status));
  j["message"] = plan.message;
  j["method"] = std::string(ToString(plan.method));
  j["timing_ms"] = {{"guide", plan.timing.guide_ms},     {"corridor", plan.timing.corridor_ms},
                    {"search", plan.timing.search_ms},   {"passage", plan.timing.passage_ms},
                    {"refine", plan.timing.refine_ms},   {"smooth", plan.timing.smooth_ms},
                    {"total", plan.timing.total_ms}};
  j["nodes_expanded"] = plan.search.nodes_expanded;
  j["search"] = {{"nodes_expanded", plan.search.nodes_expanded},
                 {"att_expansions", plan.search.att_expansions},
                 {"primitives_checked", plan.search.primitives_checked},
                 {"shots_attempted", plan.search.shots_attempted},
                 {"max_region_reached", plan.search.max_region_reached},
                 {"regions", plan.corridor.corridor.polytopes.size()},
                 {"shot_ms", plan.search.shot_time_ms},
                 {"att_ramps", plan.search.att_ramps},
                 {"ramp_attempt_ms", plan.search.ramp_attempt_ms},
                 {"acceleration_steps_bounded", plan.search.acceleration_steps_bounded},
                 {"step_attempt_ms", plan.search.step_attempt_ms},
                 {"att_samples_per_side", plan.search.att_samples_per_side}};
  if (plan.refine) {
    j["refine"] = {{"runs", plan.refine->runs},
                   {"runs_refined", plan.refine->runs_refined},
                   {"runs_split", plan.refine->runs_split},
                   {"runs_fallback", plan.refine->runs_fallback},
                   {"runs_retimed", plan.refine->runs_retimed},
                   {"spans_in_finer_pieces", plan.refine->spans_in_finer_pieces},
                   {"max_retime_scale", plan.refine->max_retime_scale},
                   {"pieces_over_limits", plan.refine->pieces_over_limits},
                   {"time_ms", plan.refine->time_ms}};
  }
  if (plan.passage) {
    j["passage"] = {{"passages", plan.passage->passages},
                    {"crossings", plan.passage->crossings},
                    {"candidates_tried", plan.passage->candidates_tried},
                    {"min_margin_m", plan.passage->min_margin_m},
                    {"time_ms", plan.passage->time_ms}};
  }
  if (plan.smooth) {
    j["smooth"] = {{"discontinuous_junctions", plan.smooth->discontinuous_junctions},
                   {"windows", plan.smooth->windows},
                   {"windows_smoothed", plan.smooth->windows_smoothed},
                   {"remaining_discontinuities", plan.smooth->remaining_discontinuities},
                   {"iterations", plan.smooth->iterations},
                   {"time_ms", plan.smooth->time_ms}};
  }
  if (plan.optimizer) {
    j["optimizer"] = {{"iterations", plan.optimizer->iterations},
                      {"attempts", plan.optimizer->attempts},
                      {"max_corridor_violation_m", plan.optimizer->max_corridor_violation_m},
                      {"time_ms", plan.optimizer->time_ms}};
  }
  const Trajectory& t = plan.trajectory;
  j["duration_s"] = t.empty() ? 0.0 : t.duration();
  j["jerk_cost_m2ps5"] = t.empty() ? 0.0 : t.JerkCost();
  j["jerk_cost"] = j["jerk_cost_m2ps5"];  // alias without the unit, until 0.2.0
  j["corridors"] = {{"pos", plan.corridor.corridor.count(SegmentType::kPositionOnly)},
                    {"att", plan.corridor.corridor.count(SegmentType::kAttitudeAware)}};
  std::size_t pos = 0, att = 0;
  for (const auto& s : t.segments()) (s.type() == SegmentType::kPositionOnly ? pos : att)++;
  j["segments"] = {{"pos", pos}, {"att", att}};
  if (verify) {
    j["max_tilt_deg"] = verify->max_tilt_rad * 180.0 / std::numbers::pi;
    j["max_speed_mps"] = verify->max_speed_mps;
    j["max_acc_mps2"] = verify->max_acc_mps2;
    j["max_jerk_mps3"] = verify->max_jerk_mps3;
    j["max_acc_jump_mps2"] = verify->max_acceleration_jump_mps2;
    j["max_body_rate_radps"] = verify->max_body_rate_radps;
    j["max_yaw_rate_radps"] = verify->max_yaw_rate_radps;
    j["max_attitude_change_per_10ms_deg"] = verify->max_attitude_change_per_10ms_rad * 180.0 / std::numbers::pi;
    j["verify"] = {{"collision_free", verify->collision_free},
                   {"min_clearance_m", std::isfinite(verify->min_clearance_m) ? nlohmann::json(verify->min_clearance_m)
                                                                              : nlohmann::json(nullptr)},
                   {"limits_ok", verify->limits_ok},
                   {"continuous", verify->continuous},
                   {"discontinuity", verify->discontinuity},
                   {"starts_at_rest", verify->starts_at_rest},
                   {"ends_at_rest", verify->ends_at_rest},
                   {"swept_junctions", verify->swept_junctions},
                   {"ok", verify->ok()},
                   {"flyable", verify->flyable()}};
  } else {
    j["max_tilt_deg"] = nullptr;
    j["max_speed_mps"] = nullptr;
    j["max_acc_mps2"] = nullptr;
    j["max_jerk_mps3"] = nullptr;
    j["max_acc_jump_mps2"] = nullptr;
    j["max_body_rate_radps"] = nullptr;
    j["max_yaw_rate_radps"] = nullptr;
    j["max_attitude_change_per_10ms_deg"] = nullptr;
    j["verify"] = nullptr;
  }
  AddUnitlessAliases(j);
  return j;
}

nlohmann::json ErrorSummary(Status status, const std::string& message) {
  nlohmann::json j;
  j["status"] = std::string(ToString(status));
  j["message"] = ValidUtf8(message);
  return j;
}

std::string ValidUtf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const auto continuation = [&](std::size_t i) { return i < text.size() && (byte(i) & 0xC0) == 0x80; };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = byte(i);
    // Length of the sequence c starts and the range of its second byte (RFC 3629: no
    // overlong forms, no surrogates, nothing above U+10FFFF).
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c < 0x80) length = 1;
    else if (c >= 0xC2 && c <= 0xDF) length = 2;
    else if (c == 0xE0) length = 3, lo = 0xA0;
    else if (c == 0xED) length = 3, hi = 0x9F;
    else if (c >= 0xE1 && c <= 0xEF) length = 3;
    else if (c == 0xF0) length = 4, lo = 0x90;
    else if (c == 0xF4) length = 4, hi = 0x8F;
    else if (c >= 0xF1 && c <= 0xF3) length = 4;
    bool valid = length > 0 && i + length <= text.size();
    if (valid && length > 1) valid = byte(i + 1) >= lo && byte(i + 1) <= hi;
    for (std::size_t k = 2; valid && k < length; ++k) valid = continuation(i + k);
    if (valid) {
      out.append(text.substr(i, length));
      i += length;
    } else {
      out += fmt::format("\\x{:02X}", c);
      ++i;
    }
  }
  return out;
}

std::string JsonText(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace needle::cli
