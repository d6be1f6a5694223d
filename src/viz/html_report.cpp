#include "needle/viz/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "needle/core/flatness.hpp"
#include "needle/core/hpolytope_geometry.hpp"
#include "viz/report_template.hpp"
#include "viz/svg_writer.hpp"

namespace needle {
namespace {

using nlohmann::json;
using viz_internal::EscapeXml;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Unbounded corridors are clipped to the map bounds grown by this much, so they can be drawn.
constexpr double kClipMarginM = 1.0;
// Half-size of the box shown when the scene holds nothing at all.
constexpr double kEmptySceneHalfSizeM = 1.0;
constexpr double kTimeEpsilonS = 1e-9;
constexpr const char* kDefaultTitle = "needle report";

struct Rounder {
  double resolution;
  double operator()(double v) const { return std::round(v / resolution) * resolution; }
  void Append(json& array, const Eigen::Vector3d& p) const {
    array.push_back((*this)(p.x()));
    array.push_back((*this)(p.y()));
    array.push_back((*this)(p.z()));
  }
};

// Quaternion components (x, y, z, w), the order three.js takes; 1e-6 is ample for drawing.
constexpr double kQuaternionResolution = 1e-6;
void AppendQuaternion(json& array, const Eigen::Quaterniond& q) {
  const Rounder r{kQuaternionResolution};
  array.push_back(r(q.x()));
  array.push_back(r(q.y()));
  array.push_back(r(q.z()));
  array.push_back(r(q.w()));
}

std::string ReadFile(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *ok = false;
    return "";
  }
  std::ostringstream text;
  text << in.rdbuf();
  *ok = static_cast<bool>(in) || in.eof();
  return text.str();
}

HtmlReport Failure(std::string message) {
  HtmlReport report;
  report.result.status = Status::kInvalidInput;
  report.result.message = std::move(message);
  return report;
}

Eigen::AlignedBox3d FitBounds(const VizScene& scene) {
  Eigen::AlignedBox3d box;
  for (const auto& p : scene.cloud) box.extend(p);
  for (const auto& p : scene.guide_path) box.extend(p);
  if (scene.start) box.extend(*scene.start);
  if (scene.goal) box.extend(*scene.goal);
  if (!scene.trajectory.empty()) {
    const double duration = scene.trajectory.duration();
    constexpr int kProbes = 64;
    for (int i = 0; i <= kProbes; ++i) box.extend(scene.trajectory.Evaluate(duration * i / kProbes));
  }
  if (scene.flight) {
    for (const auto& p : scene.flight->positions) box.extend(p);
  }
  if (box.isEmpty()) {
    box = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-kEmptySceneHalfSizeM),
                              Eigen::Vector3d::Constant(kEmptySceneHalfSizeM));
  }
  return box;
}

// Indices of an even decimation of n items down to at most max_count.
std::vector<std::size_t> DecimationIndices(std::size_t n, std::size_t max_count) {
  std::vector<std::size_t> indices;
  const std::size_t count = std::min(n, max_count);
  indices.reserve(count);
  for (std::size_t k = 0; k < count; ++k) indices.push_back(k * n / count);
  return indices;
}

// Attitude samples of the trajectory: flatness attitude (sec. 2.1) with the yaw following
// the velocity heading (sec. 3.1). Where the heading is undefined (hover), the yaw holds.
struct TrajectorySamples {
  json t = json::array(), p = json::array(), q = json::array(), type = json::array(),
       speed = json::array(), tilt_deg = json::array();
  std::vector<double> times;
  std::vector<bool> attitude_aware;
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Quaterniond> attitudes;
};

TrajectorySamples SampleTrajectory(const Trajectory& trajectory, const HtmlReportOptions& options,
                                   const Rounder& round) {
  TrajectorySamples out;
  if (trajectory.empty()) return out;
  const double duration = trajectory.duration();
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration * options.sample_rate_hz)) + 1;
  // The yaw before the vehicle first moves: the first defined heading, so it does not jump.
  double yaw = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? duration * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
    const Eigen::Vector3d v = trajectory.Evaluate(t, 1);
    if (v.head<2>().norm() >= options.min_heading_speed_mps) {
      yaw = std::atan2(v.y(), v.x());
      break;
    }
  }
  Eigen::Quaterniond last = Eigen::Quaterniond::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? duration * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
    const State s = trajectory.StateAt(t);
    yaw = YawFollowingHeading(s.velocity, s.acceleration, yaw, options.min_heading_speed_mps).yaw;
    const auto rotation = AttitudeFromFlatOutput(s.acceleration, yaw);
    if (rotation) last = Eigen::Quaterniond(*rotation).normalized();
    const bool att = trajectory.segment(trajectory.Locate(t).segment_index).type() ==
                     SegmentType::kAttitudeAware;
    out.t.push_back(round(t));
    round.Append(out.p, s.position);
    AppendQuaternion(out.q, last);
    out.type.push_back(att ? 1 : 0);
    out.speed.push_back(round(s.velocity.norm()));
    out.tilt_deg.push_back(round(TiltAngle(last.toRotationMatrix()) * kRadToDeg));
    out.times.push_back(t);
    out.attitude_aware.push_back(att);
    out.positions.push_back(s.position);
    out.attitudes.push_back(last);
  }
  return out;
}

