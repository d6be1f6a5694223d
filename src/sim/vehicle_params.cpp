#include "needle/sim/vehicle_params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "needle/core/constants.hpp"

namespace needle {
namespace {

constexpr int kRotorCount = 4;

bool Finite(double x) { return std::isfinite(x); }
bool Positive(double x) { return std::isfinite(x) && x > 0.0; }
bool NonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

std::string Num(double x) {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  out << x;
  return out.str();
}

std::string MustBePositive(std::string_view key, double x) {
  return std::string(key) + " must be finite and > 0 (got " + Num(x) + ")";
}
std::string MustBeNonNegative(std::string_view key, double x) {
  return std::string(key) + " must be finite and >= 0 (got " + Num(x) + ")";
}

// Reads one YAML mapping strictly: every requested key must exist, and Finish() rejects the
// keys nobody asked for. `path` is the dotted prefix used in error messages.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path) : node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) {
      throw std::runtime_error("vehicle file: '" + (path_.empty() ? "<root>" : path_) +
                               "' must be a mapping");
    }
  }

  std::string Key(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  YAML::Node Get(std::string_view key) {
    known_.emplace_back(key);
    const YAML::Node child = node_[std::string(key)];
    if (!child) throw std::runtime_error("vehicle file: missing key '" + Key(key) + "'");
    return child;
  }

  double Double(std::string_view key) {
    const YAML::Node child = Get(key);
    try {
      return child.as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error("vehicle file: key '" + Key(key) + "' must be a number" + Line(child));
    }
  }

  Eigen::Vector3d Vector3(std::string_view key) {
    const YAML::Node child = Get(key);
    if (!child.IsSequence() || child.size() != 3) {
      throw std::runtime_error("vehicle file: key '" + Key(key) + "' must be a list of 3 numbers" + Line(child));
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      try {
        v(i) = child[i].as<double>();
      } catch (const YAML::Exception&) {
        throw std::runtime_error("vehicle file: key '" + Key(key) + "' must be a list of 3 numbers" + Line(child));
      }
    }
    return v;
  }

  MapReader Section(std::string_view key) { return MapReader(Get(key), Key(key)); }

  // Rejects the keys nobody asked for and keys given twice (yaml-cpp keeps both entries and
  // node[key] finds the first, so either reading would be a guess).
  void Finish() const {
    std::vector<std::string> seen;
    for (const auto& entry : node_) {
      if (!entry.first.IsScalar()) {
        throw std::runtime_error("vehicle file: a key of '" + (path_.empty() ? "<root>" : path_) +
                                 "' is not a plain name" + Line(entry.first));
      }
      const std::string name = entry.first.Scalar();
      bool found = false;
      for (const auto& k : known_) found = found || (k == name);
      if (!found) throw std::runtime_error("vehicle file: unknown key '" + Key(name) + "'" + Line(entry.first));
      for (const auto& k : seen) {
        if (k == name) throw std::runtime_error("vehicle file: duplicate key '" + Key(name) + "'" + Line(entry.first));
      }
      seen.push_back(name);
    }
  }

  static std::string Line(const YAML::Node& node) {
    return node.Mark().line >= 0 ? " (line " + std::to_string(node.Mark().line + 1) + ")" : "";
  }

 private:
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> known_;
};

void EmitVector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << v(0) << v(1) << v(2) << YAML::EndSeq;
}

}  // namespace

