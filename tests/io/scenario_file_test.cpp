// Scenario files: the shipped scenarios load, cloud-file scenarios materialise, and every
// malformed file gives an IoError naming the file, the key and the problem.
#include "needle/io/scenario_file.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "io/test_files.hpp"
#include "needle/io/point_cloud_io.hpp"

namespace needle {
namespace {

using test::WriteFile;

TEST(ScenarioFile, EveryShippedScenarioLoadsAndMaterialises) {
  const std::filesystem::path dir = std::filesystem::path(NEEDLE_SOURCE_DIR) / "scenarios";
  const std::vector<std::string> expected = {"aggressive", "forest",    "gap_0.50",  "gap_0.65", "gap_0.80",
                                             "office",     "window_35", "window_45", "window_55"};
  std::vector<std::string> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string stem = entry.path().stem().string();
    found.push_back(stem);
    SCOPED_TRACE(stem);
    const ScenarioSpec spec = LoadScenarioFile(entry.path().string());
    EXPECT_EQ(spec.name, stem);
    const auto* g = std::get_if<GeneratorSource>(&spec.source);
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(stem.rfind(g->name, 0), 0u);  // file named after its generator
    EXPECT_EQ(spec.body.half_extents(), Eigen::Vector3d(0.35, 0.35, 0.075));
    EXPECT_EQ(spec.limits.max_jerk_mps3, 60.0);
    if (g->name == "gap") { EXPECT_EQ(g->parameters.gap_width_m, std::stod(stem.substr(4))); }
    if (g->name == "window") { EXPECT_EQ(g->parameters.window_angle_deg, std::stod(stem.substr(7))); }
    const Scenario s = MaterialiseScenario(spec);
    EXPECT_EQ(s.name, stem);
    EXPECT_FALSE(s.cloud.empty());
    EXPECT_FALSE(s.ground_truth.empty());
    if (spec.start) { EXPECT_EQ(s.start, *spec.start); }
  }
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, expected);
}

TEST(ScenarioFile, GeneratorStartAndGoalOverrideAndPlannerIsKept) {
  const std::string path = WriteFile("s.yaml",
                                     "name: custom\n"
                                     "generator: {name: forest, seed: 7, forest_obstacles: 10, resolution_m: 0.2}\n"
                                     "start: [2, 10, 1.5]\n"
                                     "body:\n  vertices: [[0.3,0.3,0], [-0.3,0.3,0], [0,-0.3,0], [0,0,0.1]]\n"
                                     "limits: {max_velocity_mps: 4, max_tilt_rad: 1.0}\n"
                                     "planner:\n  search: {rho: 4.5, tau_s: 0.2}\n  mode: hierarchical\n");
  const ScenarioSpec spec = LoadScenarioFile(path);
  const auto& g = std::get<GeneratorSource>(spec.source);
  EXPECT_EQ(g.parameters.seed, 7u);
  EXPECT_EQ(g.parameters.forest_obstacles, 10);
  EXPECT_EQ(spec.body.vertices().size(), 4u);
  EXPECT_EQ(spec.limits.max_velocity_mps, 4.0);
  EXPECT_EQ(spec.limits.max_acceleration_mps2, VehicleLimits{}.max_acceleration_mps2);
  const YAML::Node planner = YAML::Load(spec.planner_yaml);
  EXPECT_EQ(planner["search"]["rho"].as<double>(), 4.5);
  EXPECT_EQ(planner["mode"].as<std::string>(), "hierarchical");
  const Scenario s = MaterialiseScenario(spec);
  EXPECT_EQ(s.start, Eigen::Vector3d(2, 10, 1.5));
  EXPECT_EQ(s.goal, Eigen::Vector3d(39, 10, 1.5));  // the generator's
  EXPECT_EQ(s.resolution_m, 0.2);
  ScenarioParameters p;
  p.seed = 7;
  p.forest_obstacles = 10;
  p.resolution_m = 0.2;
  EXPECT_EQ(s.cloud, GenerateScenario("forest", p).cloud);
  EXPECT_TRUE(LoadScenarioFile(WriteFile("n.yaml", "name: n\ngenerator: {name: gap}\n")).planner_yaml.empty());
}

