#pragma once
#include <string_view>

namespace needle {

// Which collision model governs a region or a trajectory segment (paper sec. 3.2.1):
// position-only (a point with clearance d_safe in a Pos-SFC) or attitude-aware
// (every rotated body vertex inside an Att-SFC).
enum class SegmentType { kPositionOnly, kAttitudeAware };

constexpr std::string_view ToString(SegmentType type) {
  return type == SegmentType::kPositionOnly ? "pos" : "att";
}

}  // namespace needle
