#include "needle/io/trajectory_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

#include "io/file_bytes.hpp"

namespace needle {
namespace {

// What a loaded trajectory may hold: beyond these a file is not a flight plan, and the
// verifier's sampling (which grows with duration and speed) or the flight's log could not
// finish in any useful time.
constexpr double kMaxCoefficient = 1e6;     // |c| of any monomial coefficient
constexpr double kMaxSegmentDurationS = 1e4;
constexpr double kMaxTrajectoryDurationS = 1e4;
constexpr std::size_t kMaxCoefficientsPerAxis = 16;  // degree 15; the planners write <= 6

std::string Shortest(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// Throws IoError "<origin>: <problem>".
struct Reader {
  const std::string& origin;

  [[noreturn]] void Fail(const std::string& problem) const { throw IoError(origin + ": " + problem); }

  // A finite number at `where`.
  double Number(const nlohmann::json& value, const std::string& where) const {
    if (!value.is_number()) Fail(where + " must be a number, got " + std::string(value.type_name()));
    const double v = value.get<double>();
    if (!std::isfinite(v)) Fail(where + " must be finite");
    return v;
  }

  PolynomialSegment Segment(const nlohmann::json& seg, const std::string& where) const {
    if (!seg.is_object()) Fail(where + " must be an object");
    if (!seg.contains("coefficients")) Fail(where + ": coefficients missing");
    const auto& rows = seg["coefficients"];
    if (!rows.is_array() || rows.size() != 3 || !rows[0].is_array() || rows[0].empty() || !rows[1].is_array() ||
        !rows[2].is_array() || rows[1].size() != rows[0].size() || rows[2].size() != rows[0].size()) {
      Fail(where + ": coefficients must be 3 equal rows");
    }
    if (rows[0].size() > kMaxCoefficientsPerAxis) {
      Fail(where + ": coefficients: " + std::to_string(rows[0].size()) + " per axis, at most " +
           std::to_string(kMaxCoefficientsPerAxis));
    }
    Eigen::Matrix3Xd c(3, rows[0].size());
    for (int axis = 0; axis < 3; ++axis) {
      for (std::size_t k = 0; k < rows[0].size(); ++k) {
        const std::string field = where + ": coefficients[" + std::to_string(axis) + "][" + std::to_string(k) + "]";
        const double v = Number(rows[axis][k], field);
        if (std::abs(v) > kMaxCoefficient) {
          Fail(field + " = " + Shortest(v) + " is beyond +-" + Shortest(kMaxCoefficient));
        }
        c(axis, static_cast<Eigen::Index>(k)) = v;
      }
    }
    if (!seg.contains("duration_s")) Fail(where + ": duration_s missing");
    const double duration = Number(seg["duration_s"], where + ": duration_s");
    if (!(duration > 0.0) || duration > kMaxSegmentDurationS) {
      Fail(where + ": duration_s = " + Shortest(duration) + " must be > 0 and <= " + Shortest(kMaxSegmentDurationS) +
           " s");
    }
    std::string type = "pos";
    if (seg.contains("type")) {
      if (!seg["type"].is_string()) Fail(where + ": type must be \"pos\" or \"att\"");
      type = seg["type"].get<std::string>();
    }
    if (type != "pos" && type != "att") Fail(where + ": type must be pos or att");
    std::optional<std::size_t> corridor;
    if (seg.contains("corridor_index")) {
      if (!seg["corridor_index"].is_number_unsigned()) Fail(where + ": corridor_index must be a non-negative integer");
      corridor = seg["corridor_index"].get<std::size_t>();
    }
    try {
      PolynomialSegment segment(c, duration, type == "att" ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
                                corridor);
      if (seg.contains("yaw_coefficients")) {
        const auto& y = seg["yaw_coefficients"];
        if (!y.is_array() || y.size() != 4 ||
            !std::all_of(y.begin(), y.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
          Fail(where + ": yaw_coefficients must be 4 numbers");
        }
        const Eigen::Vector4d yaw(y[0].get<double>(), y[1].get<double>(), y[2].get<double>(), y[3].get<double>());
        if (!yaw.allFinite()) Fail(where + ": yaw_coefficients must be finite");
        segment.set_yaw(yaw);
      }
      return segment;
    } catch (const std::invalid_argument& e) {
      Fail(where + ": " + e.what());
    }
  }
};

}  // namespace

std::string TrajectoryToJson(const Trajectory& trajectory, double start_yaw_rad) {
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& s : trajectory.segments()) {
    nlohmann::json coeffs = nlohmann::json::array();
    for (int axis = 0; axis < 3; ++axis) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index k = 0; k < s.coefficients().cols(); ++k) row.push_back(s.coefficients()(axis, k));
      coeffs.push_back(row);
    }
    nlohmann::json seg = {{"duration_s", s.duration()},
                          {"type", std::string(ToString(s.type()))},
                          {"coefficients", coeffs}};
    if (s.corridor_index()) seg["corridor_index"] = *s.corridor_index();
    if (s.yaw()) seg["yaw_coefficients"] = {(*s.yaw())(0), (*s.yaw())(1), (*s.yaw())(2), (*s.yaw())(3)};
    segments.push_back(seg);
  }
  const nlohmann::json file = {
      {"format", "needle-trajectory-2"}, {"start_yaw_rad", start_yaw_rad}, {"segments", segments}};
  return file.dump(1);
}

TrajectoryFile TrajectoryFromJson(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw IoError("'" + origin + "' is not valid JSON: " + e.what());
  }
  const Reader reader{origin};
  // needle-trajectory-2 carries each segment's yaw (yaw_coefficients, a cubic in local time);
  // needle-trajectory-1 has none (its yaw follows the heading, from start_yaw_rad).
  const std::string format =
      j.is_object() && j.contains("format") && j["format"].is_string() ? j["format"].get<std::string>() : "";
  if (format != "needle-trajectory-2" && format != "needle-trajectory-1") {
    reader.Fail("not a needle trajectory file (format must be needle-trajectory-2 or needle-trajectory-1)");
  }
  TrajectoryFile file;
  file.start_yaw_rad = j.contains("start_yaw_rad") ? reader.Number(j["start_yaw_rad"], "start_yaw_rad") : 0.0;
  if (!j.contains("segments") || !j["segments"].is_array() || j["segments"].empty()) {
    reader.Fail("trajectory has no segments (segments must be a non-empty array)");
  }
  const auto& segments = j["segments"];
  double total_s = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    PolynomialSegment segment = reader.Segment(segments[i], "segment " + std::to_string(i));
    total_s += segment.duration();
    if (total_s > kMaxTrajectoryDurationS) {
      reader.Fail("the trajectory lasts more than " + Shortest(kMaxTrajectoryDurationS) + " s (segments 0.." +
                  std::to_string(i) + ")");
    }
    file.trajectory.Append(std::move(segment));
  }
  return file;
}

void WriteTrajectoryFile(const std::string& path, const Trajectory& trajectory, double start_yaw_rad) {
  std::ofstream out(path, std::ios::binary);
  out << TrajectoryToJson(trajectory, start_yaw_rad) << '\n';
  if (!out) throw IoError(path + ": cannot write file");
}

TrajectoryFile ReadTrajectoryFile(const std::string& path) {
  return TrajectoryFromJson(io_internal::ReadFileBytes(path), path);
}

}  // namespace needle