// Body poses at (about) `interval` along the attitude-aware samples; every run of
// attitude-aware samples gets at least its first pose.
json BodySnapshots(const TrajectorySamples& samples, const Trajectory& trajectory,
                   const HtmlReportOptions& options, const Rounder& round) {
  double att_duration = 0.0;
  for (const auto& segment : trajectory.segments()) {
    if (segment.type() == SegmentType::kAttitudeAware) att_duration += segment.duration();
  }
  const double interval = std::max(
      options.body_snapshot_interval_s,
      att_duration / static_cast<double>(std::max<std::size_t>(1, options.max_body_snapshots)));
  json snapshots = json::array();
  double last_time = -std::numeric_limits<double>::infinity();
  bool in_run = false;
  for (std::size_t i = 0; i < samples.times.size(); ++i) {
    if (!samples.attitude_aware[i]) {
      in_run = false;
      continue;
    }
    if (snapshots.size() >= options.max_body_snapshots) break;
    if (!in_run || samples.times[i] - last_time >= interval - kTimeEpsilonS) {
      json s;
      s["t"] = round(samples.times[i]);
      s["p"] = json::array();
      round.Append(s["p"], samples.positions[i]);
      s["q"] = json::array();
      AppendQuaternion(s["q"], samples.attitudes[i]);
      snapshots.push_back(std::move(s));
      last_time = samples.times[i];
    }
    in_run = true;
  }
  return snapshots;
}

std::string StripXmlDeclaration(const std::string& svg) {
  if (svg.rfind("<?xml", 0) != 0) return svg;
  const std::size_t end = svg.find("?>");
  return end == std::string::npos ? svg : svg.substr(end + 2);
}

// Fills @@NEEDLE_<NAME>@@ placeholders in one pass; inserted text is never rescanned, so
// three.js or the data cannot inject a placeholder.
std::string FillTemplate(std::string_view page,
                         const std::vector<std::pair<std::string, const std::string*>>& values) {
  constexpr std::string_view kOpen = "@@NEEDLE_";
  constexpr std::string_view kClose = "@@";
  std::string out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t start = page.find(kOpen, pos);
    if (start == std::string_view::npos) break;
    const std::size_t name_begin = start + kOpen.size();
    const std::size_t end = page.find(kClose, name_begin);
    if (end == std::string_view::npos) break;
    const std::string name(page.substr(name_begin, end - name_begin));
    out.append(page.substr(pos, start - pos));
    for (const auto& [key, value] : values) {
      if (key == name) out += *value;
    }
    pos = end + kClose.size();
  }
  out.append(page.substr(pos));
  return out;
}

}  // namespace

std::string HtmlReportOptions::Validate() const {
  if (three_js_path.empty()) return "three_js_path must not be empty";
  if (max_cloud_points < 1) return "max_cloud_points must be >= 1";
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    return "sample_rate_hz must be finite and > 0";
  }
  if (!(body_snapshot_interval_s > 0.0)) return "body_snapshot_interval_s must be > 0";
  if (max_body_snapshots < 1) return "max_body_snapshots must be >= 1";
  if (!(point_size_m > 0.0)) return "point_size_m must be > 0";
  if (!(coordinate_resolution_m > 0.0)) return "coordinate_resolution_m must be > 0";
  if (!(min_heading_speed_mps > 0.0)) return "min_heading_speed_mps must be > 0";
  return "";
}

