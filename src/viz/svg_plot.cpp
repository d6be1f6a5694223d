#include "needle/viz/svg_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "needle/core/flatness.hpp"
#include "viz/svg_writer.hpp"

namespace needle {
namespace {

using viz_internal::EscapeXml;
using viz_internal::FormatNumber;

// Categorical palette (the "tab10" colours most plotting tools default to).
constexpr std::array<const char*, 10> kPalette = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                                  "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                                  "#bcbd22", "#17becf"};
constexpr const char* kReferenceColor = "#444444";
constexpr const char* kBandColor = "#9467bd";  // the Att-SFC purple of the 3-D page
constexpr double kBandOpacity = 0.15;

// Panel layout, px.
constexpr double kMarginLeft = 62.0;
constexpr double kMarginRight = 14.0;
constexpr double kMarginBottom = 42.0;
constexpr double kTitleBand = 22.0;      // panel title line
constexpr double kLegendRow = 16.0;      // one legend line
constexpr double kLegendSwatch = 18.0;   // swatch width
constexpr double kLegendGap = 14.0;      // between legend entries
constexpr double kCharWidthPerFontPx = 0.6;  // average glyph width estimate
constexpr double kFigureTitleBand = 30.0;
constexpr double kTickLength = 4.0;
constexpr double kStrokeWidth = 1.6;
constexpr double kBarGroupFill = 0.8;       // fraction of a category slot filled by bars

std::string Palette(std::size_t i) { return kPalette[i % kPalette.size()]; }

// "Nice numbers for graph labels" (Heckbert, Graphics Gems, 1990): a tick step of
// 1, 2 or 5 times a power of ten.
double NiceStep(double range, int target_ticks) {
  const double raw = range / std::max(1, target_ticks);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  double nice = 10.0;
  if (fraction <= 1.0) {
    nice = 1.0;
  } else if (fraction <= 2.0) {
    nice = 2.0;
  } else if (fraction <= 5.0) {
    nice = 5.0;
  }
  return nice * magnitude;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
  // Widens a missing or zero-width range so that an axis can still be drawn.
  Range Usable() const {
    Range r = *this;
    if (!r.valid()) {
      r.lo = 0.0;
      r.hi = 1.0;
    } else if (r.hi - r.lo < 1e-12 * std::max(1.0, std::abs(r.hi))) {
      const double pad = std::max(1.0, std::abs(r.hi)) * 0.5;
      r.lo -= pad;
      r.hi += pad;
    }
    return r;
  }
};

// Widens a range outwards to whole tick steps, so that the axis starts and ends on a tick.
Range NiceBounds(const Range& r, int target_ticks) {
  const double step = NiceStep(r.hi - r.lo, target_ticks);
  return Range{std::floor(r.lo / step + 1e-9) * step, std::ceil(r.hi / step - 1e-9) * step};
}

std::vector<double> Ticks(const Range& r, int target_ticks) {
  const double step = NiceStep(r.hi - r.lo, target_ticks);
  std::vector<double> ticks;
  for (double t = std::ceil(r.lo / step - 1e-9) * step; t <= r.hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

double TextWidth(const std::string& s, double font_px) {
  return static_cast<double>(s.size()) * font_px * kCharWidthPerFontPx;
}

struct LegendEntry {
  std::string label;
  std::string color;
  bool dashed = false;
  bool band = false;
};

// Lays legend entries out in rows of `width`; returns the number of rows.
int LegendRows(const std::vector<LegendEntry>& entries, double width, double font_px) {
  if (entries.empty()) return 0;
  int rows = 1;
  double x = 0.0;
  for (const auto& e : entries) {
    const double w = kLegendSwatch + 4.0 + TextWidth(e.label, font_px) + kLegendGap;
    if (x > 0.0 && x + w > width) {
      ++rows;
      x = 0.0;
    }
    x += w;
  }
  return rows;
}

void DrawLegend(std::ostringstream& out, const std::vector<LegendEntry>& entries, double x0,
                double y0, double width, double font_px) {
  double x = 0.0;
  double y = y0;
  out << "<g class=\"legend\">";
  for (const auto& e : entries) {
    const double w = kLegendSwatch + 4.0 + TextWidth(e.label, font_px) + kLegendGap;
    if (x > 0.0 && x + w > width) {
      x = 0.0;
      y += kLegendRow;
    }
    const double sx = x0 + x;
    if (e.band) {
      out << "<rect x=\"" << FormatNumber(sx) << "\" y=\"" << FormatNumber(y - 6) << "\" width=\""
          << kLegendSwatch << "\" height=\"10\" fill=\"" << e.color << "\" fill-opacity=\""
          << kBandOpacity * 2 << "\"/>";
    } else {
      out << "<line x1=\"" << FormatNumber(sx) << "\" y1=\"" << FormatNumber(y - 1) << "\" x2=\""
          << FormatNumber(sx + kLegendSwatch) << "\" y2=\"" << FormatNumber(y - 1)
          << "\" stroke=\"" << e.color << "\" stroke-width=\"" << kStrokeWidth * 1.5 << "\""
          << (e.dashed ? " stroke-dasharray=\"5 3\"" : "") << "/>";
    }
    out << "<text x=\"" << FormatNumber(sx + kLegendSwatch + 4) << "\" y=\"" << FormatNumber(y + 3)
        << "\">" << EscapeXml(e.label) << "</text>";
    x += w;
  }
  out << "</g>";
}

// Axes frame, ticks, grid and labels of one panel. Returns nothing; the caller maps data
// with the same ranges.
struct PanelGeometry {
  double x0, y0, width, height;  // plot area, px
  Range xr, yr;
  double MapX(double v) const { return x0 + (v - xr.lo) / (xr.hi - xr.lo) * width; }
  double MapY(double v) const { return y0 + height - (v - yr.lo) / (yr.hi - yr.lo) * height; }
};

void DrawAxes(std::ostringstream& out, const PanelGeometry& g, const std::string& x_label,
              const std::string& y_label, bool numeric_x, const SvgPlotOptions& options) {
  const double fs = options.font_size_px;
  out << "<g class=\"axes\">";
  out << "<rect x=\"" << FormatNumber(g.x0) << "\" y=\"" << FormatNumber(g.y0) << "\" width=\""
      << FormatNumber(g.width) << "\" height=\"" << FormatNumber(g.height)
      << "\" fill=\"none\" stroke=\"#333\" stroke-width=\"1\"/>";
  for (double t : Ticks(g.yr, options.target_ticks)) {
    const double y = g.MapY(t);
    out << "<line x1=\"" << FormatNumber(g.x0) << "\" y1=\"" << FormatNumber(y) << "\" x2=\""
        << FormatNumber(g.x0 + g.width) << "\" y2=\"" << FormatNumber(y)
        << "\" stroke=\"#ddd\" stroke-width=\"0.8\"/>";
    out << "<line x1=\"" << FormatNumber(g.x0 - kTickLength) << "\" y1=\"" << FormatNumber(y)
        << "\" x2=\"" << FormatNumber(g.x0) << "\" y2=\"" << FormatNumber(y)
        << "\" stroke=\"#333\"/>";
    out << "<text class=\"tick\" x=\"" << FormatNumber(g.x0 - kTickLength - 2) << "\" y=\""
        << FormatNumber(y + fs * 0.35) << "\" text-anchor=\"end\">" << FormatNumber(t, 6)
        << "</text>";
  }
  if (numeric_x) {
    for (double t : Ticks(g.xr, options.target_ticks)) {
      const double x = g.MapX(t);
      out << "<line x1=\"" << FormatNumber(x) << "\" y1=\"" << FormatNumber(g.y0) << "\" x2=\""
          << FormatNumber(x) << "\" y2=\"" << FormatNumber(g.y0 + g.height)
          << "\" stroke=\"#eee\" stroke-width=\"0.8\"/>";
      out << "<line x1=\"" << FormatNumber(x) << "\" y1=\"" << FormatNumber(g.y0 + g.height)
          << "\" x2=\"" << FormatNumber(x) << "\" y2=\""
          << FormatNumber(g.y0 + g.height + kTickLength) << "\" stroke=\"#333\"/>";
      out << "<text class=\"tick\" x=\"" << FormatNumber(x) << "\" y=\""
          << FormatNumber(g.y0 + g.height + kTickLength + fs) << "\" text-anchor=\"middle\">"
          << FormatNumber(t, 6) << "</text>";
    }
  }
  if (!x_label.empty()) {
    out << "<text class=\"xlabel\" x=\"" << FormatNumber(g.x0 + g.width / 2) << "\" y=\""
        << FormatNumber(g.y0 + g.height + kTickLength + 2.3 * fs) << "\" text-anchor=\"middle\">"
        << EscapeXml(x_label) << "</text>";
  }
  if (!y_label.empty()) {
    const double x = g.x0 - kMarginLeft + fs;
    const double y = g.y0 + g.height / 2;
    out << "<text class=\"ylabel\" x=\"" << FormatNumber(x) << "\" y=\"" << FormatNumber(y)
        << "\" text-anchor=\"middle\" transform=\"rotate(-90 " << FormatNumber(x) << ' '
        << FormatNumber(y) << ")\">" << EscapeXml(y_label) << "</text>";
  }
  out << "</g>";
}

std::string Validate(const LineChart& chart, std::size_t index) {
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    if (chart.series[s].x.size() != chart.series[s].y.size()) {
      return "charts[" + std::to_string(index) + "].series[" + std::to_string(s) +
             "]: x and y must have the same length";
    }
  }
  for (const auto& [a, b] : chart.x_bands) {
    if (!(a <= b)) return "charts[" + std::to_string(index) + "].x_bands: need begin <= end";
  }
  return "";
}

// One line-chart panel with its top-left corner at (left, top).
void DrawLineChart(std::ostringstream& out, const LineChart& chart, double left, double top,
                   const SvgPlotOptions& options) {
  const double fs = options.font_size_px;
  std::vector<LegendEntry> legend;
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const auto& series = chart.series[s];
    legend.push_back({series.label, series.color.empty() ? Palette(s) : series.color,
                      series.dashed, false});
  }
  if (!chart.x_bands.empty()) legend.push_back({chart.bands_label, kBandColor, false, true});
  const double plot_width = options.panel_width_px - kMarginLeft - kMarginRight;
  const int legend_rows = LegendRows(legend, plot_width, fs);
  const double plot_top = top + kTitleBand + legend_rows * kLegendRow + 4.0;

  Range xr, yr;
  for (const auto& series : chart.series) {
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      if (!std::isfinite(series.y[i])) continue;
      xr.Add(series.x[i]);
      yr.Add(series.y[i]);
    }
  }
  const bool has_data = yr.valid();
  xr = xr.Usable();
  yr = NiceBounds(yr.Usable(), options.target_ticks);

