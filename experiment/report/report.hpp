#pragma once
// `ceac report`: exported sessions -> one metrics CSV, the statistics, PLplot figures, one HTML
// page. Session layout and outputs: docs/analysis.md.
#include <functional>
#include <string>
#include <vector>

#include "analysis/metrics.hpp"

namespace ceac::report {

/// One row of a session's trials.csv, with the trial's metrics once analysed.
struct TrialEntry {
  std::string session_dir;  ///< the exported session directory
  std::string trial_id, participant, arm, task, size, speed, repetition;
  std::string path_file;   ///< drawing: path CSV, resolved against the session directory
  std::string trial_file;  ///< <session>/trials/<trial_id>.csv
  analysis::Metrics metrics;
  std::string error;  ///< non-empty if the trial could not be analysed
};

/// Reads <dir>/trials.csv (and checks <dir>/session.json exists). Throws util::CsvError /
/// std::runtime_error naming the file on malformed input.
std::vector<TrialEntry> read_session(const std::string& dir);

/// How figures are written: formats, and a size for a journal column.
struct FigureStyle {
  std::vector<std::string> formats{"png"};  ///< any of "png", "svg", "pdf" (cairo drivers)
  double column_mm = 88.0;                  ///< single-column width (composite grids: twice)
  double dpi = 300.0;                       ///< PNG resolution (the vector formats have none)
  double font_pt = 7.0;                     ///< text size as printed
};

/// "png,svg,pdf" -> the formats; throws std::invalid_argument for an unknown or empty list.
std::vector<std::string> parse_formats(const std::string& list);

struct ReportOptions {
  std::string out_dir;                ///< where metrics.csv, stats.json, figures/, index.html go
  bool figures = true;                ///< draw the PLplot figures
  analysis::AnalysisConfig analysis;  ///< metric parameters
  FigureStyle style;                  ///< figure formats and size
};

/// A metric's name in words with its unit, for axes: "completion time (s)".
std::string metric_label(const std::string& metric);

/// Progress callback: (done, total, label).
using Progress = std::function<void(size_t, size_t, const std::string&)>;

/// Analyses every trial, writes the outputs; returns the number of trials that failed.
size_t make_report(const std::vector<std::string>& session_dirs, const ReportOptions& options,
                   const Progress& progress);

/// The metrics CSV columns after the trial description.
const std::vector<std::string>& metric_columns();

// Figures (plots.cpp): each written as <base>.<format> for every format of the style.
struct Series {
  std::string label;
  std::vector<double> x, y;
  int colour;      ///< PLplot colour-map-0 index
  int marker = 0;  ///< 0: a line through the points; else this PLplot symbol at each point
};
void plot_joint_angles(const std::string& base, const FigureStyle& style, const std::string& title,
                       const analysis::Trial& trial, const std::vector<bool>& elbow_active);
void plot_xy(const std::string& base, const FigureStyle& style, const std::string& title,
             const std::string& xlabel, const std::string& ylabel,
             const std::vector<Series>& series, bool equal_axes);
struct BarGroup {
  std::string label;      ///< condition, first line, e.g. "MEDIUM"
  double mean[2], sd[2];  ///< the two groups (natural, prosthesis)
  std::string stars;      ///< "***", ..., "ns", or "n/a" when no test could run
  std::string sublabel;   ///< second line under the pair, e.g. "large" ("" = none)
};
struct BarPanel {
  std::string title, ylabel;
  std::vector<BarGroup> groups;
};
void plot_bars(const std::string& base, const FigureStyle& style, const std::string& title,
               const std::string& ylabel, const std::string names[2],
               const std::vector<BarGroup>& groups);
/// A rows x cols grid of bar panels (row-major), e.g. the paper's Fig. 6.
void plot_bar_panels(const std::string& base, const FigureStyle& style, int rows, int cols,
                     const std::vector<BarPanel>& panels, const std::string names[2]);

}  // namespace ceac::report
