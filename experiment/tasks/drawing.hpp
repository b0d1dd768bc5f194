#pragma once
// Trial start / end detection of the drawing task (paper: completion time runs "from the first pen
// displacement beyond the start line to the final return and immobility at that line").
//
//   kWaiting --(pen down, near the start, > start_threshold_m beyond the line)--> kRunning
//   kRunning --(path covered, pen down within end_radius_m of the end point, still for
//               immobile_s)--> kFinished
#include <cstdint>
#include <vector>

#include "tasks/geometry.hpp"

namespace ceac::tasks {

struct DrawingDetectorConfig {
  /// Displacement beyond the start line that starts the trial (m); absorbs tracking noise.
  double start_threshold_m = 0.003;
  /// The start only counts this close to the start point (m): elsewhere on a closed contour the
  /// pen is also "beyond" the line.
  double start_radius_m = 0.05;
  /// Return: the pen within this distance of the path's end point (m). The paper's 1 cm tolerance,
  /// as the analysis's return_radius_m, so that a trial the server ends is one the analysis can
  /// time.
  double end_radius_m = 0.01;
  /// Immobility: the pen stays down, within this radius (m), for immobile_s.
  double immobile_radius_m = 0.003;
  double immobile_s = 0.5;  ///< how long the pen must stay still at the line (s)
  /// Fraction of the path (in arc-length bins) the pen must have passed near before a return
  /// ends the trial; keeps a pause just after the start from ending it.
  double min_coverage = 0.8;
  double coverage_radius_m = 0.03;  ///< a bin counts as passed when the pen comes this close (m)
  /// Coverage looks for the pen this far ahead of how far along the path it has come (m).
  double coverage_lookahead_m = 0.10;
  int coverage_bins = 40;  ///< arc-length bins of the coverage test
};

enum class DrawingPhase { kWaiting, kRunning, kFinished };
enum class DrawingEvent { kNone, kStarted, kFinished };

class DrawingTrialDetector {
 public:
  DrawingTrialDetector(const Path& path, DrawingDetectorConfig config = {});

  /// One pen sample (time in ns on any monotonic-enough clock, position in the screen frame).
  DrawingEvent update(int64_t t_ns, const Eigen::Vector2d& pen, bool pen_is_down);
  /// The pen was not seen (untracked frames, a gap in time): the stillness at the end must be
  /// observed again from the next frame on.
  void lose_track() { have_anchor_ = false; }

  DrawingPhase phase() const { return phase_; }
  int64_t start_ns() const { return start_ns_; }  ///< first sample beyond the start line
  int64_t end_ns() const { return end_ns_; }      ///< arrival at the line (immobility began)
  double completion_s() const { return (end_ns_ - start_ns_) * 1e-9; }
  double coverage() const;  ///< fraction of bins passed (0..1)

 private:
  const Path& path_;
  DrawingDetectorConfig config_;
  StartLine line_;
  double length_m_;
  std::vector<double> arcs_;  // arc length at each path point (m), for the windowed projection
  DrawingPhase phase_ = DrawingPhase::kWaiting;
  int64_t start_ns_ = 0, end_ns_ = 0;
  std::vector<bool> visited_;
  double progress_m_ = 0.0;  // furthest arc length the pen has covered (m)
  bool have_anchor_ = false;
  Eigen::Vector2d anchor_{0, 0};
  int64_t anchor_ns_ = 0;
};

}  // namespace ceac::tasks