  PanelGeometry g{left + kMarginLeft, plot_top, plot_width,
                  std::max(1.0, top + options.panel_height_px - kMarginBottom - plot_top), xr, yr};
  out << "<g class=\"panel\" data-title=\"" << EscapeXml(chart.title) << "\">";
  out << "<text class=\"title\" x=\"" << FormatNumber(g.x0 + g.width / 2) << "\" y=\""
      << FormatNumber(top + fs + 4) << "\" text-anchor=\"middle\" font-weight=\"bold\">"
      << EscapeXml(chart.title) << "</text>";
  DrawLegend(out, legend, g.x0, top + kTitleBand + kLegendRow * 0.6, plot_width, fs);
  for (const auto& [a, b] : chart.x_bands) {
    const double xa = std::clamp(g.MapX(a), g.x0, g.x0 + g.width);
    const double xb = std::clamp(g.MapX(b), g.x0, g.x0 + g.width);
    out << "<rect class=\"band\" x=\"" << FormatNumber(xa) << "\" y=\"" << FormatNumber(g.y0)
        << "\" width=\"" << FormatNumber(std::max(0.0, xb - xa)) << "\" height=\""
        << FormatNumber(g.height) << "\" fill=\"" << kBandColor << "\" fill-opacity=\""
        << kBandOpacity << "\"/>";
  }
  DrawAxes(out, g, chart.x_label, chart.y_label, true, options);
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const auto& series = chart.series[s];
    std::ostringstream d;
    bool pen_down = false;
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      if (!std::isfinite(series.x[i]) || !std::isfinite(series.y[i])) {
        pen_down = false;
        continue;
      }
      d << (pen_down ? 'L' : 'M') << FormatNumber(g.MapX(series.x[i])) << ','
        << FormatNumber(g.MapY(series.y[i]));
      pen_down = true;
    }
    out << "<path class=\"series\" data-label=\"" << EscapeXml(series.label) << "\" d=\""
        << d.str() << "\" fill=\"none\" stroke=\""
        << (series.color.empty() ? Palette(s) : series.color) << "\" stroke-width=\""
        << kStrokeWidth << "\" stroke-linejoin=\"round\""
        << (series.dashed ? " stroke-dasharray=\"6 4\"" : "") << "/>";
  }
  if (!has_data) {
    out << "<text class=\"nodata\" x=\"" << FormatNumber(g.x0 + g.width / 2) << "\" y=\""
        << FormatNumber(g.y0 + g.height / 2) << "\" text-anchor=\"middle\" fill=\"#b00\">"
        << "no data</text>";
  }
  out << "</g>";
}

