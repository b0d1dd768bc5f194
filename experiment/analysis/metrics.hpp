#pragma once
// The paper's trial metrics (docs/analysis.md): zero-lag filtering, completion time, precision,
// SPARC, path-length ratio, SJVI, range of motion and total movement. Pure functions, no I/O.
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "analysis/filter.hpp"
#include "analysis/sparc.hpp"
#include "analysis/trial.hpp"

namespace ceac::analysis {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct AnalysisConfig {
  int filter_order = 3;                ///< Butterworth order (paper: 3)
  double filter_cutoff_hz = 5.0;       ///< Butterworth cut-off (paper: 5 Hz)
  double pen_down_max_m = 0.002;       ///< pen counts as drawing within this of the surface
  double resample_step_m = 0.0005;     ///< drawn curve resampled every 0.5 mm of arc length
  double start_line_margin_m = 0.001;  ///< "beyond the start line": past it by this much
  double return_radius_m = 0.01;       ///< "return at that line": within the 1 cm tolerance
  double still_speed_m_s = 0.02;       ///< "immobility": tangential speed below this ...
  double still_s = 0.5;                ///< ... pen down, for this long (or to the recording's end)
  double still_radius_m = 0.003;       ///< ... and within this of where the immobility began
  double hold_s = 2.0;                 ///< reaching: hold at the end of every phase, excluded
  double active_velocity_deg_s = 1.0;  ///< SJVI: a joint is active at |velocity| >= this
  int first_phase_target = 2;          ///< reaching phases: targets first_phase_target..last
  int last_target = 9;                 ///< the final target
  SparcParams sparc;                   ///< reference SPARC parameters
  SparcPaperParams sparc_paper;        ///< the paper's variant
};

struct JointValues {
  double trunk = kNaN, shoulder = kNaN, elbow = kNaN;
};

struct Metrics {
  std::string task;  ///< "drawing" or "reaching"
  size_t samples = 0;
  double sampling_rate_hz = kNaN;
  double completion_time_s = kNaN;  ///< NaN when the events are not found
  double sparc = kNaN, sparc_paper = kNaN;
  JointValues rom_deg, total_movement_deg;
  double precision_mm = kNaN;         ///< drawing
  size_t precision_points = 0;        ///< drawing: resampled points averaged
  double path_length_ratio = kNaN;    ///< reaching
  double sjvi = kNaN;                 ///< reaching
  size_t phases = 0;                  ///< reaching: phases found among targets 2..9
  std::vector<std::string> warnings;  ///< what makes the figures doubtful (gaps in the sampling)
};

/// Gaps in the time stamps longer than gap_factor times the median interval (frames dropped by
/// the recording or the export): the filter and both SPARCs assume even sampling.
std::vector<std::string> sampling_warnings(const Trial& trial, double gap_factor = 5.0);

/// (N - 1) / (t_N - t_1).
double sampling_rate_hz(const std::vector<double>& t_s);

/// Minimum number of samples the zero-lag filter accepts (SciPy: more than padlen).
size_t min_samples(const AnalysisConfig& cfg = {});

/// Every series (pen and joints, not t / target / extras) through filtfilt.
/// Throws std::invalid_argument if the sampling rate is too low for the cut-off.
Trial filter_trial(const Trial& raw, const AnalysisConfig& cfg = {});

/// numpy.gradient-like derivative: central differences (x[i+1]-x[i-1])/(t[i+1]-t[i-1]),
/// one-sided at both ends.
std::vector<double> derivative(const std::vector<double>& t, const std::vector<double>& x);

/// ‖d(pen)/dt‖ in 3D.
std::vector<double> tangential_speed(const Trial& trial);

double range_of_motion(const std::vector<double>& theta);
double total_movement(const std::vector<double>& theta);

/// Mean distance (m) from the pen-down stretches, each resampled every `step_m` of arc length, to
/// the path polyline. NaN if the pen never touches. `points` receives the number averaged.
double precision_m(const Trial& trial, const Path& path, const AnalysisConfig& cfg = {},
                   size_t* points = nullptr);

/// Distance from (x, y) to the polyline, brute force (reference for tests).
double distance_to_polyline(const Path& path, double x, double y);

/// Drawing completion time (s); NaN if the start or the final return is not found.
double drawing_completion_time_s(const Trial& trial, const Path& path,
                                 const AnalysisConfig& cfg = {});

/// A reaching transport phase: samples [begin, end) cued on `target`, the final hold removed.
struct Phase {
  int target;
  size_t begin, end;
};
/// Phases for targets first_phase_target..last_target, each without its final hold_s.
std::vector<Phase> reaching_phases(const Trial& trial, const AnalysisConfig& cfg = {});

/// Σ‖p(i+1) − p(i)‖ / ‖p(end−1) − p(begin)‖ over one phase (3D); NaN if degenerate.
double path_length_ratio(const Trial& trial, const Phase& phase);

/// Reaching completion time: first cue to the start of the successful hold on the last target.
double reaching_completion_time_s(const Trial& trial, const AnalysisConfig& cfg = {});

/// Metrics of a raw (unfiltered) trial; `filtered` receives the filtered trial if non-null.
Metrics analyze_drawing(const Trial& raw, const Path& path, const AnalysisConfig& cfg = {},
                        Trial* filtered = nullptr);
Metrics analyze_reaching(const Trial& raw, const AnalysisConfig& cfg = {},
                         Trial* filtered = nullptr);

/// The `ceac analyze` JSON object (NaN -> null).
std::string to_json(const Metrics& m);

/// Formats a double for JSON / CSV: shortest round-trip-ish "%.12g", NaN -> `nan_text`.
std::string format_number(double v, const char* nan_text = "null");

/// A JSON string literal: quotes, backslashes and control characters escaped.
std::string json_string(const std::string& s);

}  // namespace ceac::analysis
