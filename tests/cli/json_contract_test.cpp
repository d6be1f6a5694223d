// The --json contract of every command that plans, flies or checks: stdout is exactly one
// JSON object (status, message), whatever happens, on built-in scenarios and on a room given
// as a point cloud; and the exit code is the one its status names.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "cli/run_needle.hpp"

namespace {

using needle::test::RunNeedle;
using needle::test::RunResult;
using needle::test::TempFile;

// 0 success (3 when the verifier or the flight says unsafe), 1 planning failed, 2 invalid input.
bool ExitCodeMatches(const std::string& status, int code) {
  if (status == "success") return code == 0 || code == needle::test::kExitUnsafe;
  if (status == "invalid_input") return code == needle::test::kExitInvalidInput;
  return code == needle::test::kExitPlanningFailed;
}

void ExpectOneObject(const std::string& args) {
  SCOPED_TRACE(args);
  const RunResult r = RunNeedle(args + " --json");
  ASSERT_FALSE(r.out.empty()) << r.err;
  ASSERT_EQ(r.out.find('\n'), r.out.size() - 1) << "not one line:\n" << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(j.is_object()) << r.out;
  ASSERT_TRUE(j.contains("status") && j["status"].is_string()) << r.out;
  ASSERT_TRUE(j.contains("message") && j["message"].is_string()) << r.out;
  EXPECT_TRUE(ExitCodeMatches(j["status"], r.exit_code)) << j["status"] << " exit " << r.exit_code << "\n" << r.err;
}

// A room of 0.1 m voxels (floor, ceiling, four walls) with a wall across its middle that has
// one doorway; the floor runs under the origin.
std::string RoomCloud() {
  std::ostringstream points;
  std::size_t n = 0;
  for (int i = -30; i <= 30; ++i)
    for (int j = -25; j <= 25; ++j)
      for (int k = 0; k < 30; ++k) {
        const bool shell = i == -30 || i == 30 || j == -25 || j == 25 || k == 0 || k == 29;
        const bool door = j >= -5 && j <= 5 && k <= 21;
        if (shell || (i == 0 && !door)) {
          points << 0.1 * i << ' ' << 0.1 * j << ' ' << 0.05 + 0.1 * k << '\n';
          ++n;
        }
      }
  std::ostringstream pcd;
  pcd << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << n
      << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA ascii\n"
      << points.str();
  return pcd.str();
}

TEST(JsonContract, PlanAndItsFailures) {
  for (const char* args : {"plan gap", "plan gap --gap-width 0.3", "plan gap --start 1.5,4,1.5",
                           "plan gap --goal 1.5,4,1.5", "plan gap --time-budget-ms 0.001", "plan no-such-scenario",
                           "plan gap --method base-b --gap-width 0.8", "plan gap --method base-a --time-budget-ms 200",
                           "plan gap --start nan,0,0", "plan --map /no/such.pcd --start 0,0,1 --goal 1,1,1"}) {
    ExpectOneObject(args);
  }
}

TEST(JsonContract, CorridorAndItsFailures) {
  for (const char* args : {"corridor gap", "corridor window", "corridor gap --gap-width 0.3",
                           "corridor gap --start 0,-9,1", "corridor --map /no/such.ply --start 0,0,1 --goal 1,1,1"}) {
    ExpectOneObject(args);
  }
}

TEST(JsonContract, VerifyAndItsFailures) {
  const std::string trajectory = TempFile("contract_traj.json", "");
  ASSERT_EQ(RunNeedle("plan gap --gap-width 0.5 --trajectory-out " + trajectory).exit_code, 0);
  const std::string garbage = TempFile("contract_garbage.json", "{\"format\": ");
  for (const std::string& args : std::vector<std::string>{"verify gap --gap-width 0.5 -t " + trajectory,
                                                         "verify gap --gap-width 0.3 -t " + trajectory,  // exit 3
                                                         "verify gap -t " + garbage, "verify gap -t /no/such.json"}) {
    ExpectOneObject(args);
  }
}

TEST(JsonContract, FlyAndItsFailures) {
  const std::string bad_vehicle = TempFile("contract_vehicle.yaml", "mass_kg: -1\n");
  for (const std::string& args : std::vector<std::string>{std::string("fly gap --gap-width 0.8"), std::string("fly gap --gap-width 0.3"),
                                  std::string("fly gap --vehicle ") + bad_vehicle,
                                  std::string("fly gap --rate 7"), std::string("fly aggressive --settle 0.5"),
                                  std::string("fly gap --gap-width 0.8 --trajectory /no/such.json")}) {
    ExpectOneObject(args);
  }
}

TEST(JsonContract, RoomCloudForEveryCommand) {
  const std::string room = TempFile("contract_room.pcd", RoomCloud());
  const std::string trajectory = TempFile("contract_room_traj.json", "");
  const std::string map = "--map " + room + " --start -2,0,1.2 --goal 2,0,1.2";
  ASSERT_EQ(RunNeedle("plan " + map + " --trajectory-out " + trajectory).exit_code, 0);
  for (const std::string& args : std::vector<std::string>{
           "plan " + map, "corridor " + map, "verify " + map + " -t " + trajectory, "fly " + map,
        "fly " + map + " -t " + trajectory, "plan " + map + " --method base-a --time-budget-ms 300",
        "plan --map " + room + " --start -2,0,1.2 --goal 9,0,1.2",  // goal outside the room's bounds
        "plan --map " + room + " --start -2,0,1.2 --goal 0,0,1.2"}) {  // goal in the middle wall
    ExpectOneObject(args);
  }
}

}  // namespace
