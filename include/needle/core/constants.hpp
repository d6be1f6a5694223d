#pragma once

namespace needle {

// Standard gravity, m/s^2; the world z axis points up.
inline constexpr double kGravity = 9.81;

}  // namespace needle
