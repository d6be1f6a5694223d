#pragma once
// Seeded, deterministic scenario generators (same name + parameters => same scenario).
#include <cstdint>
#include <string>
#include <vector>

#include "needle/scenario/scenario.hpp"

namespace needle {

struct ScenarioParameters {
  std::uint64_t seed = 1;
  double resolution_m = 0.1;       // obstacle cloud sampling, one point per voxel
  int forest_obstacles = 150;      // forest: number of pillars and rings
  double gap_width_m = 0.65;       // gap: width of the vertical slot
  double window_angle_deg = 45.0;  // window: rotation of the window about the flight axis

  std::string Validate() const;  // empty when valid
};

// "forest", "office", "gap", "window", "aggressive".
std::vector<std::string> ScenarioNames();

// Throws std::invalid_argument for an unknown name or invalid parameters.
Scenario GenerateScenario(const std::string& name, const ScenarioParameters& parameters = {});

}  // namespace needle
