#pragma once
// Sample times along a segment: res, 2 res, ... strictly before the end, then the end.
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace needle::internal {

// Tolerance so that a duration that is a multiple of res does not get a sliver sample.
inline constexpr double kSampleTimeSlack = 1e-9;

// Number of samples after t = 0, the end point included.
inline std::size_t NumSamplesAfterStart(double duration_s, double resolution_s) {
  const double n = std::ceil(duration_s / resolution_s - kSampleTimeSlack);
  return static_cast<std::size_t>(std::max(1.0, n));
}

// k = 1..n: the k-th sample time; the last one is exactly the duration.
inline double SampleTime(std::size_t k, std::size_t n, double duration_s, double resolution_s) {
  return k >= n ? duration_s : std::min(duration_s, static_cast<double>(k) * resolution_s);
}

}  // namespace needle::internal