HtmlReport RenderHtmlReport(const VizScene& scene, const HtmlReportOptions& options) {
  if (const std::string error = options.Validate(); !error.empty()) return Failure(error);

  json summary = json::object();
  if (!scene.summary_json.empty()) {
    summary = json::parse(scene.summary_json, nullptr, /*allow_exceptions=*/false);
    if (summary.is_discarded() || !summary.is_object()) {
      return Failure("summary_json must be a JSON object");
    }
  }
  if (scene.flight) {
    const auto& f = *scene.flight;
    if (f.positions.size() != f.times_s.size()) {
      return Failure("flight.positions must have one entry per flight.times_s");
    }
    if (!f.attitudes.empty() && f.attitudes.size() != f.times_s.size()) {
      return Failure("flight.attitudes must be empty or have one entry per flight.times_s");
    }
  }

  bool ok = true;
  const std::string three_js = ReadFile(options.three_js_path, &ok);
  if (!ok || three_js.empty()) {
    return Failure("three.js not found at '" + options.three_js_path +
                   "': install Debian's libjs-three (scripts/setup.sh) or set "
                   "HtmlReportOptions::three_js_path");
  }
  HtmlReport report;
  HtmlReportResult& result = report.result;
  std::vector<std::string> notes;
  std::string orbit_js;
  if (!options.orbit_controls_path.empty()) {
    orbit_js = ReadFile(options.orbit_controls_path, &ok);
    if (!ok) {
      orbit_js.clear();
      notes.push_back("OrbitControls.js not found at " + options.orbit_controls_path +
                      "; using the page's own orbit control.");
    }
  }

  const Rounder round{options.coordinate_resolution_m};
  const Eigen::AlignedBox3d bounds = scene.bounds.isEmpty() ? FitBounds(scene) : scene.bounds;
  std::vector<std::string>& errors = result.warnings;

  json data;
  data["title"] = scene.title.empty() ? kDefaultTitle : scene.title;
  data["bounds"]["min"] = json::array();
  data["bounds"]["max"] = json::array();
  round.Append(data["bounds"]["min"], bounds.min());
  round.Append(data["bounds"]["max"], bounds.max());
  data["point_size_m"] = options.point_size_m;

  // Obstacle cloud, decimated evenly when huge.
  json cloud = json::array();
  const auto kept = DecimationIndices(scene.cloud.size(), options.max_cloud_points);
  for (std::size_t i : kept) round.Append(cloud, scene.cloud[i]);
  result.points_total = scene.cloud.size();
  result.points_written = kept.size();
  data["cloud"]["total"] = scene.cloud.size();
  data["cloud"]["positions"] = std::move(cloud);
  if (kept.size() < scene.cloud.size()) {
    notes.push_back("Showing " + std::to_string(kept.size()) + " of " +
                    std::to_string(scene.cloud.size()) + " obstacle points (decimated evenly).");
  }
  if (scene.cloud.empty()) notes.push_back("The obstacle cloud is empty.");

  json guide = json::array();
  for (const auto& p : scene.guide_path) round.Append(guide, p);
  data["guide_path"] = std::move(guide);

  // Corridors, triangulated; unbounded ones clipped to the (grown) map bounds.
  Eigen::AlignedBox3d clip = bounds;
  clip.min().array() -= kClipMarginM;
  clip.max().array() += kClipMarginM;
  const HPolytope clip_box = HPolytope::FromBox(clip);
  json polytopes = json::array();
  for (std::size_t i = 0; i < scene.corridors.size(); ++i) {
    const auto& corridor = scene.corridors[i];
    const PolytopeMesh mesh = PolytopeSurface(IntersectPolytopes(corridor.polytope, clip_box));
    if (mesh.triangles.empty()) {
      ++result.degenerate_polytopes;
      errors.push_back("Corridor " + std::to_string(i) + " (" +
                       std::string(ToString(corridor.type)) + ") is empty or flat: not drawn.");
      continue;
    }
    json poly;
    poly["type"] = std::string(ToString(corridor.type));
    poly["vertices"] = json::array();
    for (const auto& v : mesh.vertices) round.Append(poly["vertices"], v);
    poly["triangles"] = json::array();
    for (const auto& tri : mesh.triangles) {
      for (int k = 0; k < 3; ++k) poly["triangles"].push_back(tri[k]);
    }
    polytopes.push_back(std::move(poly));
    if (corridor.type == SegmentType::kPositionOnly) {
      ++result.pos_polytopes;
    } else {
      ++result.att_polytopes;
    }
  }
  data["polytopes"] = std::move(polytopes);
  if (scene.corridors.empty() && scene.expect_corridors) {
    errors.push_back("No corridors: the result holds no Pos-SFC or Att-SFC to show.");
  }

  // Trajectory samples for the player, and body poses along attitude-aware segments.
  TrajectorySamples samples = SampleTrajectory(scene.trajectory, options, round);
  result.trajectory_samples = samples.times.size();
  std::size_t pos_segments = 0;
  for (const auto& segment : scene.trajectory.segments()) {
    pos_segments += segment.type() == SegmentType::kPositionOnly;
  }
  data["trajectory"]["duration_s"] = scene.trajectory.empty() ? 0.0 : scene.trajectory.duration();
  data["trajectory"]["pos_segments"] = pos_segments;
  data["trajectory"]["att_segments"] = scene.trajectory.size() - pos_segments;
  data["body_snapshots"] = BodySnapshots(samples, scene.trajectory, options, round);
  result.body_snapshots = data["body_snapshots"].size();
  json& s = data["trajectory"]["samples"];
  s["t"] = std::move(samples.t);
  s["p"] = std::move(samples.p);
  s["q"] = std::move(samples.q);
  s["type"] = std::move(samples.type);
  s["speed"] = std::move(samples.speed);
  s["tilt_deg"] = std::move(samples.tilt_deg);
  if (scene.trajectory.empty()) {
    errors.push_back("The trajectory is empty: no path was planned, so there is nothing to fly.");
  }

  data["body"]["half_extents"] = json::array();
  round.Append(data["body"]["half_extents"], scene.body.half_extents());

  if (scene.flight) {
    const auto& f = *scene.flight;
    json flight;
    flight["t"] = json::array();
    flight["p"] = json::array();
    flight["q"] = json::array();
    flight["speed"] = json::array();
    flight["tilt_deg"] = json::array();
    flight["reference"] = json::array();
    for (std::size_t i = 0; i < f.times_s.size(); ++i) {
      flight["t"].push_back(round(f.times_s[i]));
      round.Append(flight["p"], f.positions[i]);
      // Speed by central differences of the flown positions (one-sided at the ends).
      const std::size_t a = i == 0 ? 0 : i - 1;
      const std::size_t b = std::min(i + 1, f.times_s.size() - 1);
      const double dt = f.times_s[b] - f.times_s[a];
      flight["speed"].push_back(dt > 0.0 ? round((f.positions[b] - f.positions[a]).norm() / dt)
                                         : 0.0);
      if (!f.attitudes.empty()) {
        AppendQuaternion(flight["q"], f.attitudes[i].normalized());
        flight["tilt_deg"].push_back(
            round(TiltAngle(f.attitudes[i].normalized().toRotationMatrix()) * kRadToDeg));
      }
    }
    for (const auto& p : f.reference_positions) round.Append(flight["reference"], p);
    result.flight_samples = f.times_s.size();
    data["flight"] = std::move(flight);
    if (f.times_s.empty()) errors.push_back("The flight log is empty: nothing was flown.");
  }
  if (scene.start) {
    data["start"] = json::array();
    round.Append(data["start"], *scene.start);
  }
  if (scene.goal) {
    data["goal"] = json::array();
    round.Append(data["goal"], *scene.goal);
  }
  data["summary"] = std::move(summary);
  data["errors"] = errors;
  data["notes"] = notes;

  // '<' only occurs inside JSON strings, where \u003c is the same character; this keeps
  // "</script>" and "<!--" in a title or summary from ending the data block early.
  std::string data_text;
  for (char c : data.dump(-1, ' ', false, json::error_handler_t::replace)) {  // a title is a file name: any bytes
    if (c == '<') {
      data_text += "\\u003c";
    } else {
      data_text += c;
    }
  }

  const std::string title = EscapeXml(data["title"].get<std::string>());
  std::string banner;
  std::string banner_class;
  if (!errors.empty()) {
    banner_class = "error";
    banner = "This result is incomplete:<ul>";
    for (const auto& e : errors) banner += "<li>" + EscapeXml(e) + "</li>";
    banner += "</ul>";
  }
  std::string plots;
  if (!scene.svg_figures.empty()) {
    plots = "<h2>Plots</h2>\n";
    for (const auto& svg : scene.svg_figures) plots += StripXmlDeclaration(svg) + "\n";
  }
  report.html = FillTemplate(viz_internal::ReportTemplate(),
                             {{"TITLE", &title},
                              {"BANNER", &banner},
                              {"BANNER_CLASS", &banner_class},
                              {"PLOTS", &plots},
                              {"DATA", &data_text},
                              {"THREE_JS", &three_js},
                              {"ORBIT_JS", &orbit_js}});
  result.message = errors.empty() ? "report rendered" : "report rendered with warnings";
  return report;
}

HtmlReportResult WriteHtmlReport(const VizScene& scene, const std::string& path,
                                 const HtmlReportOptions& options) {
  HtmlReport report = RenderHtmlReport(scene, options);
  if (report.result.status != Status::kSuccess) return report.result;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    report.result.status = Status::kInvalidInput;
    report.result.message = "cannot open '" + path + "' for writing";
    return report.result;
  }
  out.write(report.html.data(), static_cast<std::streamsize>(report.html.size()));
  out.close();
  if (!out) {
    report.result.status = Status::kInvalidInput;
    report.result.message = "failed writing '" + path + "'";
    return report.result;
  }
  report.result.bytes_written = report.html.size();
  return report.result;
}

}  // namespace needle