TEST(ScenarioFile, CloudFilesMaterialiseWithDerivedOrGivenBounds) {
  const std::vector<Eigen::Vector3d> pts = {{1, 2, 0.5}, {3, -1, 2}, {0.5, 0.5, 0.5}};
  WritePcd((test::TestDir() / "room.pcd").string(), pts, PcdEncoding::kBinary, PcdScalar::kFloat64);
  const std::string path = WriteFile("c.yaml",
                                     "name: room\ncloud: {path: room.pcd, resolution_m: 0.05}\n"
                                     "start: [0, 0, 1]\ngoal: [4, 0, 1]\n");
  const ScenarioSpec spec = LoadScenarioFile(path);
  EXPECT_EQ(std::get<CloudSource>(spec.source).path, (test::TestDir() / "room.pcd").lexically_normal().string());
  const Scenario s = MaterialiseScenario(spec);
  EXPECT_EQ(s.cloud, pts);
  EXPECT_TRUE(s.ground_truth.empty());
  EXPECT_EQ(s.resolution_m, 0.05);
  // CloudBounds: the cloud's voxels and one more, grown by whole voxels to give start and
  // goal a metre of room (x: 29 voxels below, 39 above; z: 9 below), so that the points
  // stay at voxel centres.
  EXPECT_TRUE(s.bounds.min().isApprox(Eigen::Vector3d(-1.025, -1.075, -0.025))) << s.bounds.min().transpose();
  EXPECT_TRUE(s.bounds.max().isApprox(Eigen::Vector3d(5.025, 2.075, 2.075))) << s.bounds.max().transpose();
  EXPECT_EQ(s.start, Eigen::Vector3d(0, 0, 1));

  const std::string given = WriteFile("g.yaml",
                                      "name: room\ncloud:\n  path: " + (test::TestDir() / "room.pcd").string() +
                                          "\n  bounds: {min: [-5, -5, 0], max: [5, 5, 3]}\nstart: [0, 0, 1]\ngoal: [4, 0, 1]\n");
  const Scenario b = MaterialiseScenario(LoadScenarioFile(given));
  EXPECT_EQ(b.bounds.min(), Eigen::Vector3d(-5, -5, 0));
  EXPECT_EQ(b.bounds.max(), Eigen::Vector3d(5, 5, 3));
  EXPECT_EQ(b.resolution_m, CloudSource::kDefaultResolutionM);

  WriteFile("empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
  const std::string empty = WriteFile("e.yaml", "name: e\ncloud: {path: empty.ply}\nstart: [0,0,1]\ngoal: [1,0,1]\n");
  try {
    MaterialiseScenario(LoadScenarioFile(empty));
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("cloud.bounds"), std::string::npos) << e.what();
  }
  const std::string missing = WriteFile("m.yaml", "name: e\ncloud: {path: nothere.pcd}\nstart: [0,0,1]\ngoal: [1,0,1]\n");
  EXPECT_THROW(MaterialiseScenario(LoadScenarioFile(missing)), IoError);
}

