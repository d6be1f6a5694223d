// YAML scenario files (format in needle/io/scenario_file.hpp).
#include "needle/io/scenario_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>

#include "needle/io/point_cloud_io.hpp"
#include "needle/map/cloud_voxels.hpp"

namespace needle {
namespace {

// Reports problems as "<file>: <key> (line N): <problem>".
class Checker {
 public:
  explicit Checker(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& key, const YAML::Node& node, const std::string& problem) const {
    std::string where = file_ + ": " + key;
    if (node.IsDefined() && node.Mark().line >= 0) where += " (line " + std::to_string(node.Mark().line + 1) + ")";
    throw IoError(where + ": " + problem);
  }

  void Keys(const YAML::Node& node, const std::string& key, std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) Fail(key, node, "expected a mapping");
    std::vector<std::string> seen;
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) Fail(key.empty() ? "<top level>" : key, kv.first, "a key must be a plain name");
      const std::string name = kv.first.as<std::string>();
      // yaml-cpp keeps both entries of a key given twice and node[key] finds the first: which
      // one was meant is a guess, so it is an error.
      if (std::find(seen.begin(), seen.end(), name) != seen.end()) Fail(Join(key, name), kv.first, "duplicate key");
      seen.push_back(name);
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return name == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        Fail(Join(key, name), kv.first, "unknown key (allowed: " + list + ")");
      }
    }
  }

  double Number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(key, node, "expected a number");
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(key, node, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) Fail(key, node, "must be finite, got '" + node.Scalar() + "'");
    return v;
  }

  double Positive(const YAML::Node& node, const std::string& key) const {
    const double v = Number(node, key);
    if (v <= 0.0) Fail(key, node, "must be > 0, got " + node.Scalar());
    return v;
  }

  int Int(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(key, node, "expected an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      Fail(key, node, "expected an integer, got '" + node.Scalar() + "'");
    }
  }

  std::uint64_t Seed(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Scalar().empty() || node.Scalar().front() == '-') {
      Fail(key, node, "expected a non-negative integer");
    }
    try {
      return node.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      Fail(key, node, "expected a non-negative integer, got '" + node.Scalar() + "'");
    }
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Scalar().empty()) Fail(key, node, "expected a non-empty string");
    return node.Scalar();
  }

  Eigen::Vector3d Vec3(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 3) Fail(key, node, "expected a sequence of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = Number(node[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  static std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

 private:
  std::string file_;
};

GeneratorSource ParseGenerator(const Checker& c, const YAML::Node& node) {
  c.Keys(node, "generator", {"name", "seed", "resolution_m", "forest_obstacles", "gap_width_m", "window_angle_deg"});
  GeneratorSource g;
  if (!node["name"]) c.Fail("generator.name", node, "required");
  g.name = c.String(node["name"], "generator.name");
  const std::vector<std::string> names = ScenarioNames();
  if (std::find(names.begin(), names.end(), g.name) == names.end()) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    c.Fail("generator.name", node["name"], "unknown generator '" + g.name + "' (known: " + list + ")");
  }
  ScenarioParameters& p = g.parameters;
  if (node["seed"]) p.seed = c.Seed(node["seed"], "generator.seed");
  if (node["resolution_m"]) p.resolution_m = c.Positive(node["resolution_m"], "generator.resolution_m");
  if (node["forest_obstacles"]) p.forest_obstacles = c.Int(node["forest_obstacles"], "generator.forest_obstacles");
  if (node["gap_width_m"]) p.gap_width_m = c.Positive(node["gap_width_m"], "generator.gap_width_m");
  if (node["window_angle_deg"]) p.window_angle_deg = c.Number(node["window_angle_deg"], "generator.window_angle_deg");
  const std::string problem = p.Validate();
  if (!problem.empty()) c.Fail("generator", node, problem);
  return g;
}

CloudSource ParseCloud(const Checker& c, const YAML::Node& node, const std::string& file) {
  c.Keys(node, "cloud", {"path", "resolution_m", "bounds"});
  CloudSource s;
  if (!node["path"]) c.Fail("cloud.path", node, "required");
  std::filesystem::path p(c.String(node["path"], "cloud.path"));
  if (p.is_relative()) p = std::filesystem::path(file).parent_path() / p;
  s.path = p.lexically_normal().string();
  if (node["resolution_m"]) s.resolution_m = c.Positive(node["resolution_m"], "cloud.resolution_m");
  if (const YAML::Node b = node["bounds"]) {
    c.Keys(b, "cloud.bounds", {"min", "max"});
    if (!b["min"] || !b["max"]) c.Fail("cloud.bounds", b, "needs both min and max");
    const Eigen::Vector3d lo = c.Vec3(b["min"], "cloud.bounds.min"), hi = c.Vec3(b["max"], "cloud.bounds.max");
    if ((hi.array() <= lo.array()).any()) c.Fail("cloud.bounds", b, "max must exceed min on every axis");
    s.bounds = Eigen::AlignedBox3d(lo, hi);
  }
  return s;
}