std::string VehicleParams::Validate() const {
  if (!Positive(mass_kg)) return MustBePositive("mass_kg", mass_kg);
  for (int i = 0; i < 3; ++i) {
    if (!Positive(inertia_kgm2(i))) return MustBePositive("inertia_kgm2", inertia_kgm2(i));
    if (!Positive(body_half_extents_m(i))) {
      return MustBePositive("body_half_extents_m", body_half_extents_m(i));
    }
  }
  // Principal moments of a real rigid body satisfy the triangle inequality.
  const Eigen::Vector3d& J = inertia_kgm2;
  if (J(0) + J(1) < J(2) || J(1) + J(2) < J(0) || J(0) + J(2) < J(1)) {
    return "inertia_kgm2 violates the triangle inequality of principal moments";
  }
  if (!Positive(rotor.arm_length_m)) return MustBePositive("rotor.arm_length_m", rotor.arm_length_m);
  if (!Positive(rotor.thrust_coefficient_n_per_radps2)) {
    return MustBePositive("rotor.thrust_coefficient_n_per_radps2",
                          rotor.thrust_coefficient_n_per_radps2);
  }
  if (!Positive(rotor.drag_torque_ratio_m)) {
    return MustBePositive("rotor.drag_torque_ratio_m", rotor.drag_torque_ratio_m);
  }
  if (!NonNegative(rotor.min_speed_radps)) {
    return MustBeNonNegative("rotor.min_speed_radps", rotor.min_speed_radps);
  }
  if (!Positive(rotor.max_speed_radps) || rotor.max_speed_radps <= rotor.min_speed_radps) {
    return "rotor.max_speed_radps must be finite and > rotor.min_speed_radps (got " +
           Num(rotor.max_speed_radps) + ")";
  }
  if (!Positive(rotor.time_constant_s)) {
    return MustBePositive("rotor.time_constant_s", rotor.time_constant_s);
  }
  if (ThrustToWeight() <= 1.0) {
    return "rotor.max_speed_radps and rotor.thrust_coefficient_n_per_radps2 give thrust-to-weight " +
           Num(ThrustToWeight()) + ", must be > 1 to hover";
  }
  if (kRotorCount * MinRotorThrustN() >= mass_kg * kGravity) {
    return "rotor.min_speed_radps gives an idle thrust >= weight: the vehicle cannot descend";
  }
  if (!NonNegative(aero.rotor_drag_horizontal_nspm)) {
    return MustBeNonNegative("aero.rotor_drag_horizontal_nspm", aero.rotor_drag_horizontal_nspm);
  }
  if (!NonNegative(aero.rotor_drag_vertical_nspm)) {
    return MustBeNonNegative("aero.rotor_drag_vertical_nspm", aero.rotor_drag_vertical_nspm);
  }
  if (!NonNegative(aero.body_drag_ns2pm2)) {
    return MustBeNonNegative("aero.body_drag_ns2pm2", aero.body_drag_ns2pm2);
  }
  if (!Positive(rate_controller.rate_hz)) {
    return MustBePositive("rate_controller.rate_hz", rate_controller.rate_hz);
  }
  for (int i = 0; i < 3; ++i) {
    if (!Positive(rate_controller.gain_per_s(i))) {
      return MustBePositive("rate_controller.gain_per_s", rate_controller.gain_per_s(i));
    }
  }
  if (!NonNegative(command_latency_s)) return MustBeNonNegative("command_latency_s", command_latency_s);
  if (!NonNegative(estimate_noise.position_std_m)) {
    return MustBeNonNegative("estimate_noise.position_std_m", estimate_noise.position_std_m);
  }
  if (!NonNegative(estimate_noise.velocity_std_mps)) {
    return MustBeNonNegative("estimate_noise.velocity_std_mps", estimate_noise.velocity_std_mps);
  }
  if (!NonNegative(estimate_noise.attitude_std_rad)) {
    return MustBeNonNegative("estimate_noise.attitude_std_rad", estimate_noise.attitude_std_rad);
  }
  if (!NonNegative(estimate_noise.body_rate_std_radps)) {
    return MustBeNonNegative("estimate_noise.body_rate_std_radps",
                             estimate_noise.body_rate_std_radps);
  }
  if (!NonNegative(estimate_noise.accelerometer_std_mps2)) {
    return MustBeNonNegative("estimate_noise.accelerometer_std_mps2",
                             estimate_noise.accelerometer_std_mps2);
  }
  for (int i = 0; i < 3; ++i) {
    if (!Finite(wind.mean_mps(i))) return "wind.mean_mps must be finite";
  }
  if (!NonNegative(wind.gust_std_mps)) return MustBeNonNegative("wind.gust_std_mps", wind.gust_std_mps);
  if (!Positive(wind.gust_time_constant_s)) {
    return MustBePositive("wind.gust_time_constant_s", wind.gust_time_constant_s);
  }
  return {};
}

double VehicleParams::MaxRotorThrustN() const {
  return rotor.thrust_coefficient_n_per_radps2 * rotor.max_speed_radps * rotor.max_speed_radps;
}
double VehicleParams::MinRotorThrustN() const {
  return rotor.thrust_coefficient_n_per_radps2 * rotor.min_speed_radps * rotor.min_speed_radps;
}
double VehicleParams::ThrustToWeight() const {
  return kRotorCount * MaxRotorThrustN() / (mass_kg * kGravity);
}
double VehicleParams::HoverRotorSpeedRadps() const {
  return std::sqrt(mass_kg * kGravity / (kRotorCount * rotor.thrust_coefficient_n_per_radps2));
}
double VehicleParams::MaxThrustAccMps2() const { return kRotorCount * MaxRotorThrustN() / mass_kg; }
double VehicleParams::RotorPositionOffsetM() const { return rotor.arm_length_m / std::sqrt(2.0); }

