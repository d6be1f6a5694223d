#pragma once
// Outcome of a pipeline stage: an expected failure is a value, not an exception.
#include <string_view>

namespace needle {

enum class Status {
  kSuccess,
  kNoPath,
  kTimeout,
  kStartInCollision,
  kGoalInCollision,
  kInvalidInput,
};

// The stable names used in the CLI's JSON contract.
constexpr std::string_view ToString(Status status) {
  switch (status) {
    case Status::kSuccess: return "success";
    case Status::kNoPath: return "no_path";
    case Status::kTimeout: return "timeout";
    case Status::kStartInCollision: return "start_in_collision";
    case Status::kGoalInCollision: return "goal_in_collision";
    case Status::kInvalidInput: return "invalid_input";
  }
  return "invalid_input";
}

}  // namespace needle
