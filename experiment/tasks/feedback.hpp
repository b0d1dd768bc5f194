#pragma once
// The colour the drawing screen shows (green in the tolerance zone, white outside), with two kinds
// of hysteresis so that a pen riding the zone edge does not make the whole screen flash: a band
// around the edge (enter inside it, leave outside it; absorbs tracking noise) and a minimum time
// between two changes of the shown colour, which bounds the rate whatever the pen does (a change
// asked for earlier is shown as soon as the interval has passed). Pure logic.
#include <cstdint>

namespace ceac::tasks {

struct ZoneFeedbackConfig {
  /// Total width of the band around the zone edge (m): green from distance <= zone - h/2, white
  /// again from distance > zone + h/2. 1 mm: above the pen's tracking noise (~0.2 mm), small
  /// against the 1 cm zone.
  double edge_hysteresis_m = 0.001;
  /// Shown colour changes at least this far apart (s). 0.35 s: at most 3 changes in any second,
  /// the flash limit of accessibility guidance (WCAG 2.3.1).
  double min_switch_interval_s = 0.35;
};

class ZoneFeedback {
 public:
  explicit ZoneFeedback(ZoneFeedbackConfig config = {}) : config_(config) {}

  /// Back to white, no history (a new trial).
  void reset();
  /// One sample at t_ns: `eligible` = feedback on and the pen tracked (and down, if so
  /// configured); `distance_m` from the path; returns the colour to show (true = green).
  bool update(int64_t t_ns, bool eligible, double distance_m, double zone_half_width_m);
  bool green() const { return green_; }
  /// The colour asked for by the last sample (before the minimum interval).
  bool wanted() const { return wanted_; }
  uint64_t switches() const { return switches_; }

 private:
  ZoneFeedbackConfig config_;
  bool inside_ = false;  // geometric state with the edge band
  bool green_ = false, wanted_ = false;
  bool have_switch_ = false;
  int64_t last_switch_ns_ = 0;
  uint64_t switches_ = 0;
};

}  // namespace ceac::tasks
