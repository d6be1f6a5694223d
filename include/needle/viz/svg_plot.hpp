#pragma once
// Small SVG chart writer (line charts with axes, ticks, labels and a legend; grouped bar
// charts) and the figures the CLI writes next to its HTML page: speed / acceleration / tilt
// along a planned trajectory, reference vs flown position / velocity / acceleration per axis
// (as the paper's Fig. 11), MPC solve times, and bench tables as charts.
// Inputs are plain vectors, so this header depends on no controller or simulator.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {

struct PlotSeries {
  std::string label;       // legend text
  std::vector<double> x;   // same length as y; a non-finite y breaks the line
  std::vector<double> y;
  std::string color;       // CSS colour; empty: the palette colour for its index
  bool dashed = false;     // e.g. a reference drawn against the actual
};

struct LineChart {
  std::string title;
  std::string x_label;     // with unit, e.g. "time [s]"
  std::string y_label;     // with unit, e.g. "speed [m/s]"
  std::vector<PlotSeries> series;
  // Shaded x intervals (e.g. the attitude-aware segments) and their legend text.
  std::vector<std::pair<double, double>> x_bands;
  std::string bands_label;
};

// Grouped bars from a table: one group per column (metric, each with its own y axis, since
// metrics have different units), one bar per row (method) in every group.
struct BarTable {
  std::string title;
  std::vector<std::string> row_labels;     // methods (legend)
  std::vector<std::string> column_labels;  // metrics with units, e.g. "time [ms]"
  std::vector<std::vector<double>> values; // values[row][column]; non-finite: "n/a"
};

struct SvgPlotOptions {
  double panel_width_px = 420.0;   // one chart's width
  double panel_height_px = 240.0;  // one chart's height
  int columns = 1;                 // panels per row in a figure
  double font_size_px = 12.0;
  int target_ticks = 5;            // ticks per axis (approximately)
  std::string title;               // figure heading above the panels (may be empty)

  std::string Validate() const;    // "" or names the field and the broken constraint
};

struct SvgFigure {
  Status status = Status::kSuccess;  // kInvalidInput: bad options or mismatched series
  std::string message;
  std::size_t panels = 0;
  std::size_t series = 0;  // line series (or bar rows x columns) drawn in total
  std::string svg;         // the document; empty on failure
};

// A figure of line-chart panels laid out in `options.columns` columns.
SvgFigure RenderLineCharts(const std::vector<LineChart>& charts, const SvgPlotOptions& options = {});
// A grouped bar chart: one panel per table column.
SvgFigure RenderBarTable(const BarTable& table, const SvgPlotOptions& options = {});

// `needle plan`: speed, acceleration norm and tilt along the trajectory, the attitude-aware
// segments shaded. Tilt from the flatness attitude (sec. 2.1).
SvgFigure PlanProfileFigure(const Trajectory& trajectory, double sample_rate_hz = 100.0);

// `needle fly`: reference vs actual per axis (rows position / velocity / acceleration,
// columns x / y / z), as the paper's Fig. 11. All vectors have times_s.size() entries.
struct TrackingLog {
  std::vector<double> times_s;
  std::vector<Eigen::Vector3d> reference_position, actual_position;          // m
  std::vector<Eigen::Vector3d> reference_velocity, actual_velocity;          // m/s
  std::vector<Eigen::Vector3d> reference_acceleration, actual_acceleration;  // m/s^2
};
SvgFigure TrackingFigure(const TrackingLog& log);

// MPC solve time per control step.
SvgFigure SolveTimeFigure(const std::vector<double>& times_s, const std::vector<double>& solve_ms);

// Writes text (an SVG, say) to a file; kInvalidInput with the reason if it cannot.
struct WriteFileResult {
  Status status = Status::kSuccess;
  std::string message;
};
WriteFileResult WriteTextFile(const std::string& path, const std::string& text);

}  // namespace needle