TEST(ScenarioFile, MalformedFilesNameTheKeyAndProblem) {
  const std::string ok_gen = "generator: {name: gap}\n";
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"name: [unclosed\n", {"malformed YAML", ":1:"}},
      {"- a\n- b\n", {"top level"}},
      {"nmae: x\n" + ok_gen, {"nmae", "unknown key"}},
      {ok_gen, {"name", "required"}},
      {"name: ''\n" + ok_gen, {"name", "non-empty"}},
      {"name: x\n", {"exactly one of generator or cloud"}},
      {"name: x\n" + ok_gen + "cloud: {path: a.pcd}\n", {"exactly one of generator or cloud"}},
      {"name: x\ngenerator: {name: jungle}\n", {"generator.name", "unknown generator 'jungle'"}},
      {"name: x\ngenerator: {seed: 1}\n", {"generator.name", "required"}},
      {"name: x\ngenerator: {name: gap, gap_widht_m: 0.5}\n", {"generator.gap_widht_m", "unknown key", "line 2"}},
      {"name: x\ngenerator: {name: gap, gap_width_m: wide}\n", {"generator.gap_width_m", "expected a number"}},
      {"name: x\ngenerator: {name: gap, gap_width_m: -0.5}\n", {"generator.gap_width_m", "> 0"}},
      {"name: x\ngenerator: {name: gap, gap_width_m: 9}\n", {"generator", "gap_width_m must be in"}},
      {"name: x\ngenerator: {name: gap, resolution_m: .nan}\n", {"generator.resolution_m", "finite"}},
      {"name: x\ngenerator: {name: gap, seed: -1}\n", {"generator.seed", "non-negative"}},
      {"name: x\ngenerator: {name: forest, forest_obstacles: 1.5}\n", {"generator.forest_obstacles", "integer"}},
      {"name: x\ngenerator: gap\n", {"generator", "mapping"}},
      {"name: x\n" + ok_gen + "start: [0, 1]\n", {"start", "3 numbers"}},
      {"name: x\n" + ok_gen + "start: abc\n", {"start", "3 numbers"}},
      {"name: x\n" + ok_gen + "goal: [0, .inf, 1]\n", {"goal[1]", "finite"}},
      {"name: x\n" + ok_gen + "body: {cuboid: [0.3, 0, 0.1]}\n", {"body.cuboid[1]", "> 0"}},
      {"name: x\n" + ok_gen + "body: {cuboid: [0.3, 0.3]}\n", {"body.cuboid", "3 half-lengths"}},
      {"name: x\n" + ok_gen + "body: {}\n", {"body", "exactly one of cuboid or vertices"}},
      {"name: x\n" + ok_gen + "body: {vertices: [[0,0,0],[1,0,0]]}\n", {"body.vertices"}},
      {"name: x\n" + ok_gen + "body: {sphere: 1}\n", {"body.sphere", "unknown key"}},
      {"name: x\n" + ok_gen + "limits: {max_velocity: 3}\n", {"limits.max_velocity", "unknown key"}},
      {"name: x\n" + ok_gen + "limits: {max_velocity_mps: .nan}\n", {"limits.max_velocity_mps", "finite"}},
      {"name: x\n" + ok_gen + "limits: {max_velocity_mps: -3}\n", {"limits", "max_velocity_mps"}},
      {"name: x\n" + ok_gen + "planner: [1, 2]\n", {"planner", "mapping"}},
      {"name: x\ncloud: {path: a.pcd}\n", {"start/goal", "required with a cloud"}},
      {"name: x\ncloud: {path: a.pcd, resolution_m: 0}\nstart: [0,0,0]\ngoal: [1,1,1]\n", {"cloud.resolution_m", "> 0"}},
      {"name: x\ncloud: {resolution_m: 0.1}\nstart: [0,0,0]\ngoal: [1,1,1]\n", {"cloud.path", "required"}},
      {"name: x\ncloud: {path: a.pcd, bounds: {min: [0,0,0], max: [1,0,1]}}\nstart: [0,0,0]\ngoal: [1,1,1]\n",
       {"cloud.bounds", "max must exceed min"}},
      {"name: x\ncloud: {path: a.pcd, bounds: {min: [0,0,0]}}\nstart: [0,0,0]\ngoal: [1,1,1]\n", {"cloud.bounds", "both"}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].first);
    const std::string path = WriteFile("bad" + std::to_string(i) + ".yaml", cases[i].first);
    try {
      LoadScenarioFile(path);
      ADD_FAILURE() << "accepted";
    } catch (const IoError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      for (const std::string& fragment : cases[i].second) {
        EXPECT_NE(message.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << message;
      }
    }
  }
  EXPECT_THROW(LoadScenarioFile((test::TestDir() / "none.yaml").string()), IoError);
}

}  // namespace
}  // namespace needle
