#include "needle/search/motion_primitives.hpp"

#include <stdexcept>

namespace needle {

std::vector<Eigen::Vector3d> InputLattice(double max_input, int samples_per_side) {
  if (!(max_input > 0.0) || samples_per_side < 1) {
    throw std::invalid_argument("InputLattice: max_input must be > 0 and samples_per_side >= 1");
  }
  const double step = max_input / samples_per_side;  // u_max / r (sec. 3.1)
  std::vector<Eigen::Vector3d> inputs;
  const int side = 2 * samples_per_side + 1;
  inputs.reserve(static_cast<std::size_t>(side * side * side));
  for (int z = -samples_per_side; z <= samples_per_side; ++z) {
    for (int y = -samples_per_side; y <= samples_per_side; ++y) {
      for (int x = -samples_per_side; x <= samples_per_side; ++x) {
        inputs.emplace_back(x * step, y * step, z * step);
      }
    }
  }
  return inputs;
}

SegmentPolynomial PrimitiveSegment(const State& from, const Eigen::Vector3d& input, int order,
                                   double duration_s) {
  SegmentPolynomial s;
  s.duration_s = duration_s;
  if (order == 2) {  // Eq. 16 with s = 2
    s.coefficients.resize(3, 3);
    s.coefficients.col(0) = from.position;
    s.coefficients.col(1) = from.velocity;
    s.coefficients.col(2) = 0.5 * input;
  } else if (order == 3) {  // Eq. 16 with s = 3
    s.coefficients.resize(3, 4);
    s.coefficients.col(0) = from.position;
    s.coefficients.col(1) = from.velocity;
    s.coefficients.col(2) = 0.5 * from.acceleration;
    s.coefficients.col(3) = input / 6.0;
  } else {
    throw std::invalid_argument("PrimitiveSegment: order must be 2 or 3");
  }
  return s;
}

State PrimitiveEndState(const State& from, const Eigen::Vector3d& input, int order,
                        double duration_s) {
  const double t = duration_s;
  State out;
  out.yaw = from.yaw;
  if (order == 2) {
    out.position = from.position + from.velocity * t + 0.5 * input * t * t;
    out.velocity = from.velocity + input * t;
    out.acceleration = input;
  } else {
    out.position = from.position + from.velocity * t + 0.5 * from.acceleration * t * t +
                   input * (t * t * t / 6.0);
    out.velocity = from.velocity + from.acceleration * t + 0.5 * input * t * t;
    out.acceleration = from.acceleration + input * t;
    out.jerk = input;
  }
  return out;
}

}  // namespace needle
