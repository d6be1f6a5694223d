// End-to-end tests of the needle executable: bad input gives one clear error and a
// non-zero exit, never a crash; the JSON contract holds its field names.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/run_needle.hpp"

namespace {

using needle::test::kExitInvalidInput;
using needle::test::kExitPlanningFailed;
using needle::test::kExitUnsafe;
using needle::test::RunNeedle;
using needle::test::RunResult;
using needle::test::Slurp;
using needle::test::TempFile;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  return lines;
}

TEST(Cli, HelpAndVersion) {
  EXPECT_EQ(RunNeedle("--help").exit_code, 0);
  const RunResult v = RunNeedle("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("needle"), std::string::npos);
}

// Every help screen: the usage names `needle` (not the path it was run by), no CLI11 "{false}"
// artifact, scenario flags in their own group, and the end gives the exit codes and examples.
TEST(Cli, HelpScreensNameTheToolGroupTheScenarioFlagsAndEndWithExitCodes) {
  for (const char* command : {"", "plan", "verify", "corridor", "bench", "fly", "scenario", "scenario export"}) {
    const RunResult r = RunNeedle(std::string(command) + " --help");
    ASSERT_EQ(r.exit_code, 0) << command;
    const std::string usage = std::string("Usage: needle") + (*command ? " " : "") + command;
    EXPECT_NE(r.out.find(usage), std::string::npos) << command << "\n" << r.out;
    EXPECT_EQ(r.out.find(NEEDLE_BINARY_DIR), std::string::npos) << command;
    EXPECT_EQ(r.out.find("{false}"), std::string::npos) << command;
    EXPECT_EQ(r.out.find("{true}"), std::string::npos) << command;
    const std::size_t codes = r.out.find("Exit codes: 0 success; 1 planning failed");
    ASSERT_NE(codes, std::string::npos) << command;
    const std::size_t examples = r.out.find("Examples:\n  needle ", codes);
    ASSERT_NE(examples, std::string::npos) << command;
    EXPECT_NE(r.out.find("\n  needle ", examples + 12), std::string::npos) << command << ": two examples";
    EXPECT_NE(r.out.find("3 unsafe"), std::string::npos) << command;
  }
  const RunResult plan = RunNeedle("plan --help");
  const std::size_t group = plan.out.find("\nScenario:\n");
  ASSERT_NE(group, std::string::npos) << plan.out;
  for (const char* flag : {"--map", "--start", "--goal", "--bounds", "--voxel-size-m", "--seed", "--gap-width",
                           "--window-angle", "--forest-obstacles", "--body"}) {
    EXPECT_GT(plan.out.find(std::string("  ") + flag), group) << flag;
  }
  EXPECT_NE(plan.out.find("--time-resolution-s,--res"), std::string::npos) << plan.out;
}

// --res is the short name of --time-resolution-s: both set the search's sampling.
TEST(Cli, TimeResolutionHasItsUnitAndKeepsTheShortName) {
  for (const char* flag : {"--res", "--time-resolution-s"}) {
    const RunResult a = RunNeedle(std::string("plan gap --gap-width 0.8 --json ") + flag + " 0.05");
    EXPECT_EQ(a.exit_code, 0) << flag << a.out;
    for (const char* bad : {" -1", " 0"}) {
      const RunResult r = RunNeedle(std::string("plan gap --gap-width 0.8 --json ") + flag + bad);
      EXPECT_EQ(r.exit_code, kExitInvalidInput) << flag << bad << r.out;
      EXPECT_NE(r.out.find("time_resolution_s"), std::string::npos) << flag << r.out;
    }
  }
}

// The first screen of `plan`: line 1 is the status alone, the notes are wrapped, and the
// per-run causes of refinement appear only with -v.
TEST(Cli, PlanFirstLineIsTheStatusAndDiagnosticsWaitForVerbose) {
  // The forest: refinement keeps some position-only runs as searched and says why.
  const RunResult r = RunNeedle("plan forest");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto lines = Lines(r.out);
  ASSERT_GE(lines.size(), 5u) << r.out;
  EXPECT_EQ(lines[0], "success");
  for (const auto& line : lines) EXPECT_LE(line.size(), 90u) << line;
  EXPECT_EQ(r.out.find("refine run"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(" at x1"), std::string::npos) << "per-scale causes belong to -v:\n" << r.out;
  EXPECT_NE(r.out.find("verify      collision_free yes"), std::string::npos) << r.out;
  // The forest's kept chains step in acceleration: safe, and said not to be flyable.
  EXPECT_NE(r.out.find("flyable     no: acceleration jumps by"), std::string::npos) << r.out;

  const RunResult v = RunNeedle("plan forest -v");
  ASSERT_EQ(v.exit_code, 0);
  const auto verbose = Lines(v.out);
  EXPECT_EQ(verbose[0], "success");
  for (const auto& line : verbose) EXPECT_LE(line.size(), 90u) << line;
  // -v names each run kept as searched with its causes.
  EXPECT_NE(v.out.find("refine run  segment"), std::string::npos) << v.out;
  EXPECT_NE(v.out.find(" at x1"), std::string::npos) << v.out;
  EXPECT_GT(verbose.size(), lines.size());
}

// A failed plan: the status, the reason, the time spent; no rows of zeros for what never ran.
TEST(Cli, FailedPlanShowsNoZeroFilledRows) {
  const RunResult r = RunNeedle("plan gap --start 1.5,4,1.5");
  EXPECT_EQ(r.exit_code, kExitPlanningFailed);
  const auto lines = Lines(r.out);
  ASSERT_GE(lines.size(), 3u) << r.out;
  EXPECT_EQ(lines[0], "start_in_collision");
  EXPECT_NE(lines[1].find("note"), std::string::npos);
  EXPECT_NE(lines[1].find("start"), std::string::npos);
  for (const char* absent : {"segments", "trajectory", "peaks", "nodes", "corridors", "0.000 s", "search 0.00"}) {
    EXPECT_EQ(r.out.find(absent), std::string::npos) << absent << "\n" << r.out;
  }
}

TEST(Cli, ScenarioListNamesEveryGenerator) {
  const RunResult r = RunNeedle("scenario list");
  ASSERT_EQ(r.exit_code, 0);
  for (const char* name : {"forest", "office", "gap", "window", "aggressive"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
}

TEST(Cli, ScenarioExportWritesAReadablePcd) {
  const std::string path = (std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "_gap.pcd")).string();
  const RunResult r = RunNeedle("scenario export gap --gap-width 0.5 -o " + path + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["points"].get<int>(), 1000);
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(Cli, UnknownScenarioIsInvalidInput) {
  const RunResult r = RunNeedle("plan no-such-scenario --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "invalid_input");
  EXPECT_NE(j["message"].get<std::string>().find("no-such-scenario"), std::string::npos) << j["message"];
}

TEST(Cli, NaNAndMalformedCoordinatesAreRejected) {
  for (const char* bad : {"nan,1,1", "1,2", "1,2,x", "inf,0,0"}) {
    const RunResult r = RunNeedle(std::string("plan gap --start ") + bad + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << bad;
    EXPECT_NE(r.out.find("--start"), std::string::npos) << bad << ": " << r.out;
  }
}

TEST(Cli, MalformedAndEmptyCloudFiles) {
  const std::string garbage = TempFile("needle_cli_garbage.pcd", "this is not a point cloud\n\x01\x02");
  RunResult r = RunNeedle("plan --map " + garbage + " --start 0,0,1 --goal 1,1,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_input");

  const std::string empty = TempFile("needle_cli_empty.pcd",
                                     "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                     "WIDTH 0\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA ascii\n");
  r = RunNeedle("plan --map " + empty + " --start 0,0,1 --goal 1,1,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_NE(r.out.find("empty"), std::string::npos) << r.out;

  r = RunNeedle("plan --map /no/such/file.pcd --start 0,0,1 --goal 1,1,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
}

TEST(Cli, MalformedScenarioYaml) {
  const std::string bad = TempFile("needle_cli_bad.yaml", "generator: [unclosed\n");
  const RunResult r = RunNeedle("plan " + bad + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_input");
}

TEST(Cli, StartOutsideMapOrInObstacle) {
  RunResult r = RunNeedle("plan gap --start 0,-5,1.5 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_NE(r.out.find("outside"), std::string::npos) << r.out;
  r = RunNeedle("plan gap --start 1.5,4,1.5 --json");  // inside the wall
  EXPECT_EQ(r.exit_code, kExitPlanningFailed);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "start_in_collision");
  r = RunNeedle("plan gap --goal 1.5,4,1.5 --json");
  EXPECT_EQ(r.exit_code, kExitPlanningFailed);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "goal_in_collision");
}

TEST(Cli, BadBodyIsInvalidInput) {
  const RunResult r = RunNeedle("plan gap --body 0,0.3,0.1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_NE(r.out.find("--body"), std::string::npos) << r.out;
}

TEST(Cli, PlanJsonContract) {
  const RunResult r = RunNeedle("plan gap --gap-width 0.65 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"status", "message", "method", "timing_ms", "nodes_expanded", "duration_s", "jerk_cost",
                          "corridors", "segments", "max_tilt_deg", "max_speed", "max_acc", "max_jerk", "max_acc_jump",
                          "verify"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"guide", "corridor", "search", "refine", "total"}) EXPECT_TRUE(j["timing_ms"].contains(key)) << key;
  // Keys carry their unit; the unit-less ones stay as aliases with the same value (docs/cli.md).
  for (const auto& [unit, alias] : {std::pair{"max_speed_mps", "max_speed"}, std::pair{"max_acc_mps2", "max_acc"},
                                    std::pair{"max_jerk_mps3", "max_jerk"}, std::pair{"max_acc_jump_mps2", "max_acc_jump"},
                                    std::pair{"jerk_cost_m2ps5", "jerk_cost"}}) {
    ASSERT_TRUE(j.contains(unit)) << unit;
    EXPECT_EQ(j[unit], j[alias]) << unit;
  }
  EXPECT_GT(j["max_speed_mps"].get<double>(), 1.0);
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["method"], "needle");
  EXPECT_GE(j["corridors"]["att"].get<int>(), 1);
  EXPECT_TRUE(j["verify"]["collision_free"].get<bool>());
  EXPECT_TRUE(j["verify"]["limits_ok"].get<bool>());
}

TEST(Cli, PlannerConfigSetsAnyStageOptionAndRejectsBadKeys) {
  // A valid file changes the search: the paper's single lattice (no attitude-aware lattice).
  const std::string good = TempFile("needle_cli_planner.yaml",
                                    "planner:\n  search: {att_lattice_enabled: false, region_lookahead: 1}\n"
                                    "  corridor: {att_seed_extension_m: 0.6}\n");
  RunResult r = RunNeedle("plan gap --gap-width 0.8 --planner-config " + good + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["search"]["att_expansions"], 0);
  for (const std::string& bad : {std::string("planner:\n  search: {no_such_field: 1}\n"),
                                 std::string("planner:\n  search: {heuristic_weight: .nan}\n"),
                                 std::string("planner:\n  corridor: {max_seed_length_m: abc}\n"),
                                 std::string("planner:\n  search: {region_lookahead: 0}\n"),
                                 std::string("planner: [1, 2]\n"), std::string("not_planner: {}\n")}) {
    const std::string path = TempFile("needle_cli_planner_bad.yaml", bad);
    r = RunNeedle("plan gap --planner-config " + path + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << bad << r.out;
    EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_input") << bad;
  }
  r = RunNeedle("plan gap --planner-config /no/such/planner.yaml --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
}

TEST(Cli, PlannerConfigSetsRefineOptions) {
  // Default refinement holds the limits: the JSON reports its runs and no piece beyond them.
  RunResult r = RunNeedle("plan forest --seed 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("refine")) << r.out;
  EXPECT_GE(j["refine"]["runs_refined"].get<int>(), 1);
  EXPECT_EQ(j["refine"]["pieces_over_limits"].get<int>(), 0);
  EXPECT_EQ(j["refine"]["runs"].get<int>(),
            j["refine"]["runs_refined"].get<int>() + j["refine"]["runs_split"].get<int>() +
                j["refine"]["runs_fallback"].get<int>());

  // Forest seed 1 has a span that one quintic per segment cannot refine within j_max and two
  // pieces per segment can: it is counted, and the finer pieces show in the segment count.
  r = RunNeedle("plan forest --seed 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_GE(j["refine"]["spans_in_finer_pieces"].get<int>(), 1) << r.out;
  const int finer_segments = j["segments"]["pos"].get<int>();
  const std::string one = TempFile("needle_cli_refine_one.yaml", "planner:\n  refine: {finer_pieces_per_segment: 1}\n");
  r = RunNeedle("plan forest --seed 1 --planner-config " + one + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["refine"]["spans_in_finer_pieces"].get<int>(), 0);
  EXPECT_LT(j["segments"]["pos"].get<int>(), finer_segments);
  const std::string zero = TempFile("needle_cli_refine_zero.yaml", "planner:\n  refine: {finer_pieces_per_segment: 0}\n");
  r = RunNeedle("plan gap --planner-config " + zero + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_NE(r.out.find("finer_pieces_per_segment"), std::string::npos) << r.out;

  // The paper's Eq. 25 (no limit rows) from the file, on the paper's hierarchy (the searched
  // chain kept, nothing smoothed): pieces beyond the limits, which the verifier rejects
  // (exit 3), and the plan still says what it is.
  const std::string paper = TempFile("needle_cli_refine_report.yaml",
                                     "planner:\n  refine: {limit_policy: report}\n  passage: {enabled: false}\n"
                                     "  smooth: {enabled: false}\n");
  r = RunNeedle("plan gap --gap-width 0.65 --planner-config " + paper + " --json");
  j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["refine"]["pieces_over_limits"].get<int>(), 0) << r.out;
  EXPECT_FALSE(j["verify"]["limits_ok"].get<bool>());
  EXPECT_EQ(r.exit_code, kExitUnsafe);

  // enabled: false is the map form of `refine: false`.
  const std::string off = TempFile("needle_cli_refine_off.yaml", "planner:\n  refine: {enabled: false}\n");
  r = RunNeedle("plan gap --gap-width 0.65 --planner-config " + off + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(r.out).contains("refine"));

  for (const std::string& bad : {std::string("planner:\n  refine: {limit_policy: maybe}\n"),
                                 std::string("planner:\n  refine: {d_safe_m: 0.1}\n"),
                                 std::string("planner:\n  refine: {samples_per_piece: 1}\n"),
                                 std::string("planner:\n  refine: {max_retime_scale: .nan}\n"),
                                 std::string("planner:\n  refine: [1, 2]\n")}) {
    const std::string path = TempFile("needle_cli_refine_bad.yaml", bad);
    r = RunNeedle("plan gap --planner-config " + path + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << bad << r.out;
    EXPECT_NE(nlohmann::json::parse(r.out)["message"].get<std::string>().find("refine"), std::string::npos)
        << bad << r.out;
  }
}

TEST(Cli, BaseBRunsThroughTheSameContract) {
  const RunResult r = RunNeedle("plan gap --gap-width 0.8 --method base-b --json");
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["method"], "base-b");
  // Base-B may fail to converge on a loaded machine; it must then say so, never be unsafe.
  if (r.exit_code == 0) {
    EXPECT_TRUE(j["verify"]["collision_free"].get<bool>());
    EXPECT_TRUE(j.contains("optimizer"));
  } else {
    EXPECT_EQ(r.exit_code, kExitPlanningFailed) << r.out;
  }
}

TEST(Cli, PlannedTrajectoryFileVerifiesAndTamperedOneFails) {
  const std::string path = (std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "_traj.json")).string();
  RunResult r = RunNeedle("plan gap --gap-width 0.5 --trajectory-out " + path);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = RunNeedle("verify gap --gap-width 0.5 -t " + path + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["verify"]["collision_free"].get<bool>());
  // The same trajectory through a narrower slot collides: the verifier must say so.
  r = RunNeedle("verify gap --gap-width 0.3 -t " + path + " --json");
  EXPECT_EQ(r.exit_code, kExitUnsafe) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["verify"]["collision_free"].get<bool>());
}

// `plan --trajectory-out` stores the scenario in the file; `verify -t` checks against it, an
// explicit scenario wins, and a file without one needs one named (exit 2, said why).
TEST(Cli, VerifyTakesTheScenarioTheTrajectoryFileNames) {
  const std::string path = (std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "_window.json")).string();
  RunResult r = RunNeedle("plan window --window-angle 35 --trajectory-out " + path);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto file = nlohmann::json::parse(Slurp(path));
  ASSERT_TRUE(file.contains("scenario")) << file.dump();
  EXPECT_EQ(file["scenario"]["name"], "window");
  EXPECT_DOUBLE_EQ(file["scenario"]["window_angle_deg"].get<double>(), 35.0);

  r = RunNeedle("verify -t " + path + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario_source"], "trajectory file");
  EXPECT_NE(j["scenario"].get<std::string>().find("window"), std::string::npos) << j["scenario"];
  EXPECT_TRUE(j["verify"]["collision_free"].get<bool>());
  EXPECT_EQ(j["verdict"], "safe");

  r = RunNeedle("verify -t " + path);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(Lines(r.out).at(0), "safe") << r.out;

  // A scenario option on top of the file's: the same window turned to 90 deg blocks the path.
  r = RunNeedle("verify -t " + path + " --window-angle 90 --json");
  EXPECT_EQ(r.exit_code, kExitUnsafe) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["verify"]["collision_free"].get<bool>());

  // An explicit scenario is checked instead of the file's: the window plan through the wall of gap.
  r = RunNeedle("verify gap -t " + path + " --json");
  EXPECT_EQ(r.exit_code, kExitUnsafe) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario_source"], "command line");
  EXPECT_FALSE(j["verify"]["collision_free"].get<bool>());

  // Without the field, a scenario must be named.
  auto bare = file;
  bare.erase("scenario");
  const std::string bare_path = TempFile("bare_trajectory.json", bare.dump());
  r = RunNeedle("verify -t " + bare_path + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "invalid_input");
  EXPECT_NE(j["message"].get<std::string>().find("names no scenario"), std::string::npos) << j["message"];
  r = RunNeedle("verify window --window-angle 35 -t " + bare_path + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.out;

  // A malformed field is invalid input too.
  auto broken = file;
  broken["scenario"] = nlohmann::json::array({1, 2});
  r = RunNeedle("verify -t " + TempFile("broken_trajectory.json", broken.dump()) + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
}

TEST(Cli, SlotThinnerThanTheBodyIsNoPath) {
  // 0.12 m is below the body's 0.15 m height: no attitude gets through.
  const RunResult r = RunNeedle("plan gap --gap-width 0.3 --body 0.35,0.35,0.2 --json --time-budget-ms 3000");
  EXPECT_EQ(r.exit_code, kExitPlanningFailed) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["status"] == "no_path" || j["status"] == "timeout") << j["status"];
}

std::vector<std::string> Cells(const std::string& row, char separator) {
  std::vector<std::string> cells;
  std::stringstream ss(row);
  for (std::string cell; std::getline(ss, cell, separator);) cells.push_back(cell);
  return cells;
}

std::string Trim(const std::string& s) {
  const std::size_t begin = s.find_first_not_of(' ');
  return begin == std::string::npos ? "" : s.substr(begin, s.find_last_not_of(' ') - begin + 1);
}

// `bench --markdown` (what scripts/benchmarks.sh pastes into docs/benchmarks.md) on a small
// suite: the title, the header line with date, commit, machine and the reproducing command,
// the columns, the separator row, and the same rows as the CSV of the same run.
TEST(Cli, BenchMarkdownHasHeaderColumnsAndTheCsvRows) {
  const auto dir = std::filesystem::temp_directory_path() / ("needle_bench_md_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string md = (dir / "window.md").string();
  const RunResult r = RunNeedle("bench window --repeats 1 --csv-dir " + dir.string() + " --markdown " + md +
                                " --machine 'test machine'");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto lines = Lines(Slurp(md));
  ASSERT_GE(lines.size(), 9u) << Slurp(md);
  EXPECT_EQ(lines[0], "#### Window orientations (paper Fig. 7)");
  EXPECT_EQ(lines[1], "");
  const std::regex header(
      R"(\*date 20[0-9]{2}-[01][0-9]-[0-3][0-9] [0-2][0-9]:[0-5][0-9] UTC · commit ([0-9a-f]{7,40}(\+modified)?|unknown) )"
      R"(· machine test machine · command `needle bench window --repeats 1`\*)");
  EXPECT_TRUE(std::regex_match(lines[2], header)) << lines[2];
  EXPECT_EQ(lines[3], "");

  const auto csv = Lines(Slurp((dir / "window.csv").string()));
  ASSERT_EQ(csv.size(), 4u);  // header and the three windows
  const auto columns = Cells(csv[0], ',');
  std::string expected_columns = "|";
  for (const auto& c : columns) expected_columns += " " + c + " |";
  EXPECT_EQ(lines[4], expected_columns);
  std::string separator = "|";
  for (std::size_t c = 0; c < columns.size(); ++c) separator += "---|";
  EXPECT_EQ(lines[5], separator);
  for (std::size_t i = 1; i < csv.size(); ++i) {
    const std::string& row = lines.at(5 + i);
    ASSERT_TRUE(row.size() > 2 && row.front() == '|' && row.back() == '|') << row;
    auto cells = Cells(row.substr(1, row.size() - 2), '|');
    for (auto& cell : cells) cell = Trim(cell);
    EXPECT_EQ(cells, Cells(csv[i], ',')) << row;
  }
  EXPECT_EQ(lines.size(), 6 + csv.size() - 1 + 1);  // a blank line ends the table
  EXPECT_EQ(lines.back(), "");
  std::filesystem::remove_all(dir);
}

// `fly --observer` sets the disturbance observer's time constant (reported in the mpc block);
// a negative one is invalid input, named.
TEST(Cli, FlyObserverOptionIsReportedAndChecked) {
  const RunResult on = RunNeedle("fly gap --gap-width 0.8 --json");
  ASSERT_EQ(on.exit_code, 0) << on.out << on.err;
  const RunResult off = RunNeedle("fly gap --gap-width 0.8 --observer 0 --json");
  ASSERT_EQ(off.exit_code, 0) << off.out << off.err;
  const auto a = nlohmann::json::parse(on.out), b = nlohmann::json::parse(off.out);
  EXPECT_DOUBLE_EQ(a["mpc"]["observer_time_constant_s"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(b["mpc"]["observer_time_constant_s"].get<double>(), 0.0);
  EXPECT_LT(a["tracking"]["position_rmse_m"].get<double>(), b["tracking"]["position_rmse_m"].get<double>());
  const RunResult bad = RunNeedle("fly gap --gap-width 0.8 --observer -1 --json");
  EXPECT_EQ(bad.exit_code, kExitInvalidInput);
  EXPECT_NE(bad.out.find("disturbance_observer_time_constant_s"), std::string::npos) << bad.out;
}

// An unknown environment: sensed and replanned in flight; the flown reference is verified.
TEST(Cli, FlyUnknownReplansAndVerifiesTheFlownReference) {
  const RunResult r = RunNeedle("fly forest --unknown --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["reference_source"], "replanned");
  EXPECT_GE(j["explore"]["replans_succeeded"].get<int>(), 10);
  EXPECT_LT(j["explore"]["known_points"].get<int>(), j["explore"]["world_points"].get<int>());
  EXPECT_TRUE(j["verify"]["collision_free"].get<bool>());
  EXPECT_EQ(j["contacts"]["count"].get<int>(), 0);
  const RunResult blind = RunNeedle("fly forest --unknown --sensing-range 0 --json");
  EXPECT_EQ(blind.exit_code, kExitInvalidInput);
  EXPECT_NE(blind.out.find("sensing_range_m"), std::string::npos) << blind.out;
  const RunResult both = RunNeedle("fly forest --unknown --reference plan --json");
  EXPECT_EQ(both.exit_code, kExitInvalidInput);
  const std::string cloud = TempFile("unknown.pcd",
                                     "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                     "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n5 5 1\n");
  const RunResult bare = RunNeedle("fly --map " + cloud + " --start 1,1,1 --goal 9,9,1 --unknown --json");
  EXPECT_EQ(bare.exit_code, kExitInvalidInput) << bare.out << bare.err;
  EXPECT_NE(bare.out.find("ground-truth"), std::string::npos) << bare.out;
}

}  // namespace
