// Vehicle file: defaults, round trip, derived figures, and clear errors for bad files.
#include "needle/sim/vehicle_params.hpp"

#include <gtest/gtest.h>

#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "needle/core/constants.hpp"

namespace needle {
namespace {

const std::string kDefaultFile = std::string(NEEDLE_SOURCE_DIR) + "/vehicles/default.yaml";

// Every leaf key of the vehicle file, dotted, as the errors name them.
const std::vector<std::string> kLeafKeys = {
    "mass_kg", "inertia_kgm2", "body_half_extents_m", "rotor.arm_length_m",
    "rotor.thrust_coefficient_n_per_radps2", "rotor.drag_torque_ratio_m", "rotor.min_speed_radps",
    "rotor.max_speed_radps", "rotor.time_constant_s", "aero.rotor_drag_horizontal_nspm",
    "aero.rotor_drag_vertical_nspm", "aero.body_drag_ns2pm2", "rate_controller.rate_hz",
    "rate_controller.gain_per_s", "command_latency_s", "estimate_noise.position_std_m",
    "estimate_noise.velocity_std_mps", "estimate_noise.attitude_std_rad",
    "estimate_noise.body_rate_std_radps", "estimate_noise.accelerometer_std_mps2", "wind.mean_mps", "wind.gust_std_mps",
    "wind.gust_time_constant_s"};

std::string LeafName(const std::string& dotted) {
  const auto dot = dotted.rfind('.');
  return dot == std::string::npos ? dotted : dotted.substr(dot + 1);
}

// The YAML text without the line of `leaf` (the emitter writes one key per line).
std::string WithoutLine(const std::string& text, const std::string& leaf) {
  std::istringstream in(text);
  std::string line, out;
  int removed = 0;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(' ');
    if (first != std::string::npos && line.compare(first, leaf.size() + 1, leaf + ":") == 0) {
      ++removed;
      continue;
    }
    out += line + "\n";
  }
  EXPECT_EQ(removed, 1) << leaf;
  return out;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

template <typename Exception>
std::string ErrorOf(const std::string& text) {
  try {
    ParseVehicleParams(text);
  } catch (const Exception& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

TEST(VehicleParams, DefaultFileMatchesTheBuiltInDefaults) {
  const VehicleParams loaded = LoadVehicleParams(kDefaultFile);
  EXPECT_EQ(loaded, VehicleParams{});
  EXPECT_EQ(VehicleParams{}.Validate(), "");
}

TEST(VehicleParams, DefaultVehicleHasThrustToWeightAboutThree) {
  const VehicleParams p;
  EXPECT_GT(p.ThrustToWeight(), 2.9);
  EXPECT_LT(p.ThrustToWeight(), 3.1);
  EXPECT_NEAR(p.ThrustToWeight(), 4 * 3.2e-6 * 1500.0 * 1500.0 / (0.98 * kGravity), 1e-12);
  // Hover speed: four rotors carry the weight.
  const double w = p.HoverRotorSpeedRadps();
  EXPECT_NEAR(4 * p.rotor.thrust_coefficient_n_per_radps2 * w * w, p.mass_kg * kGravity, 1e-9);
  EXPECT_LT(w, p.rotor.max_speed_radps);
}

TEST(VehicleParams, YamlRoundTripsExactlyForRandomVehicles) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    VehicleParams p;
    p.mass_kg *= scale(rng);
    p.inertia_kgm2 *= scale(rng);
    p.body_half_extents_m.x() *= scale(rng);
    p.rotor.arm_length_m *= scale(rng);
    p.rotor.drag_torque_ratio_m *= scale(rng);
    p.rotor.max_speed_radps *= 1.0 + scale(rng);
    p.rotor.time_constant_s *= scale(rng);
    p.aero.rotor_drag_horizontal_nspm *= scale(rng);
    p.aero.body_drag_ns2pm2 *= scale(rng);
    p.rate_controller.gain_per_s *= scale(rng);
    p.command_latency_s = 0.01 * scale(rng);
    p.estimate_noise.attitude_std_rad = 0.01 * scale(rng);
    p.wind.mean_mps = Eigen::Vector3d(scale(rng), -scale(rng), 0.1 * scale(rng));
    p.wind.gust_std_mps = scale(rng);
    ASSERT_EQ(p.Validate(), "");
    EXPECT_EQ(ParseVehicleParams(VehicleParamsToYaml(p)), p) << VehicleParamsToYaml(p);
  }
}

TEST(VehicleParams, EveryMissingKeyIsNamed) {
  const std::string text = VehicleParamsToYaml(VehicleParams{});
  for (const std::string& key : kLeafKeys) {
    const std::string error = ErrorOf<std::runtime_error>(WithoutLine(text, LeafName(key)));
    EXPECT_NE(error.find("missing key '" + key + "'"), std::string::npos) << error;
  }
}

TEST(VehicleParams, OutOfRangeValuesAreNamed) {
  const std::string text = VehicleParamsToYaml(VehicleParams{});
  const std::string negative_mass = Replace(text, "mass_kg: 0.97999999999999998", "mass_kg: -1");
  std::string error = ErrorOf<std::invalid_argument>(negative_mass);
  EXPECT_NE(error.find("mass_kg"), std::string::npos) << error;

  const std::string nan_tau = Replace(text, "time_constant_s: 0.029999999999999999",
                                      "time_constant_s: .nan");
  error = ErrorOf<std::invalid_argument>(nan_tau);
  EXPECT_NE(error.find("rotor.time_constant_s"), std::string::npos) << error;

  const std::string weak = Replace(text, "max_speed_radps: 1500", "max_speed_radps: 700");
  error = ErrorOf<std::invalid_argument>(weak);
  EXPECT_NE(error.find("thrust-to-weight"), std::string::npos) << error;

  const std::string not_a_number = Replace(text, "mass_kg: 0.97999999999999998", "mass_kg: heavy");
  error = ErrorOf<std::runtime_error>(not_a_number);
  EXPECT_NE(error.find("'mass_kg' must be a number"), std::string::npos) << error;

  error = ErrorOf<std::runtime_error>(text + "mass_lb: 2.2\n");
  EXPECT_NE(error.find("unknown key 'mass_lb'"), std::string::npos) << error;

  error = ErrorOf<std::runtime_error>(Replace(text, "rate_hz:", "rate_hertz:"));
  EXPECT_NE(error.find("rate_controller.rate_hz"), std::string::npos) << error;

  error = ErrorOf<std::runtime_error>("mass_kg: [1, 2");
  EXPECT_NE(error.find("YAML syntax error"), std::string::npos) << error;
}

TEST(VehicleParams, ValidateNamesEachBrokenField) {
  VehicleParams p;
  p.inertia_kgm2.z() = 10.0;
  EXPECT_NE(p.Validate().find("triangle"), std::string::npos);
  p = {};
  p.rotor.min_speed_radps = 1000.0;  // idle thrust above the weight
  EXPECT_NE(p.Validate().find("rotor.min_speed_radps"), std::string::npos);
  p = {};
  p.command_latency_s = -0.01;
  EXPECT_NE(p.Validate().find("command_latency_s"), std::string::npos);
  p = {};
  p.wind.mean_mps.x() = std::numeric_limits<double>::infinity();
  EXPECT_NE(p.Validate().find("wind.mean_mps"), std::string::npos);
}

TEST(VehicleParams, MissingFileIsAClearError) {
  try {
    LoadVehicleParams("/nonexistent/vehicle.yaml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace needle
