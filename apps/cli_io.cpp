// Error channel and trajectory files of the CLI.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <new>
#include <sstream>

#include "cli_common.hpp"
#include "needle/io/io_error.hpp"

namespace needle::cli {

int RunGuarded(bool json, const std::function<int()>& body) {
  Status status = Status::kInvalidInput;
  std::string message;
  try {
    return body();
  } catch (const CliError& e) {
    status = e.status;
    message = e.what();
  } catch (const IoError& e) {
    message = e.what();
  } catch (const std::invalid_argument& e) {
    message = e.what();
  } catch (const nlohmann::json::exception& e) {
    message = std::string("malformed JSON: ") + e.what();
  } catch (const std::bad_alloc&) {
    message = "out of memory: the input asks for more memory than this machine has "
              "(a map's --bounds / --resolution, a trajectory's duration or a flight's --settle)";
  } catch (const std::exception& e) {
    message = std::string("internal error: ") + e.what();
  }
  message = ValidUtf8(message);
  spdlog::error("{}", message);
  if (json) std::printf("%s\n", JsonText(ErrorSummary(status, message)).c_str());
  return ExitCodeFor(status);
}

nlohmann::json TrajectoryToJson(const Trajectory& trajectory, double start_yaw_rad) {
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
  return {{"format", "needle-trajectory-2"}, {"start_yaw_rad", start_yaw_rad}, {"segments", segments}};
}

namespace {

// What a loaded trajectory may hold: beyond these a file is not a flight plan, and the
// verifier's sampling (which grows with duration and speed) or the flight's log could not
// finish in any useful time.
constexpr double kMaxCoefficient = 1e6;     // |c| of any monomial coefficient
constexpr double kMaxSegmentDurationS = 1e4;
constexpr double kMaxTrajectoryDurationS = 1e4;
constexpr std::size_t kMaxCoefficientsPerAxis = 16;  // degree 15; the planners write <= 6

// A finite number at `where`, or a CliError naming it.
double Number(const nlohmann::json& value, const std::string& where) {
  if (!value.is_number()) {
    throw CliError(Status::kInvalidInput, where + " must be a number, got " + std::string(value.type_name()));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw CliError(Status::kInvalidInput, where + " must be finite");
  return v;
}

}  // namespace

Trajectory TrajectoryFromJson(const nlohmann::json& j, double* start_yaw_rad) {
  // needle-trajectory-2 carries each segment's yaw (yaw_coefficients, a cubic in local time);
  // needle-trajectory-1 has none (its yaw follows the heading, from start_yaw_rad).
  const std::string format =
      j.is_object() && j.contains("format") && j["format"].is_string() ? j["format"].get<std::string>() : "";
  if (format != "needle-trajectory-2" && format != "needle-trajectory-1") {
    throw CliError(Status::kInvalidInput,
                   "not a needle trajectory file (format must be needle-trajectory-2 or needle-trajectory-1)");
  }
  *start_yaw_rad = j.contains("start_yaw_rad") ? Number(j["start_yaw_rad"], "start_yaw_rad") : 0.0;
  Trajectory trajectory;
  if (!j.contains("segments") || !j["segments"].is_array() || j["segments"].empty()) {
    throw CliError(Status::kInvalidInput, "trajectory has no segments (segments must be a non-empty array)");
  }
  const auto& segments = j["segments"];
  double total_s = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string where = "segment " + std::to_string(i);
    const auto& seg = segments[i];
    if (!seg.is_object()) throw CliError(Status::kInvalidInput, where + " must be an object");
    if (!seg.contains("coefficients")) throw CliError(Status::kInvalidInput, where + ": coefficients missing");
    const auto& rows = seg["coefficients"];
    if (!rows.is_array() || rows.size() != 3 || !rows[0].is_array() || rows[0].empty() || !rows[1].is_array() ||
        !rows[2].is_array() || rows[1].size() != rows[0].size() || rows[2].size() != rows[0].size()) {
      throw CliError(Status::kInvalidInput, where + ": coefficients must be 3 equal rows");
    }
    if (rows[0].size() > kMaxCoefficientsPerAxis) {
      throw CliError(Status::kInvalidInput, where + ": coefficients: " + std::to_string(rows[0].size()) +
                                                " per axis, at most " + std::to_string(kMaxCoefficientsPerAxis));
    }
    Eigen::Matrix3Xd c(3, rows[0].size());
    for (int axis = 0; axis < 3; ++axis) {
      for (std::size_t k = 0; k < rows[0].size(); ++k) {
        const std::string field = where + ": coefficients[" + std::to_string(axis) + "][" + std::to_string(k) + "]";
        const double v = Number(rows[axis][k], field);
        if (std::abs(v) > kMaxCoefficient) {
          throw CliError(Status::kInvalidInput, fmt::format("{} = {:g} is beyond +-{:g}", field, v, kMaxCoefficient));
        }
        c(axis, static_cast<Eigen::Index>(k)) = v;
      }
    }
    if (!seg.contains("duration_s")) throw CliError(Status::kInvalidInput, where + ": duration_s missing");
    const double duration = Number(seg["duration_s"], where + ": duration_s");
    if (!(duration > 0.0) || duration > kMaxSegmentDurationS) {
      throw CliError(Status::kInvalidInput,
                     fmt::format("{}: duration_s = {:g} must be > 0 and <= {:g} s", where, duration, kMaxSegmentDurationS));
    }
    total_s += duration;
    if (total_s > kMaxTrajectoryDurationS) {
      throw CliError(Status::kInvalidInput, fmt::format("the trajectory lasts more than {:g} s (segments 0..{})",
                                                        kMaxTrajectoryDurationS, i));
    }
    std::string type = "pos";
    if (seg.contains("type")) {
      if (!seg["type"].is_string()) throw CliError(Status::kInvalidInput, where + ": type must be \"pos\" or \"att\"");
      type = seg["type"].get<std::string>();
    }
    if (type != "pos" && type != "att") throw CliError(Status::kInvalidInput, where + ": type must be pos or att");
    std::optional<std::size_t> corridor;
    if (seg.contains("corridor_index")) {
      if (!seg["corridor_index"].is_number_unsigned()) {
        throw CliError(Status::kInvalidInput, where + ": corridor_index must be a non-negative integer");
      }
      corridor = seg["corridor_index"].get<std::size_t>();
    }
    try {
      PolynomialSegment segment(c, duration, type == "att" ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
                                corridor);
      if (seg.contains("yaw_coefficients")) {
        const auto& y = seg["yaw_coefficients"];
        if (!y.is_array() || y.size() != 4 ||
            !std::all_of(y.begin(), y.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
          throw CliError(Status::kInvalidInput, where + ": yaw_coefficients must be 4 numbers");
        }
        const Eigen::Vector4d yaw(y[0].get<double>(), y[1].get<double>(), y[2].get<double>(), y[3].get<double>());
        if (!yaw.allFinite()) throw CliError(Status::kInvalidInput, where + ": yaw_coefficients must be finite");
        segment.set_yaw(yaw);
      }
      trajectory.Append(std::move(segment));
    } catch (const std::invalid_argument& e) {
      throw CliError(Status::kInvalidInput, where + ": " + e.what());
    }
  }
  return trajectory;
}

nlohmann::json ParseJson(const std::string& text, const std::string& name) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw CliError(Status::kInvalidInput, "'" + name + "' is not valid JSON: " + e.what());
  }
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw CliError(Status::kInvalidInput, "cannot write '" + path + "'");
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CliError(Status::kInvalidInput, "cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace needle::cli
