#pragma once

#include <numbers>

namespace needle {

// Standard gravity, m/s^2; the world z axis points up.
inline constexpr double kGravity = 9.81;

// Degrees to radians (options given in degrees).
inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

}  // namespace needle