BodyShape ParseBody(const Checker& c, const YAML::Node& node) {
  c.Keys(node, "body", {"cuboid", "vertices"});
  if (static_cast<bool>(node["cuboid"]) == static_cast<bool>(node["vertices"])) {
    c.Fail("body", node, "give exactly one of cuboid or vertices");
  }
  if (const YAML::Node q = node["cuboid"]) {
    if (!q.IsSequence() || q.size() != 3) c.Fail("body.cuboid", q, "expected 3 half-lengths [dx, dy, dz]");
    Eigen::Vector3d h;
    for (int i = 0; i < 3; ++i) h(i) = c.Positive(q[i], "body.cuboid[" + std::to_string(i) + "]");
    return BodyShape::Cuboid(h.x(), h.y(), h.z());
  }
  const YAML::Node v = node["vertices"];
  if (!v.IsSequence()) c.Fail("body.vertices", v, "expected a sequence of [x, y, z]");
  std::vector<Eigen::Vector3d> vertices;
  for (std::size_t i = 0; i < v.size(); ++i) vertices.push_back(c.Vec3(v[i], "body.vertices[" + std::to_string(i) + "]"));
  try {
    return BodyShape(std::move(vertices));
  } catch (const std::invalid_argument& e) {
    c.Fail("body.vertices", v, e.what());
  }
}

VehicleLimits ParseLimits(const Checker& c, const YAML::Node& node) {
  VehicleLimits l;
  const std::pair<const char*, double*> fields[] = {
      {"max_velocity_mps", &l.max_velocity_mps},       {"max_acceleration_mps2", &l.max_acceleration_mps2},
      {"max_jerk_mps3", &l.max_jerk_mps3},             {"min_thrust_acc_mps2", &l.min_thrust_acc_mps2},
      {"max_thrust_acc_mps2", &l.max_thrust_acc_mps2}, {"max_tilt_rad", &l.max_tilt_rad},
      {"max_body_rate_radps", &l.max_body_rate_radps}, {"max_yaw_rate_radps", &l.max_yaw_rate_radps}};
  c.Keys(node, "limits", {"max_velocity_mps", "max_acceleration_mps2", "max_jerk_mps3", "min_thrust_acc_mps2",
                          "max_thrust_acc_mps2", "max_tilt_rad",
                          "max_body_rate_radps", "max_yaw_rate_radps"});
  for (const auto& [key, value] : fields) {
    if (node[key]) *value = c.Number(node[key], std::string("limits.") + key);
  }
  const std::string problem = l.Validate();
  if (!problem.empty()) c.Fail("limits", node, problem);
  return l;
}

}  // namespace

ScenarioSpec LoadScenarioFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw IoError(path + ": cannot open file");
  } catch (const YAML::ParserException& e) {
    throw IoError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                  ": malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw IoError(path + ": malformed YAML: " + e.what());
  }
  const Checker c(path);
  if (!root.IsMap()) throw IoError(path + ": expected a mapping at the top level");
  c.Keys(root, "", {"name", "generator", "cloud", "start", "goal", "body", "limits", "planner"});
  ScenarioSpec spec;
  spec.file = path;
  if (!root["name"]) c.Fail("name", root, "required");
  spec.name = c.String(root["name"], "name");
  if (static_cast<bool>(root["generator"]) == static_cast<bool>(root["cloud"])) {
    c.Fail("generator/cloud", root, "give exactly one of generator or cloud");
  }
  if (root["generator"]) {
    spec.source = ParseGenerator(c, root["generator"]);
  } else {
    spec.source = ParseCloud(c, root["cloud"], path);
    if (!root["start"] || !root["goal"]) c.Fail("start/goal", root, "required with a cloud file");
  }
  if (root["start"]) spec.start = c.Vec3(root["start"], "start");
  if (root["goal"]) spec.goal = c.Vec3(root["goal"], "goal");
  if (root["body"]) spec.body = ParseBody(c, root["body"]);
  if (root["limits"]) spec.limits = ParseLimits(c, root["limits"]);
  if (const YAML::Node planner = root["planner"]) {
    if (!planner.IsMap()) c.Fail("planner", planner, "expected a mapping");
    YAML::Emitter out;
    out << planner;
    spec.planner_yaml = out.c_str();
  }
  return spec;
}

Scenario MaterialiseScenario(const ScenarioSpec& spec) {
  const std::string& file = spec.file.empty() ? spec.name : spec.file;
  Scenario s;
  if (const auto* g = std::get_if<GeneratorSource>(&spec.source)) {
    try {
      s = GenerateScenario(g->name, g->parameters);
    } catch (const std::invalid_argument& e) {
      throw IoError(file + ": generator: " + e.what());
    }
  } else {
    const CloudSource& cloud = std::get<CloudSource>(spec.source);
    if (!spec.start || !spec.goal) throw IoError(file + ": start/goal: required with a cloud file");
    if (!(cloud.resolution_m > 0.0) || !std::isfinite(cloud.resolution_m)) {
      throw IoError(file + ": cloud.resolution_m: must be finite and > 0");
    }
    s.cloud = ReadPointCloud(cloud.path);
    s.resolution_m = cloud.resolution_m;
    if (cloud.bounds) {
      s.bounds = *cloud.bounds;
    } else {
      if (s.cloud.empty()) throw IoError(file + ": cloud.bounds: required for the empty cloud " + cloud.path);
      s.bounds = CloudBounds(s.cloud, {*spec.start, *spec.goal}, cloud.resolution_m);
    }
  }
  s.name = spec.name;
  if (spec.start) s.start = *spec.start;
  if (spec.goal) s.goal = *spec.goal;
  return s;
}

}  // namespace needle
