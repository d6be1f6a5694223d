#pragma once
// Shared pieces of the needle command line: the problem inputs (scenario, map file,
// start/goal, vehicle), the JSON summary contract and the error channel.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <array>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>
#include <string_view>

#include "needle/core/body_shape.hpp"
#include "needle/core/status.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/io/trajectory_file.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/scenario/scenario.hpp"
#include "needle/sim/vehicle_params.hpp"
#include "needle/verify/verifier.hpp"

namespace needle::cli {

// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitPlanningFailed = 1;  // no_path, timeout, start/goal in collision
inline constexpr int kExitInvalidInput = 2;    // bad files, options, NaN, unknown names
inline constexpr int kExitUnsafe = 3;          // a trajectory failed the independent verifier

// An error the CLI reports as one line plus, with --json, a summary object.
struct CliError : std::runtime_error {
  CliError(Status status, const std::string& message) : std::runtime_error(message), status(status) {}
  Status status;
};

int ExitCodeFor(Status status);

// Where the problem comes from: a built-in scenario, a YAML scenario file, or a point-cloud
// file with start and goal.
struct ProblemArgs {
  std::string scenario;  // built-in name or path to a .yaml file
  std::string map_path;  // .pcd or .ply
  std::string start;     // "x,y,z"
  std::string goal;
  std::string bounds;    // "xmin,ymin,zmin,xmax,ymax,zmax"; --map only
  std::optional<double> resolution_m;  // --map only; unset: kDefaultCloudResolutionM
  ScenarioParameters parameters;
  std::string body;      // "dx,dy,dz" cuboid half-lengths
};

struct Problem {
  Scenario scenario;            // ground truth empty for a bare point-cloud map
  bool ground_truth_from_cloud = false;  // the verifier uses the occupied voxels
  BodyShape body;
  VehicleLimits limits;
  std::string planner_yaml;     // planner section of a scenario file, if any
  std::string planner_file;     // that scenario file (its planner section is read from it)
};

// Option groups of the help screen.
inline constexpr const char* kScenarioGroup = "Scenario";
inline constexpr const char* kPlannerGroup = "Planner";
inline constexpr const char* kOutputGroup = "Output";
// The options AddProblemOptions adds after the positional scenario (long names).
inline constexpr std::array<const char*, 10> kScenarioOptionNames = {
    "--map", "--start", "--goal", "--bounds", "--voxel-size-m", "--seed", "--gap-width", "--window-angle",
    "--forest-obstacles", "--body"};
inline constexpr double kDefaultCloudResolutionM = 0.1;
// Largest map (voxels of its bounds at its resolution) the CLI plans in: the planning map
// costs ~13 bytes per voxel (occupancy, inflated guide grids, region labels; 5.4e8 voxels
// took 6.9 GB and 105 s to build), so 1e8 is ~1.3 GB.
inline constexpr double kMaxMapVoxels = 1e8;

void AddProblemOptions(CLI::App& app, ProblemArgs& args, const std::string& default_scenario);
Problem ResolveProblem(const ProblemArgs& args);

// The problem's arguments as stored in a trajectory file's `scenario` object (written by
// `plan --trajectory-out`, read by `verify`), and back on top of `defaults`; a malformed
// object is invalid input.
nlohmann::json ProblemArgsToJson(const ProblemArgs& args);
ProblemArgs ProblemArgsFromJson(const nlohmann::json& j, const ProblemArgs& defaults);
// "gap (width 0.5 m)", "forest (seed 3, 150 obstacles)", a file name, ...
std::string DescribeProblem(const ProblemArgs& args);

// Planner options from the command line on top of the paper's defaults.
struct PlannerArgs {
  std::string method = "needle";
  std::optional<double> time_resolution_s;  // unset: the method's default
  bool no_refine = false;
  double time_budget_ms = 0.0;
  std::string config_path;  // YAML with a `planner` section (see planner_config.cpp)
};
void AddPlannerOptions(CLI::App& app, PlannerArgs& args);
PlannerOptions ResolvePlannerOptions(const PlannerArgs& args, const Problem& problem);

// `needle fly --noise`: a typical onboard estimate (motion-capture-grade position, VIO-grade
// velocity: 1 cm, 3 cm/s, 0.005 rad, 0.02 rad/s, accelerometer 0.1 m/s^2).
EstimateNoiseParams TypicalEstimateNoise();

// The verifier's ground truth for a problem.
GroundTruth VerifierGroundTruth(const Problem& problem);
VerifyResult VerifyPlan(const Problem& problem, const Trajectory& trajectory, double start_yaw_rad);

// The stable JSON contract of `needle plan --json` (docs/cli.md). Keys carry their unit;
// the unit-less keys of 0.1.0 (max_speed, max_acc, max_jerk, max_acc_jump, jerk_cost) are
// kept next to them as aliases until 0.2.0.
nlohmann::json PlanSummary(const PlanResult& plan, const std::optional<VerifyResult>& verify);
// Adds max_speed, max_acc, max_jerk, max_acc_jump next to the keys with units.
void AddUnitlessAliases(nlohmann::json& j);
nlohmann::json ErrorSummary(Status status, const std::string& message);

// Text for the terminal: `text` broken at spaces into lines of at most `width` columns (a
// longer word stays whole); a label column of 12 and the text wrapped to kTerminalWidth.
inline constexpr std::size_t kTerminalWidth = 90;
std::vector<std::string> WrapText(const std::string& text, std::size_t width);
void PrintField(const std::string& label, const std::string& text);
// A planner message split at its top-level "; " (not inside parentheses or brackets).
std::vector<std::string> SplitTopLevel(const std::string& message);
// The end of every --help: the exit codes and the given examples.
std::string HelpFooter(const std::vector<std::string>& examples);
// `text` with every byte that is not part of a valid UTF-8 sequence written as \xNN: messages
// quote file names, header keywords and YAML scalars, and the JSON writer accepts UTF-8 only.
std::string ValidUtf8(std::string_view text);
// The one way JSON reaches stdout or a file: compact (indent < 0) or indented, never throwing
// on a string that is not UTF-8 (such bytes become U+FFFD).
std::string JsonText(const nlohmann::json& j, int indent = -1);

// Parses "a,b,c" into exactly n finite numbers; throws CliError naming `what`.
std::vector<double> ParseNumbers(const std::string& text, std::size_t n, const std::string& what);

// Registration of each subcommand; each returns the exit code through `exit_code`.
void RegisterScenarioCommand(CLI::App& app, int& exit_code);
void RegisterPlanCommands(CLI::App& app, int& exit_code);
void RegisterVerifyCommand(CLI::App& app, int& exit_code);
void RegisterBenchCommand(CLI::App& app, int& exit_code);
void RegisterFlyCommand(CLI::App& app, int& exit_code);

}  // namespace needle::cli

namespace needle::cli {

// Runs a subcommand body; an error becomes one log line (stderr), with --json an error
// summary on stdout, and the matching exit code. Nothing escapes as a crash.
int RunGuarded(bool json, const std::function<int()>& body);

// Trajectory files are the library's (needle/io/trajectory_file.hpp); the CLI adds the
// scenario a plan was made in to them. `text` parsed as JSON; a syntax error or a number beyond double's range is a CliError
// (kInvalidInput) naming `name`.
nlohmann::json ParseJson(const std::string& text, const std::string& name);
void WriteTextFile(const std::string& path, const std::string& text);
std::string ReadTextFile(const std::string& path);

}  // namespace needle::cli
