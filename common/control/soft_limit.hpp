#pragma once
// The soft range-of-motion rule, one function for both layers that enforce it (the controller's
// ControlLoop and every elbow backend).
//
// A drive does not stop the instant it is told to: the E-TWO's speed follows its command with a
// lag (sim: 0.05 s), and the next command comes a loop period later. Checking only "is the
// measured position past the limit" let the simulated elbow coast to 137.7 deg for a 135 deg
// limit. So towards a limit the speed is at most (distance to the limit) / braking_time_s: the
// elbow slows down as it approaches and, with braking_time_s >= 4 x the drive's lag plus a loop
// period (a critically damped approach), never passes the limit. Below kCreep_deg_s the command
// is 0 (no endless creeping towards the limit). Leaving a limit is always allowed.
#include <algorithm>
#include <cmath>

namespace ceac::control {

inline constexpr double kCreep_deg_s = 0.5;  ///< slower than this towards a limit: stop (deg/s)

/// `v`: extension velocity (deg/s; + extends = flexion decreases), already clamped to the
/// actuator maximum. Returns the velocity allowed at `flexion_deg`; `*at_limit` (if given) is
/// set when the soft ROM reduced it.
inline double soft_limited(double v, double flexion_deg, double min_flexion_deg,
                           double max_flexion_deg, double braking_time_s,
                           bool* at_limit = nullptr) {
  const double t = braking_time_s > 0.0 ? braking_time_s : 0.0;
  double allowed = v;
  if (v > 0.0) {  // extending, towards min_flexion_deg
    const double d = flexion_deg - min_flexion_deg;
    allowed = d <= 0.0 ? 0.0 : (t > 0.0 ? std::min(v, d / t) : v);
  } else if (v < 0.0) {  // flexing, towards max_flexion_deg
    const double d = max_flexion_deg - flexion_deg;
    allowed = d <= 0.0 ? 0.0 : (t > 0.0 ? std::max(v, -d / t) : v);
  }
  if (allowed != v && std::fabs(allowed) < kCreep_deg_s) allowed = 0.0;
  if (at_limit) *at_limit = allowed != v;
  return allowed;
}

}  // namespace ceac::control