std::string Header(double width, double height, const SvgPlotOptions& options) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << FormatNumber(width)
      << "\" height=\"" << FormatNumber(height) << "\" viewBox=\"0 0 " << FormatNumber(width)
      << ' ' << FormatNumber(height) << "\" font-family=\"DejaVu Sans, Arial, sans-serif\" "
      << "font-size=\"" << FormatNumber(options.font_size_px) << "\">\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << FormatNumber(width) << "\" height=\""
      << FormatNumber(height) << "\" fill=\"white\"/>\n";
  if (!options.title.empty()) {
    out << "<text class=\"figure-title\" x=\"" << FormatNumber(width / 2) << "\" y=\"20\" "
        << "text-anchor=\"middle\" font-size=\"" << FormatNumber(options.font_size_px * 1.3)
        << "\" font-weight=\"bold\">" << EscapeXml(options.title) << "</text>\n";
  }
  return out.str();
}

SvgFigure Failure(std::string message) {
  SvgFigure figure;
  figure.status = Status::kInvalidInput;
  figure.message = std::move(message);
  return figure;
}

}  // namespace

std::string SvgPlotOptions::Validate() const {
  if (!(panel_width_px >= 2.0 * (kMarginLeft + kMarginRight))) {
    return "panel_width_px must be >= " + FormatNumber(2.0 * (kMarginLeft + kMarginRight));
  }
  if (!(panel_height_px >= 2.0 * (kMarginBottom + kTitleBand))) {
    return "panel_height_px must be >= " + FormatNumber(2.0 * (kMarginBottom + kTitleBand));
  }
  if (columns < 1) return "columns must be >= 1";
  if (!(font_size_px > 0.0)) return "font_size_px must be > 0";
  if (target_ticks < 2) return "target_ticks must be >= 2";
  return "";
}

