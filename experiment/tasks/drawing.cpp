#include "tasks/drawing.hpp"

#include <algorithm>

namespace ceac::tasks {

DrawingTrialDetector::DrawingTrialDetector(const Path& path, DrawingDetectorConfig config)
    : path_(path),
      config_(config),
      line_(start_line(path)),
      length_m_(path.length_m()),
      arcs_(segment_start_arcs(path)),
      visited_(static_cast<size_t>(std::max(1, config.coverage_bins)), false) {}

double DrawingTrialDetector::coverage() const {
  return static_cast<double>(std::count(visited_.begin(), visited_.end(), true)) /
         static_cast<double>(visited_.size());
}

DrawingEvent DrawingTrialDetector::update(int64_t t_ns, const Eigen::Vector2d& pen,
                                          bool pen_is_down) {
  switch (phase_) {
    case DrawingPhase::kWaiting:
      if (pen_is_down && (pen - line_.origin).norm() <= config_.start_radius_m &&
          line_.signed_distance(pen) > config_.start_threshold_m) {
        phase_ = DrawingPhase::kRunning;
        start_ns_ = t_ns;
        have_anchor_ = false;
        return DrawingEvent::kStarted;
      }
      return DrawingEvent::kNone;
    case DrawingPhase::kRunning: {
      if (pen_is_down) {
        // Coverage follows the pen along the path: the part ahead of how far it has come, the
        // nearer along the path where two parts are about as close, so that a path that runs
        // over itself (out and back) is covered in order. A pen put down elsewhere is found on
        // the whole path.
        constexpr double kTieM = 0.001;
        Projection proj = project_within(path_, arcs_, pen, progress_m_,
                                         progress_m_ + config_.coverage_lookahead_m, kTieM);
        if (proj.distance_m > config_.coverage_radius_m) proj = project(path_, pen);
        if (proj.distance_m <= config_.coverage_radius_m) {
          const auto bin = static_cast<size_t>(proj.arc_m / length_m_ * visited_.size());
          visited_[std::min(bin, visited_.size() - 1)] = true;
          progress_m_ = std::max(progress_m_, proj.arc_m);
        }
      }
      // Immobility: a window anchored at the first sample of the current still period, spent
      // wholly pen down inside the end zone, as the analysis reads it. A pen held in the air
      // above the line has not returned to it.
      const bool at_end = (pen - path_.points.back()).norm() <= config_.end_radius_m;
      if (!pen_is_down || !at_end) {
        have_anchor_ = false;
        return DrawingEvent::kNone;
      }
      if (!have_anchor_ || (pen - anchor_).norm() > config_.immobile_radius_m) {
        have_anchor_ = true;
        anchor_ = pen;
        anchor_ns_ = t_ns;
      }
      const bool still = (t_ns - anchor_ns_) * 1e-9 >= config_.immobile_s;
      if (still && coverage() >= config_.min_coverage) {
        phase_ = DrawingPhase::kFinished;
        end_ns_ = anchor_ns_;
        return DrawingEvent::kFinished;
      }
      return DrawingEvent::kNone;
    }
    case DrawingPhase::kFinished:
      return DrawingEvent::kNone;
  }
  return DrawingEvent::kNone;
}

}  // namespace ceac::tasks
