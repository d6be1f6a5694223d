#pragma once
// Trajectory files: JSON, format "needle-trajectory-2".
//
//   {"format": "needle-trajectory-2", "start_yaw_rad": 0.0,
//    "segments": [{"duration_s": 0.4, "type": "pos" | "att", "corridor_index": 3,
//                  "coefficients": [[x0, x1, ...], [y0, ...], [z0, ...]],   # c_k of t^k, local time
//                  "yaw_coefficients": [y0, y1, y2, y3]}, ...]}               # the yaw, a cubic
//
// Every double is written exactly (shortest round trip), so a file read back is the same
// trajectory to the bit. needle-trajectory-1 files (no yaw_coefficients; the yaw follows the
// heading from start_yaw_rad) are read too. Members other than these are ignored, so a caller
// may add its own (the CLI names the scenario a plan was made in).
//
// Reading checks every field: a missing or mistyped member, a non-finite number, a
// coefficient beyond +-1e6, more than 16 coefficients per axis, a segment longer than 1e4 s or
// a trajectory longer than 1e4 s throw IoError "<origin>: segment <i>: <member>: <problem>";
// text that is not JSON throws IoError "'<origin>' is not valid JSON: ...".
#include <string>

#include "needle/core/trajectory.hpp"
#include "needle/io/io_error.hpp"

namespace needle {

struct TrajectoryFile {
  Trajectory trajectory;
  double start_yaw_rad = 0.0;  // the yaw at rest before departure; the heading fallback of -1 files
};

// The file's text, indented by one space per level.
std::string TrajectoryToJson(const Trajectory& trajectory, double start_yaw_rad);
// `origin` names the text's source in messages.
TrajectoryFile TrajectoryFromJson(const std::string& text, const std::string& origin);

// Throws IoError naming the file when it cannot be written or read.
void WriteTrajectoryFile(const std::string& path, const Trajectory& trajectory, double start_yaw_rad);
TrajectoryFile ReadTrajectoryFile(const std::string& path);

}  // namespace needle