SvgFigure RenderLineCharts(const std::vector<LineChart>& charts, const SvgPlotOptions& options) {
  if (const std::string error = options.Validate(); !error.empty()) return Failure(error);
  if (charts.empty()) return Failure("charts must not be empty");
  for (std::size_t i = 0; i < charts.size(); ++i) {
    if (const std::string error = Validate(charts[i], i); !error.empty()) return Failure(error);
  }
  const std::size_t columns = static_cast<std::size_t>(options.columns);
  const std::size_t rows = (charts.size() + columns - 1) / columns;
  const double title_band = options.title.empty() ? 0.0 : kFigureTitleBand;
  const double width = options.panel_width_px * static_cast<double>(std::min(columns, charts.size()));
  const double height = title_band + options.panel_height_px * static_cast<double>(rows);
  std::ostringstream out;
  out << Header(width, height, options);
  SvgFigure figure;
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const double left = options.panel_width_px * static_cast<double>(i % columns);
    const double top = title_band + options.panel_height_px * static_cast<double>(i / columns);
    DrawLineChart(out, charts[i], left, top, options);
    out << '\n';
    figure.series += charts[i].series.size();
  }
  out << "</svg>\n";
  figure.panels = charts.size();
  figure.svg = out.str();
  return figure;
}

SvgFigure RenderBarTable(const BarTable& table, const SvgPlotOptions& options) {
  if (const std::string error = options.Validate(); !error.empty()) return Failure(error);
  if (table.row_labels.empty() || table.column_labels.empty()) {
    return Failure("row_labels and column_labels must not be empty");
  }
  if (table.values.size() != table.row_labels.size()) {
    return Failure("values must have one row per row label");
  }
  for (std::size_t r = 0; r < table.values.size(); ++r) {
    if (table.values[r].size() != table.column_labels.size()) {
      return Failure("values[" + std::to_string(r) + "] must have one entry per column label");
    }
  }
  const double fs = options.font_size_px;
  const std::size_t n_rows = table.row_labels.size();
  const std::size_t n_cols = table.column_labels.size();
  std::vector<LegendEntry> legend;
  for (std::size_t r = 0; r < n_rows; ++r) legend.push_back({table.row_labels[r], Palette(r)});

  const std::size_t columns = static_cast<std::size_t>(options.columns);
  const std::size_t grid_cols = std::min(columns, n_cols);
  const std::size_t grid_rows = (n_cols + columns - 1) / columns;
  const double width = options.panel_width_px * static_cast<double>(grid_cols);
  const double title_band = options.title.empty() ? 0.0 : kFigureTitleBand;
  const int legend_rows = LegendRows(legend, width - 2 * kMarginRight, fs);
  const double legend_band = legend_rows * kLegendRow + 8.0;
  const double height =
      title_band + legend_band + options.panel_height_px * static_cast<double>(grid_rows);
  std::ostringstream out;
  out << Header(width, height, options);
  DrawLegend(out, legend, kMarginRight, title_band + kLegendRow * 0.8, width - 2 * kMarginRight, fs);
  SvgFigure figure;
  for (std::size_t c = 0; c < n_cols; ++c) {
    const double left = options.panel_width_px * static_cast<double>(c % columns);
    const double top =
        title_band + legend_band + options.panel_height_px * static_cast<double>(c / columns);
    Range yr;
    yr.Add(0.0);  // bars grow from zero
    for (std::size_t r = 0; r < n_rows; ++r) yr.Add(table.values[r][c]);
    yr = NiceBounds(yr.Usable(), options.target_ticks);
    const double plot_top = top + kTitleBand + 4.0;
    PanelGeometry g{left + kMarginLeft, plot_top,
                    options.panel_width_px - kMarginLeft - kMarginRight,
                    top + options.panel_height_px - kMarginBottom - plot_top, Range{0.0, 1.0}, yr};
    out << "<g class=\"panel\" data-title=\"" << EscapeXml(table.column_labels[c]) << "\">";
    out << "<text class=\"title\" x=\"" << FormatNumber(g.x0 + g.width / 2) << "\" y=\""
        << FormatNumber(top + fs + 4) << "\" text-anchor=\"middle\" font-weight=\"bold\">"
        << EscapeXml(table.column_labels[c]) << "</text>";
    DrawAxes(out, g, "", table.column_labels[c], false, options);
    const double slot = g.width / static_cast<double>(n_rows);
    const double bar = slot * kBarGroupFill;
    for (std::size_t r = 0; r < n_rows; ++r) {
      const double v = table.values[r][c];
      const double x = g.x0 + slot * static_cast<double>(r) + (slot - bar) / 2;
      if (!std::isfinite(v)) {
        out << "<text class=\"na\" x=\"" << FormatNumber(x + bar / 2) << "\" y=\""
            << FormatNumber(g.MapY(0.0) - 4) << "\" text-anchor=\"middle\" fill=\"#888\">n/a</text>";
        continue;
      }
      const double y0 = g.MapY(0.0);
      const double y1 = g.MapY(v);
      out << "<rect class=\"bar\" data-row=\"" << EscapeXml(table.row_labels[r]) << "\" x=\""
          << FormatNumber(x) << "\" y=\"" << FormatNumber(std::min(y0, y1)) << "\" width=\""
          << FormatNumber(bar) << "\" height=\"" << FormatNumber(std::abs(y1 - y0))
          << "\" fill=\"" << Palette(r) << "\"/>";
      out << "<text class=\"value\" x=\"" << FormatNumber(x + bar / 2) << "\" y=\""
          << FormatNumber(std::min(y0, y1) - 3) << "\" text-anchor=\"middle\" font-size=\""
          << FormatNumber(fs * 0.85) << "\">" << FormatNumber(v, 3) << "</text>";
      out << "<text class=\"category\" x=\"" << FormatNumber(x + bar / 2) << "\" y=\""
          << FormatNumber(g.y0 + g.height + fs + 2) << "\" text-anchor=\"middle\" font-size=\""
          << FormatNumber(fs * 0.85) << "\">" << EscapeXml(table.row_labels[r]) << "</text>";
      ++figure.series;
    }
    out << "</g>\n";
  }
  out << "</svg>\n";
  figure.panels = n_cols;
  figure.svg = out.str();
  return figure;
}

