// Hostile input to the needle executable: every case ends with a clear message and the exit
// code its contract names, never a crash, a hang or a second JSON object; memory and time go
// with the map's voxels, not its points or its numbers.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cli/run_needle.hpp"

namespace {

using needle::test::kExitInvalidInput;
using needle::test::kExitPlanningFailed;
using needle::test::kExitUnsafe;
using needle::test::RunNeedle;
using needle::test::RunResult;
using needle::test::TempFile;

// stdout as exactly one JSON object on one line (what --json promises), or a test failure.
nlohmann::json OneObject(const RunResult& r) {
  const std::string& out = r.out;
  EXPECT_FALSE(out.empty()) << r.err;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "more than one line on stdout:\n" << out;
  nlohmann::json j = nlohmann::json::parse(out, nullptr, /*allow_exceptions=*/false);
  EXPECT_TRUE(j.is_object()) << out;
  if (!j.is_object()) return nlohmann::json::object();
  EXPECT_TRUE(j.contains("status") && j.contains("message")) << out;
  return j;
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A plan was made: exit 0, or 3 when the verifier rejects it (not what these tests are about).
void ExpectPlanned(const RunResult& r, const nlohmann::json& j) {
  EXPECT_EQ(j["status"], "success") << r.out << r.err;
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == kExitUnsafe) << r.exit_code << r.err;
}

std::string PcdHeader(std::size_t points, const std::string& extra = "") {
  std::ostringstream h;
  h << "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << points
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points << "\n" << extra << "DATA ascii\n";
  return h.str();
}

std::string AsciiPcd(const std::vector<std::array<double, 3>>& points) {
  std::ostringstream s;
  s.precision(17);
  s << PcdHeader(points.size());
  for (const auto& p : points) s << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  return s.str();
}

// A closed room of 0.1 m voxels, x in [-3, 3], y in [-2.5, 2.5], floor and ceiling included,
// its floor under the origin (where the simulator first places the vehicle).
std::string RoomPcd() {
  std::vector<std::array<double, 3>> points;
  for (int i = -30; i <= 30; ++i)
    for (int j = -25; j <= 25; ++j)
      for (int k = 0; k < 30; ++k) {
        if (i == -30 || i == 30 || j == -25 || j == 25 || k == 0 || k == 29) {
          points.push_back({0.1 * i, 0.1 * j, 0.05 + 0.1 * k});
        }
      }
  return AsciiPcd(points);
}

// item 3: FCL crashed on a cloud point with a huge coordinate (one box per point).
TEST(Reliability, HugeCoordinateOutsideTheBoundsIsDroppedAndSaidSo) {
  const std::string cloud = TempFile("huge.pcd", AsciiPcd({{5, 5, 1}, {2e154, 0, 0}, {5, 5.05, 1}}));
  RunResult r = RunNeedle("plan --map " + cloud + " --bounds 0,0,0,10,10,3 --start 1,1,1 --goal 9,9,1 --json");
  ExpectPlanned(r, OneObject(r));
  EXPECT_TRUE(Contains(r.err, "1 of 3 points lie outside the bounds")) << r.err;
  // Without --bounds the cloud's box is the map: far too many voxels, refused at once.
  r = RunNeedle("plan --map " + cloud + " --start 1,1,1 --goal 9,9,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out << r.err;
  const std::string message = OneObject(r)["message"];
  EXPECT_TRUE(Contains(message, "--bounds") && Contains(message, "--resolution")) << message;
  r = RunNeedle("verify --map " + cloud + " --start 1,1,1 --goal 9,9,1 -t /no/such.json --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
}

// item 4: a message quoting bytes that are not UTF-8 aborted the JSON writer.
TEST(Reliability, NonUtf8BytesInMessagesGiveValidJson) {
  const std::string bad = TempFile("bad_utf8.pcd", PcdHeader(1, "BOGUS\xff\xfe 1\n") + "1 1 1\n");
  RunResult r = RunNeedle("plan --map " + bad + " --start 0,0,1 --goal 2,2,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out << r.err;
  nlohmann::json j = OneObject(r);
  EXPECT_EQ(j["status"], "invalid_input");
  EXPECT_TRUE(Contains(j["message"], "BOGUS\\xFF\\xFE")) << j["message"];
  // A YAML scalar and a file name.
  const std::string yaml = TempFile("bad_utf8.yaml", "name: x\ngenerator: {name: \"gap\xc3\x28\"}\n");
  r = RunNeedle("plan " + yaml + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out << r.err;
  EXPECT_TRUE(Contains(OneObject(r)["message"], "gap\\xC3(")) << r.out;
  const std::string named = TempFile("na\xffme.pcd", PcdHeader(1, "BOGUS 1\n") + "1 1 1\n");
  r = RunNeedle("corridor --map '" + named + "' --start 0,0,1 --goal 2,2,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out << r.err;
  EXPECT_TRUE(Contains(OneObject(r)["message"], "na\\xFFme.pcd")) << r.out;
}

// item 5: a budget too tight for the search is a timeout, never invalid options.
TEST(Reliability, TightPlanBudgetsAreTimeoutsNotInvalidInput) {
  for (const char* budget : {"0.001", "2", "8", "12", "20", "40"}) {
    const RunResult r = RunNeedle(std::string("plan forest --time-budget-ms ") + budget + " --json");
    const nlohmann::json j = OneObject(r);
    EXPECT_TRUE(j["status"] == "timeout" || j["status"] == "success") << budget << ": " << r.out;
    EXPECT_EQ(r.exit_code, j["status"] == "success" ? 0 : kExitPlanningFailed) << budget;
  }
}

TEST(Reliability, FlyUnknownShortOfTheGoalFails) {
  // The 0.3 m slot is too narrow: the flight stops in front of it, safely, but not at the goal.
  const RunResult r = RunNeedle("fly gap --gap-width 0.3 --unknown --sensing-range 2 --json");
  const nlohmann::json j = OneObject(r);
  EXPECT_EQ(j["status"], "no_path") << r.out;
  EXPECT_TRUE(Contains(j["message"], "short of the goal")) << j["message"];
  // 1, or 3 when the flown reference also fails the verifier (unsafe is the stronger verdict).
  const bool verified = j["verify"].is_object() && j["verify"]["collision_free"].get<bool>() &&
                        j["verify"]["limits_ok"].get<bool>() && (!j["verify"].contains("ok") || j["verify"]["ok"].get<bool>());
  EXPECT_EQ(r.exit_code, verified ? kExitPlanningFailed : kExitUnsafe) << r.err;
}

TEST(Reliability, FlightReportsItsDeviationAndWhatTheExitCodeJudges) {
  const RunResult r = RunNeedle("fly gap --gap-width 0.8 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json j = OneObject(r);
  ASSERT_TRUE(j.contains("deviation")) << r.out;
  EXPECT_GE(j["deviation"]["max_m"].get<double>(), j["tracking"]["position_max_m"].get<double>());
  EXPECT_GE(j["deviation"]["max_m"].get<double>(), j["deviation"]["final_m"].get<double>());
  EXPECT_TRUE(Contains(j["exit_code_judges"], "not tracking")) << j["exit_code_judges"];
  // A steady 8 m/s wind without the disturbance observer pushes the body off its reference:
  // said on stderr, and judged by the contacts only.
  const RunResult windy = RunNeedle("fly gap --gap-width 0.8 --wind-mean 8,0,0 --observer 0 --json");
  const nlohmann::json w = OneObject(windy);
  if (w["deviation"]["final_m"].get<double>() > 0.5) {
    EXPECT_TRUE(Contains(windy.err, "off its reference")) << windy.err;
  }
}

TEST(Reliability, CommandLineErrorsUnderJsonAreOneObject) {
  for (const char* args : {"plan --no-such-flag --json", "plan gap --method nope --json", "verify gap --json",
                           "fly --rate abc --json", "corridor gap --gap-width --json"}) {
    const RunResult r = RunNeedle(args);
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << args;
    EXPECT_EQ(OneObject(r)["status"], "invalid_input") << args;
  }
}

TEST(Reliability, FailedOutputFileAfterPlanningIsTheOnlyObject) {
  RunResult r = RunNeedle("plan gap --json --html /no/such/dir/page.html");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  EXPECT_TRUE(Contains(OneObject(r)["message"], "--html")) << r.out;
  r = RunNeedle("plan gap --json --trajectory-out /no/such/dir/t.json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  EXPECT_EQ(OneObject(r)["status"], "invalid_input");
  r = RunNeedle("corridor gap --json --output /no/such/dir/c.json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  EXPECT_EQ(OneObject(r)["status"], "invalid_input");
  r = RunNeedle("fly gap --gap-width 0.8 --json --log /no/such/dir/log.csv");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  EXPECT_TRUE(Contains(OneObject(r)["message"], "--log")) << r.out;
}

// item 6: budgets and sizes that ran for minutes before any budget applied.
TEST(Reliability, TimeResolutionHasAFloor) {
  for (const char* res : {"1e-9", "0", "-0.02"}) {
    const RunResult r = RunNeedle(std::string("plan forest --res ") + res + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << res;
    EXPECT_TRUE(Contains(OneObject(r)["message"], "time_resolution_s")) << r.out;
  }
}

TEST(Reliability, BodyLargerThanTheMapFailsAtOnce) {
  const RunResult r = RunNeedle("plan gap --body 100,100,100 --json");
  EXPECT_EQ(r.exit_code, kExitPlanningFailed) << r.out;
  const nlohmann::json j = OneObject(r);
  EXPECT_EQ(j["status"], "start_in_collision");
  EXPECT_TRUE(Contains(j["message"], "does not fit in the map")) << j["message"];
}

TEST(Reliability, HugeBudgetIsNoBudgetNotAnInstantTimeout) {
  // 9.3e12 ms overflowed the guide's deadline into the past.
  for (const char* budget : {"9.3e12", "1e300"}) {
    const RunResult r = RunNeedle(std::string("plan gap --time-budget-ms ") + budget + " --json");
    EXPECT_EQ(r.exit_code, 0) << budget << r.out;
    EXPECT_EQ(OneObject(r)["status"], "success") << budget;
  }
}

// item 8: memory and time per voxel.
TEST(Reliability, CloudIsReducedToVoxelsInsideTheBounds) {
  // 2000 points in two voxels of a wall, 500 far outside the bounds.
  std::vector<std::array<double, 3>> points;
  for (int i = 0; i < 1000; ++i) {
    points.push_back({5.01 + 0.00008 * i, 5.05, 1.55});
    points.push_back({5.11 + 0.00008 * i, 5.05, 1.55});
  }
  for (int i = 0; i < 500; ++i) points.push_back({-1e6 - i, 3e5, 7e4});
  const std::string cloud = TempFile("dense.pcd", AsciiPcd(points));
  const RunResult r = RunNeedle("plan --map " + cloud + " --bounds 0,0,0,10,10,3 --start 1,1,1.5 --goal 9,9,1.5 --json");
  const nlohmann::json j = OneObject(r);
  ExpectPlanned(r, j);
  EXPECT_TRUE(Contains(r.err, "500 of 2500 points lie outside the bounds")) << r.err;
  EXPECT_TRUE(Contains(r.err, "2 occupied voxels")) << r.err;
  EXPECT_TRUE(j["verify"]["collision_free"].get<bool>());
}

TEST(Reliability, TooLargeAGridIsRefusedNamingBoundsAndResolution) {
  const std::string cloud = TempFile("one.pcd", AsciiPcd({{1, 1, 1}}));
  RunResult r =
      RunNeedle("plan --map " + cloud + " --bounds 0,0,0,1000,1000,100 --resolution 0.05 --start 1,2,1 --goal 9,9,1 --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  std::string message = OneObject(r)["message"];
  EXPECT_TRUE(Contains(message, "--bounds") && Contains(message, "--resolution") && Contains(message, "voxels"))
      << message;
  const std::string yaml = TempFile("huge_map.yaml", "name: huge\ncloud:\n  path: " + cloud +
                                                         "\n  resolution_m: 0.01\n  bounds: {min: [0, 0, 0], max: "
                                                         "[500, 500, 50]}\nstart: [1, 2, 1]\ngoal: [9, 9, 1]\n");
  r = RunNeedle("plan " + yaml + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  message = OneObject(r)["message"].get<std::string>();
  EXPECT_TRUE(Contains(message, "cloud.bounds") && Contains(message, "cloud.resolution_m")) << message;
}

// item 9: allocations sized by the input.
TEST(Reliability, SettleTimeIsBounded) {
  for (const char* settle : {"1e9", "1e7", "-1"}) {
    const RunResult r = RunNeedle(std::string("fly gap --gap-width 0.8 --settle ") + settle + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << settle;
    EXPECT_TRUE(Contains(OneObject(r)["message"], "settle_s")) << r.out;
  }
}

std::string TrajectoryJson(const std::string& coefficient, const std::string& duration) {
  return R"({"format": "needle-trajectory-1", "start_yaw_rad": 0, "segments": [
    {"duration_s": 1, "type": "pos", "coefficients": [[0, 1, 0], [1, 0, 0], [1.5, 0, 0]]},
    {"duration_s": )" + duration + R"(, "type": "pos", "coefficients": [[1, )" + coefficient +
         R"(, 0], [1, 0, 0], [1.5, 0, 0]]}]})";
}

TEST(Reliability, LoadedTrajectoriesAreCheckedFieldByField) {
  struct Case {
    std::string coefficient, duration, expected;
  };
  const std::vector<Case> cases = {{"1e155", "1", "segment 1: coefficients[0][1] = 1e+155 is beyond"},
                                   {"1", "1e6", "segment 1: duration_s = 1e+06 must be > 0 and <= 10000"},
                                   {"\"fast\"", "1", "segment 1: coefficients[0][1] must be a number, got string"},
                                   {"1", "\"long\"", "segment 1: duration_s must be a number, got string"},
                                   {"1", "0", "segment 1: duration_s = 0 must be > 0"}};
  for (const Case& c : cases) {
    const std::string file = TempFile("traj_bad.json", TrajectoryJson(c.coefficient, c.duration));
    for (const char* command : {"verify gap -t ", "fly gap -t "}) {
      const RunResult r = RunNeedle(command + file + " --json");
      EXPECT_EQ(r.exit_code, kExitInvalidInput) << command << c.expected << r.out;
      EXPECT_TRUE(Contains(OneObject(r)["message"], c.expected)) << r.out;
    }
  }
  // Found by fuzzing: a number beyond double's range is the JSON library's out_of_range, not
  // its parse_error; still "not valid JSON", with the file named.
  const std::string overflow = TempFile("traj_overflow.json", TrajectoryJson("1e999", "1"));
  for (const char* command : {"verify gap -t ", "fly gap -t "}) {
    const RunResult r = RunNeedle(command + overflow + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << command;
    const std::string message = OneObject(r)["message"];
    EXPECT_TRUE(Contains(message, "traj_overflow.json' is not valid JSON")) << message;
  }
  const std::string yaw = TempFile("traj_yaw.json", R"({"format": "needle-trajectory-1", "start_yaw_rad": "north",
      "segments": [{"duration_s": 1, "coefficients": [[0, 1], [1, 0], [1.5, 0]]}]})");
  const RunResult r = RunNeedle("verify gap -t " + yaw + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "start_yaw_rad must be a number")) << r.out;
}

// item 10: fly plans what plan plans, body included.
TEST(Reliability, FlyPlansTheSamePathAsPlanForAnyBody) {
  const std::string args = "forest --seed 2 --body 0.25,0.25,0.075 --json";
  const RunResult planned = RunNeedle("plan " + args);
  const RunResult flown = RunNeedle("fly " + args);
  const nlohmann::json p = OneObject(planned), f = OneObject(flown);
  ExpectPlanned(planned, p);
  ASSERT_EQ(f["status"], "success") << flown.out;
  EXPECT_DOUBLE_EQ(p["duration_s"].get<double>(), f["duration_s"].get<double>());
  EXPECT_DOUBLE_EQ(p["jerk_cost"].get<double>(), f["jerk_cost"].get<double>());
  EXPECT_EQ(p["segments"], f["segments"]);
}

// item 11: a room as a cloud: the simulator's warnings stay off stdout, and its voxels are a
// few boxes, not one geom each.
TEST(Reliability, FlyingARoomCloudKeepsStdoutJsonAndMergesVoxels) {
  const std::string room = TempFile("room.pcd", RoomPcd());
  const RunResult r = RunNeedle("fly --map " + room + " --start -2,0,1.5 --goal 2,0,1.5 --json");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json j = OneObject(r);
  EXPECT_EQ(j["contacts"]["count"], 0);
  // 12 382 voxels: the six faces of the room are six boxes, plus a few where they meet.
  EXPECT_LE(j["flight"]["obstacle_geoms"].get<int>(), 100) << j["flight"];
  EXPECT_GT(j["flight"]["obstacle_geoms"].get<int>(), 0);
}

// item 12: the contract's gaps.
TEST(Reliability, StartFarOutsideTheMapNamesThePointAndTheBounds) {
  for (const char* command : {"plan", "fly", "corridor", "plan --method base-a"}) {
    const RunResult r = RunNeedle(std::string(command) + " gap --start 0,-50,1.5 --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << command;
    const std::string message = OneObject(r)["message"];
    EXPECT_TRUE(Contains(message, "(0, -50, 1.5)") && Contains(message, "[-3, 3] x [0, 8] x [0, 3]")) << message;
  }
}

TEST(Reliability, BaseAOnASlotItsCentreCannotPassIsNoPath) {
  // A wall at y = 4 with one free 0.1 m column of voxels: the ellipsoid's 0.075 m semi-axis
  // plus the voxels' half-diagonal does not fit.
  std::vector<std::array<double, 3>> points;
  for (int i = 0; i < 60; ++i) {
    if (i == 30) continue;
    for (double y : {3.95, 4.05})
      for (int k = 0; k < 30; ++k) points.push_back({-2.95 + 0.1 * i, y, 0.05 + 0.1 * k});
  }
  const std::string cloud = TempFile("slot10.pcd", AsciiPcd(points));
  const RunResult r = RunNeedle("plan --map " + cloud +
                                " --bounds -3,0,0,3,8,3 --start 0,1,1.5 --goal 0,7,1.5 --method base-a "
                                "--time-budget-ms 60000 --json");
  EXPECT_EQ(r.exit_code, kExitPlanningFailed) << r.out;
  const nlohmann::json j = OneObject(r);
  EXPECT_EQ(j["status"], "no_path") << r.out;
  EXPECT_TRUE(Contains(j["message"], "cannot get from start to goal")) << j["message"];
  EXPECT_EQ(j["nodes_expanded"], 0);
}

TEST(Reliability, VerifyNeedsTheWorldOfTheTrajectory) {
  const std::string file = TempFile("verify_world.json", TrajectoryJson("1", "1"));
  RunResult r = RunNeedle("verify -t " + file + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput) << r.out;
  EXPECT_TRUE(Contains(OneObject(r)["message"], "names no scenario")) << r.out;
  r = RunNeedle("verify gap -t " + file + " --json");
  EXPECT_NE(OneObject(r)["status"], "invalid_input") << r.out;
}

TEST(Reliability, SilentlyAcceptedFlagsAreRejected) {
  struct Case {
    std::string args, expected;
  };
  for (const Case& c : std::vector<Case>{{"plan forest --seed -1", "--seed"},
                                         {"plan forest --seed 1.5", "--seed"},
                                         {"plan forest --resolution 0.2", "--resolution applies to a --map"},
                                         {"plan gap --bounds 0,0,0,1,1,1", "--bounds applies to a --map"},
                                         {"plan scenarios/gap_0.65.yaml --resolution 0.05", "--resolution"},
                                         {"plan gap --res 0", "time_resolution_s"}}) {
    const RunResult r = RunNeedle(c.args + " --json");
    EXPECT_EQ(r.exit_code, kExitInvalidInput) << c.args << r.out;
    EXPECT_TRUE(Contains(OneObject(r)["message"], c.expected)) << c.args << ": " << r.out;
  }
}

TEST(Reliability, DuplicateYamlKeysAreErrorsNamingKeyAndLine) {
  const std::string scenario = TempFile("dup_scenario.yaml", "name: a\ngenerator: {name: gap}\nname: b\n");
  RunResult r = RunNeedle("plan " + scenario + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "name (line 3): duplicate key")) << r.out;

  const std::string config =
      TempFile("dup_planner.yaml", "planner:\n  search:\n    heuristic_weight: 2\n    heuristic_weight: 3\n");
  r = RunNeedle("plan gap --planner-config " + config + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "planner.search.heuristic_weight (line 4): duplicate key")) << r.out;

  const std::string in_scenario = TempFile("dup_scenario_planner.yaml",
                                           "name: a\ngenerator: {name: gap}\nplanner:\n  time_budget_ms: 100\n"
                                           "  time_budget_ms: 200\n");
  r = RunNeedle("plan " + in_scenario + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "planner.time_budget_ms (line 5): duplicate key")) << r.out;

  std::string vehicle = needle::test::Slurp(std::string(NEEDLE_SOURCE_DIR) + "/vehicles/default.yaml");
  vehicle += "mass_kg: 2.0\n";
  const std::string vehicle_file = TempFile("dup_vehicle.yaml", vehicle);
  r = RunNeedle("fly gap --vehicle " + vehicle_file + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "duplicate key 'mass_kg'")) << r.out;
}

// Found by fuzzing: a key that is a list or a map escaped the readers as yaml-cpp's own
// conversion error, naming no key.
TEST(Reliability, YamlKeysThatAreNotNamesAreErrorsWithTheLine) {
  const std::string scenario =
      TempFile("seq_key.yaml", "name: a\ngenerator: {name: gap}\nlimits: {[1, 2]: 3}\n");
  RunResult r = RunNeedle("plan " + scenario + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "limits (line 3): a key must be a plain name")) << r.out;
  const std::string config = TempFile("seq_key_planner.yaml", "planner:\n  search:\n    {a: 1}: 2\n");
  r = RunNeedle("plan gap --planner-config " + config + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "planner.search (line 3): a key must be a plain name")) << r.out;
}

TEST(Reliability, PlannerConfigErrorsNameTheLineInTheFile) {
  const std::string config =
      TempFile("line_planner.yaml", "# comment\nplanner:\n  corridor: {d_safe_m: 0.4}\n  search:\n"
                                    "    heuristic_weight: abc\n");
  RunResult r = RunNeedle("plan gap --planner-config " + config + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "planner.search.heuristic_weight (line 5)")) << r.out;
  const std::string scenario = TempFile("line_scenario.yaml", "name: a\ngenerator: {name: gap}\n\nplanner:\n"
                                                              "  search: {no_such_field: 1}\n");
  r = RunNeedle("plan " + scenario + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "planner.search.no_such_field (line 5): unknown key")) << r.out;
}

TEST(Reliability, CoplanarBodyVerticesNameTheKey) {
  const std::string scenario = TempFile("flat_body.yaml", "name: a\ngenerator: {name: gap}\nbody:\n  vertices: "
                                                          "[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]\n");
  const RunResult r = RunNeedle("plan " + scenario + " --json");
  EXPECT_EQ(r.exit_code, kExitInvalidInput);
  EXPECT_TRUE(Contains(OneObject(r)["message"], "body.vertices")) << r.out;
}

}  // namespace
