#pragma once
// One self-contained HTML page showing a planning (or flight) result in 3-D: obstacle cloud,
// guide path, Pos-/Att-SFCs, the trajectory by segment type, the body at its flatness
// attitude (paper sec. 2.1) along the attitude-aware segments, and a player that flies the
// body along the trajectory. three.js (Debian libjs-three, r111) is inlined, so the page needs
// no network and no server.
//
// The page publishes, once its scene is built, `window.needleStatus` = {ready, renderer,
// points, points_total, pos_polytopes, att_polytopes, trajectory_samples, body_snapshots,
// flight_samples, errors} and copies it as JSON into <pre id="needle-status">, so a headless
// browser (`chromium --headless --dump-dom`) can read it; document.title then ends in
// "[ready]". A scene with nothing to show (empty trajectory, no corridors) still gives a page,
// with a visible banner naming what is missing.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/core/segment_type.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {

// Where Debian's libjs-three installs the global-THREE build and the orbit control.
inline constexpr const char* kDefaultThreeJsPath = "/usr/share/javascript/three/three.min.js";
inline constexpr const char* kDefaultOrbitControlsPath =
    "/usr/share/javascript/three/examples/js/controls/OrbitControls.js";

// A flown (simulated or real) path, for `needle fly`: the controller's output, shown next to
// the reference it tracked.
struct VizFlight {
  std::vector<double> times_s;                  // increasing, s
  std::vector<Eigen::Vector3d> positions;       // m, one per time
  std::vector<Eigen::Quaterniond> attitudes;    // world from body, one per time (may be empty)
  std::vector<Eigen::Vector3d> reference_positions;  // m; empty: the planned trajectory is it
};

// Everything the page shows, in core types only (the CLI fills it from the planners).
struct VizScene {
  struct Polytope {
    HPolytope polytope;
    SegmentType type = SegmentType::kPositionOnly;
  };

  std::string title;                       // page heading, e.g. "needle plan gap"
  std::vector<Eigen::Vector3d> cloud;      // obstacle points, m
  Eigen::AlignedBox3d bounds;              // map bounds, m; empty: fitted to the content
  std::vector<Eigen::Vector3d> guide_path; // guide path waypoints, m
  std::vector<Polytope> corridors;         // Pos-SFCs and Att-SFCs, in corridor order
  Trajectory trajectory;                   // planned; segments carry their SegmentType
  std::optional<VizFlight> flight;         // set for `fly`
  BodyShape body;                          // drawn as its body-frame bounding cuboid
  std::optional<Eigen::Vector3d> start;    // m
  std::optional<Eigen::Vector3d> goal;     // m
  // The CLI's JSON summary object (status, timing_ms, nodes_expanded, duration_s, jerk_cost,
  // max_tilt_deg, verify{...}), pre-serialised; shown as a table. Empty: no panel rows.
  // Must parse as a JSON object, or WriteHtmlReport reports kInvalidInput.
  std::string summary_json;
  // Optional SVG figures (e.g. from svg_plot.hpp) shown in a "Plots" section of the page.
  std::vector<std::string> svg_figures;
  // False when the trajectory comes without corridors by design (Base-A, a loaded file, a
  // waypoint reference): their absence is then not reported as an incomplete result.
  bool expect_corridors = true;
};

struct HtmlReportOptions {
  std::string three_js_path = kDefaultThreeJsPath;
  // Empty: use the page's own minimal orbit control instead of three.js's.
  std::string orbit_controls_path = kDefaultOrbitControlsPath;
  std::size_t max_cloud_points = 200000;     // larger clouds are decimated evenly
  double sample_rate_hz = 100.0;             // trajectory samples for the player
  double body_snapshot_interval_s = 0.15;    // static body poses along attitude-aware segments
  std::size_t max_body_snapshots = 400;      // cap on those poses (interval grows to fit)
  double point_size_m = 0.08;                // rendered size of one cloud point
  double coordinate_resolution_m = 1e-3;     // positions are rounded to this in the page
  double min_heading_speed_mps = 0.1;        // below this the yaw holds (YawFollowingHeading)

  // Empty when valid; otherwise names the offending field and the broken constraint.
  std::string Validate() const;
};

struct HtmlReportResult {
  Status status = Status::kSuccess;  // kInvalidInput: bad options/summary, missing three.js,
                                     // unwritable output
  std::string message;
  std::size_t points_total = 0;       // cloud points given
  std::size_t points_written = 0;     // after decimation
  std::size_t pos_polytopes = 0;
  std::size_t att_polytopes = 0;
  std::size_t degenerate_polytopes = 0;  // empty or unbounded: listed in the banner, not drawn
  std::size_t trajectory_samples = 0;
  std::size_t body_snapshots = 0;
  std::size_t flight_samples = 0;
  std::vector<std::string> warnings;  // what the page's banner says (empty trajectory, ...)
  std::size_t bytes_written = 0;
};

// Builds the page as a string (no file system access except reading the three.js files).
// On failure `html` is empty and the result says why.
struct HtmlReport {
  HtmlReportResult result;
  std::string html;
};
HtmlReport RenderHtmlReport(const VizScene& scene, const HtmlReportOptions& options = {});

// RenderHtmlReport, then writes the page to `path`.
HtmlReportResult WriteHtmlReport(const VizScene& scene, const std::string& path,
                                 const HtmlReportOptions& options = {});

}  // namespace needle