SvgFigure PlanProfileFigure(const Trajectory& trajectory, double sample_rate_hz) {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    return Failure("sample_rate_hz must be finite and > 0");
  }
  if (trajectory.empty()) return Failure("the trajectory is empty: nothing to plot");
  const double duration = trajectory.duration();
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration * sample_rate_hz)) + 1;
  PlotSeries speed{"|v|", {}, {}, Palette(0)};
  PlotSeries accel{"|a| (without gravity)", {}, {}, Palette(1)};
  PlotSeries tilt{"tilt", {}, {}, Palette(3)};
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? duration * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
    const State s = trajectory.StateAt(t);
    speed.x.push_back(t);
    speed.y.push_back(s.velocity.norm());
    accel.x.push_back(t);
    accel.y.push_back(s.acceleration.norm());
    // Tilt does not depend on yaw (angle between z_b and world z, sec. 2.1).
    const auto rotation = AttitudeFromFlatOutput(s.acceleration, 0.0);
    tilt.x.push_back(t);
    tilt.y.push_back(rotation ? TiltAngle(*rotation) * 180.0 / std::numbers::pi
                              : std::numeric_limits<double>::quiet_NaN());
  }
  std::vector<std::pair<double, double>> bands;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    if (trajectory.segment(i).type() != SegmentType::kAttitudeAware) continue;
    const double begin = trajectory.StartTime(i);
    const double end = begin + trajectory.segment(i).duration();
    if (!bands.empty() && std::abs(bands.back().second - begin) < 1e-9) {
      bands.back().second = end;  // merge adjacent attitude-aware segments
    } else {
      bands.emplace_back(begin, end);
    }
  }
  const std::string band_label = "attitude-aware segments";
  std::vector<LineChart> charts = {
      {"Speed", "time [s]", "speed [m/s]", {speed}, bands, band_label},
      {"Acceleration", "time [s]", "acceleration [m/s^2]", {accel}, bands, band_label},
      {"Tilt (body z vs world z)", "time [s]", "tilt [deg]", {tilt}, bands, band_label},
  };
  SvgPlotOptions options;
  options.panel_width_px = 640.0;
  options.panel_height_px = 220.0;
  options.title = "Planned trajectory profile";
  return RenderLineCharts(charts, options);
}

