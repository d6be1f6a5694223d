// Error channel and trajectory files of the CLI.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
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
  } catch (const std::exception& e) {
    message = std::string("internal error: ") + e.what();
  }
  spdlog::error("{}", message);
  if (json) std::printf("%s\n", ErrorSummary(status, message).dump().c_str());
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

Trajectory TrajectoryFromJson(const nlohmann::json& j, double* start_yaw_rad) {
  // needle-trajectory-2 carries each segment's yaw (yaw_coefficients, a cubic in local time);
  // needle-trajectory-1 has none (its yaw follows the heading, from start_yaw_rad).
  const std::string format = j.is_object() ? j.value("format", "") : "";
  if (format != "needle-trajectory-2" && format != "needle-trajectory-1") {
    throw CliError(Status::kInvalidInput,
                   "not a needle trajectory file (format must be needle-trajectory-2 or needle-trajectory-1)");
  }
  *start_yaw_rad = j.value("start_yaw_rad", 0.0);
  Trajectory trajectory;
  const auto& segments = j.at("segments");
  if (!segments.is_array() || segments.empty()) throw CliError(Status::kInvalidInput, "trajectory has no segments");
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& seg = segments[i];
    const auto& rows = seg.at("coefficients");
    if (!rows.is_array() || rows.size() != 3 || !rows[0].is_array() || rows[0].empty() ||
        rows[1].size() != rows[0].size() || rows[2].size() != rows[0].size()) {
      throw CliError(Status::kInvalidInput, "segment " + std::to_string(i) + ": coefficients must be 3 equal rows");
    }
    Eigen::Matrix3Xd c(3, rows[0].size());
    for (int axis = 0; axis < 3; ++axis)
      for (std::size_t k = 0; k < rows[0].size(); ++k) c(axis, static_cast<Eigen::Index>(k)) = rows[axis][k].get<double>();
    const std::string type = seg.value("type", "pos");
    if (type != "pos" && type != "att") throw CliError(Status::kInvalidInput, "segment " + std::to_string(i) + ": type must be pos or att");
    std::optional<std::size_t> corridor;
    if (seg.contains("corridor_index")) corridor = seg["corridor_index"].get<std::size_t>();
    try {
      PolynomialSegment segment(c, seg.at("duration_s").get<double>(),
                                type == "att" ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly, corridor);
      if (seg.contains("yaw_coefficients")) {
        const auto& y = seg["yaw_coefficients"];
        if (!y.is_array() || y.size() != 4) {
          throw CliError(Status::kInvalidInput, "segment " + std::to_string(i) + ": yaw_coefficients must be 4 numbers");
        }
        segment.set_yaw(Eigen::Vector4d(y[0].get<double>(), y[1].get<double>(), y[2].get<double>(), y[3].get<double>()));
      }
      trajectory.Append(std::move(segment));
    } catch (const std::invalid_argument& e) {
      throw CliError(Status::kInvalidInput, "segment " + std::to_string(i) + ": " + e.what());
    }
  }
  return trajectory;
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