VehicleParams ParseVehicleParams(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("vehicle file: YAML syntax error: ") + e.what());
  }
  VehicleParams p;
  MapReader top(root, "");
  p.mass_kg = top.Double("mass_kg");
  p.inertia_kgm2 = top.Vector3("inertia_kgm2");
  p.body_half_extents_m = top.Vector3("body_half_extents_m");
  {
    MapReader s = top.Section("rotor");
    p.rotor.arm_length_m = s.Double("arm_length_m");
    p.rotor.thrust_coefficient_n_per_radps2 = s.Double("thrust_coefficient_n_per_radps2");
    p.rotor.drag_torque_ratio_m = s.Double("drag_torque_ratio_m");
    p.rotor.min_speed_radps = s.Double("min_speed_radps");
    p.rotor.max_speed_radps = s.Double("max_speed_radps");
    p.rotor.time_constant_s = s.Double("time_constant_s");
    s.Finish();
  }
  {
    MapReader s = top.Section("aero");
    p.aero.rotor_drag_horizontal_nspm = s.Double("rotor_drag_horizontal_nspm");
    p.aero.rotor_drag_vertical_nspm = s.Double("rotor_drag_vertical_nspm");
    p.aero.body_drag_ns2pm2 = s.Double("body_drag_ns2pm2");
    s.Finish();
  }
  {
    MapReader s = top.Section("rate_controller");
    p.rate_controller.rate_hz = s.Double("rate_hz");
    p.rate_controller.gain_per_s = s.Vector3("gain_per_s");
    s.Finish();
  }
  p.command_latency_s = top.Double("command_latency_s");
  {
    MapReader s = top.Section("estimate_noise");
    p.estimate_noise.position_std_m = s.Double("position_std_m");
    p.estimate_noise.velocity_std_mps = s.Double("velocity_std_mps");
    p.estimate_noise.attitude_std_rad = s.Double("attitude_std_rad");
    p.estimate_noise.body_rate_std_radps = s.Double("body_rate_std_radps");
    p.estimate_noise.accelerometer_std_mps2 = s.Double("accelerometer_std_mps2");
    s.Finish();
  }
  {
    MapReader s = top.Section("wind");
    p.wind.mean_mps = s.Vector3("mean_mps");
    p.wind.gust_std_mps = s.Double("gust_std_mps");
    p.wind.gust_time_constant_s = s.Double("gust_time_constant_s");
    s.Finish();
  }
  top.Finish();
  if (const std::string error = p.Validate(); !error.empty()) {
    throw std::invalid_argument("vehicle file: " + error);
  }
  return p;
}

VehicleParams LoadVehicleParams(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("vehicle file: cannot open '" + path.string() + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return ParseVehicleParams(buffer.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path.string() + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::string VehicleParamsToYaml(const VehicleParams& p) {
  YAML::Emitter out;
  out.SetDoublePrecision(std::numeric_limits<double>::max_digits10);
  out << YAML::BeginMap;
  out << YAML::Key << "mass_kg" << YAML::Value << p.mass_kg;
  out << YAML::Key << "inertia_kgm2" << YAML::Value;
  EmitVector(out, p.inertia_kgm2);
  out << YAML::Key << "body_half_extents_m" << YAML::Value;
  EmitVector(out, p.body_half_extents_m);
  out << YAML::Key << "rotor" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "arm_length_m" << YAML::Value << p.rotor.arm_length_m;
  out << YAML::Key << "thrust_coefficient_n_per_radps2" << YAML::Value
      << p.rotor.thrust_coefficient_n_per_radps2;
  out << YAML::Key << "drag_torque_ratio_m" << YAML::Value << p.rotor.drag_torque_ratio_m;
  out << YAML::Key << "min_speed_radps" << YAML::Value << p.rotor.min_speed_radps;
  out << YAML::Key << "max_speed_radps" << YAML::Value << p.rotor.max_speed_radps;
  out << YAML::Key << "time_constant_s" << YAML::Value << p.rotor.time_constant_s;
  out << YAML::EndMap;
  out << YAML::Key << "aero" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rotor_drag_horizontal_nspm" << YAML::Value << p.aero.rotor_drag_horizontal_nspm;
  out << YAML::Key << "rotor_drag_vertical_nspm" << YAML::Value << p.aero.rotor_drag_vertical_nspm;
  out << YAML::Key << "body_drag_ns2pm2" << YAML::Value << p.aero.body_drag_ns2pm2;
  out << YAML::EndMap;
  out << YAML::Key << "rate_controller" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rate_hz" << YAML::Value << p.rate_controller.rate_hz;
  out << YAML::Key << "gain_per_s" << YAML::Value;
  EmitVector(out, p.rate_controller.gain_per_s);
  out << YAML::EndMap;
  out << YAML::Key << "command_latency_s" << YAML::Value << p.command_latency_s;
  out << YAML::Key << "estimate_noise" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "position_std_m" << YAML::Value << p.estimate_noise.position_std_m;
  out << YAML::Key << "velocity_std_mps" << YAML::Value << p.estimate_noise.velocity_std_mps;
  out << YAML::Key << "attitude_std_rad" << YAML::Value << p.estimate_noise.attitude_std_rad;
  out << YAML::Key << "body_rate_std_radps" << YAML::Value << p.estimate_noise.body_rate_std_radps;
  out << YAML::Key << "accelerometer_std_mps2" << YAML::Value
      << p.estimate_noise.accelerometer_std_mps2;
  out << YAML::EndMap;
  out << YAML::Key << "wind" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "mean_mps" << YAML::Value;
  EmitVector(out, p.wind.mean_mps);
  out << YAML::Key << "gust_std_mps" << YAML::Value << p.wind.gust_std_mps;
  out << YAML::Key << "gust_time_constant_s" << YAML::Value << p.wind.gust_time_constant_s;
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace needle
