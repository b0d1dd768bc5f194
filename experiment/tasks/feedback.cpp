#include "tasks/feedback.hpp"

namespace ceac::tasks {

void ZoneFeedback::reset() {
  inside_ = green_ = wanted_ = have_switch_ = false;
  last_switch_ns_ = 0;
}

bool ZoneFeedback::update(int64_t t_ns, bool eligible, double distance_m,
                          double zone_half_width_m) {
  const double half = 0.5 * config_.edge_hysteresis_m;
  inside_ =
      inside_ ? distance_m <= zone_half_width_m + half : distance_m <= zone_half_width_m - half;
  wanted_ = eligible && inside_;
  if (wanted_ == green_) return green_;
  const double since_s = (t_ns - last_switch_ns_) * 1e-9;
  // A clock going back (another source) must not freeze the colour: it counts as long ago.
  if (!have_switch_ || since_s < 0.0 || since_s >= config_.min_switch_interval_s) {
    green_ = wanted_;
    have_switch_ = true;
    last_switch_ns_ = t_ns;
    ++switches_;
  }
  return green_;
}

}  // namespace ceac::tasks
