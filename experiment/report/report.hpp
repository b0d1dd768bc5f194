#pragma once
// `ceac report`: exported sessions -> one metrics CSV, the statistics, PLplot figures, one HTML
// page. Session layout and outputs: docs/analysis.md.
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/metrics.hpp"

namespace ceac::report {

/// One row of a session's trials.csv, with the trial's metrics once analysed.
struct TrialEntry {
  std::string session_dir;  ///< the exported session directory
  std::string trial_id, participant, arm, task, size, speed, repetition;
  std::string path_file;        ///< drawing: path CSV, resolved against the session directory
  std::string trial_file;       ///< <session>/trials/<trial_id>.csv
  std::string layout;           ///< reaching: the layout column as written (a file in the session)
  std::string controller_mode;  ///< what the controller reported running ("" if not exported)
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
/// Spans of x shaded behind the series of plot_xy over the whole height (e.g. where the
/// controller had no fresh input), said in the legend.
struct Shading {
  std::string label;                             ///< legend words, e.g. "grey: input dropout"
  std::vector<std::pair<double, double>> spans;  ///< [x0, x1] each
  int colour = 10;                               ///< PLplot colour-map-0 index (light grey)
};
/// The spans where `flag` holds, row by row: a run of rows i..j-1 covers [x[i], x[j]] (it holds
/// until the next row), or [x[i], x.back()] at the end. Sizes must match (std::invalid_argument).
std::vector<std::pair<double, double>> spans_where(const std::vector<double>& x,
                                                   const std::vector<bool>& flag);
void plot_xy(const std::string& base, const FigureStyle& style, const std::string& title,
             const std::string& xlabel, const std::string& ylabel,
             const std::vector<Series>& series, bool equal_axes,
             const std::vector<Shading>& shading = {});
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

// ----- The paper's trial figures (paper_figures.cpp) -------------------------------------------

/// One column of the line demonstration (the paper's Fig. 3): one arm / controller.
struct LineColumn {
  std::string label;                        ///< "CCC", "CEAC", "natural arm", ...
  analysis::Trial line;                     ///< the forward-and-back line: pen y forward, z up
  std::optional<analysis::Trial> extended;  ///< the same arm's line to B' (drawn in the y-z panel)
  std::vector<bool> motor_active;           ///< ribbon, per row of `line`; empty: no motor
  int colour = 1;                           ///< colour of its pen (the palette of plots.cpp)
};
/// The landmarks along the line (pen y, m): start A, nominal end B, extended target B' (NaN: none).
struct LineMarks {
  double a_m = 0.0, b_m = 0.20, b_prime_m = 0.30;
};
/// The paper's Fig. 3: a column per arm, rows: pen path in the y-z plane with A, B, B'; pen
/// position and velocity against time; joint angles from their start against time with the
/// motor-active ribbon. Written as <base>.<format>. `shared_time`: one time axis for all columns
/// (else each its own, for the paper's Fig. 4: the same line at speeds 20 times apart).
void plot_line_demonstration(const std::string& base, const FigureStyle& style,
                             const std::string& title, const std::vector<LineColumn>& columns,
                             const LineMarks& marks, bool shared_time = true);
/// The motor-active samples of a trial: |omega_deg_s| > 0 where the trial has that column (the
/// controller's limited command), else its `elbow_active` column; empty if it has neither.
std::vector<bool> motor_active(const analysis::Trial& trial);
/// A column of the line figure from a raw trial: the pen filtered as the analysis filters it.
LineColumn line_column(const std::string& label, const analysis::Trial& raw, int colour,
                       const analysis::AnalysisConfig& cfg = {});

/// A reaching target: its number and the centre of its tolerance sphere (task frame, m).
struct ReachTarget {
  int id;
  double x_m, y_m, z_m;
};
/// Reads a layout CSV `target,x,y,depth_m[,...]` (z = depth). Throws util::CsvError.
std::vector<ReachTarget> load_targets(const std::string& file);
/// The paper's Fig. 8: pen paths in 3-D with the targets as 1 cm spheres, their rods to the
/// screen and their numbers; one path per arm (the paper: natural blue, prosthesis red).
struct Path3 {
  std::string label;
  std::vector<double> x_m, y_m, z_m;
  int colour;
};
void plot_reaching_3d(const std::string& base, const FigureStyle& style, const std::string& title,
                      const std::vector<ReachTarget>& targets, const std::vector<Path3>& paths);

}  // namespace ceac::report