SvgFigure TrackingFigure(const TrackingLog& log) {
  const std::size_t n = log.times_s.size();
  const std::array<const std::vector<Eigen::Vector3d>*, 6> all = {
      &log.reference_position, &log.actual_position, &log.reference_velocity,
      &log.actual_velocity, &log.reference_acceleration, &log.actual_acceleration};
  for (const auto* v : all) {
    if (v->size() != n) return Failure("every TrackingLog vector must have times_s.size() entries");
  }
  if (n == 0) return Failure("the tracking log is empty: nothing to plot");
  const std::array<const char*, 3> quantities = {"position", "velocity", "acceleration"};
  const std::array<const char*, 3> units = {"m", "m/s", "m/s^2"};
  const std::array<const char*, 3> axes = {"x", "y", "z"};
  std::vector<LineChart> charts;
  for (int q = 0; q < 3; ++q) {
    const auto& ref = *all[static_cast<std::size_t>(2 * q)];
    const auto& act = *all[static_cast<std::size_t>(2 * q + 1)];
    for (int a = 0; a < 3; ++a) {
      PlotSeries r{"reference", log.times_s, {}, kReferenceColor, true};
      PlotSeries s{"actual", log.times_s, {}, Palette(static_cast<std::size_t>(a)), false};
      for (std::size_t i = 0; i < n; ++i) {
        r.y.push_back(ref[i][a]);
        s.y.push_back(act[i][a]);
      }
      charts.push_back({std::string(quantities[q]) + " " + axes[a], "time [s]",
                        std::string(axes[a]) + " " + quantities[q] + " [" + units[q] + "]",
                        {r, s}, {}, ""});
    }
  }
  SvgPlotOptions options;
  options.columns = 3;
  options.panel_width_px = 380.0;
  options.panel_height_px = 230.0;
  options.title = "Tracking: reference vs actual";
  return RenderLineCharts(charts, options);
}

SvgFigure SolveTimeFigure(const std::vector<double>& times_s, const std::vector<double>& solve_ms) {
  if (times_s.size() != solve_ms.size()) return Failure("times_s and solve_ms differ in length");
  if (times_s.empty()) return Failure("no solve times: nothing to plot");
  double sum = 0.0;
  double max = 0.0;
  for (double v : solve_ms) {
    sum += v;
    max = std::max(max, v);
  }
  const double mean = sum / static_cast<double>(solve_ms.size());
  LineChart chart{"MPC solve time per step (mean " + FormatNumber(mean, 3) + " ms, max " +
                      FormatNumber(max, 3) + " ms)",
                  "time [s]", "solve time [ms]", {{"solve time", times_s, solve_ms, Palette(0)}},
                  {}, ""};
  SvgPlotOptions options;
  options.panel_width_px = 640.0;
  return RenderLineCharts({chart}, options);
}

WriteFileResult WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return {Status::kInvalidInput, "cannot open '" + path + "' for writing"};
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) return {Status::kInvalidInput, "failed writing '" + path + "'"};
  return {};
}

}  // namespace needle
