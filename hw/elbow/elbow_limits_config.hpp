#pragma once
// Reads the `limits:` section every elbow-facing configuration has (the controller's and each
// backend's): velocity clamp and soft ROM, with the same keys, rules and errors everywhere.
#include <algorithm>
#include <string>

#include "elbow/elbow_interface.hpp"
#include "util/config.hpp"

namespace ceac::hw {

/// The tighter of two sets of limits: the lower velocity, the narrower ROM (their overlap).
/// Throws util::ConfigError if the ROMs do not overlap; `what` names the two sources.
inline ElbowLimits tighter(const ElbowLimits& a, const ElbowLimits& b, const std::string& what) {
  ElbowLimits t{std::min(a.max_velocity_deg_s, b.max_velocity_deg_s),
                std::max(a.min_flexion_deg, b.min_flexion_deg),
                std::min(a.max_flexion_deg, b.max_flexion_deg),
                std::max(a.braking_time_s, b.braking_time_s)};
  if (!(t.min_flexion_deg < t.max_flexion_deg))
    throw util::ConfigError(what + ": the ROMs do not overlap");
  return t;
}

/// Fills limits.max_velocity_deg_s (> 0), limits.min_flexion_deg < limits.max_flexion_deg from
/// `r`, keeping the given values as defaults. Works for any struct with those fields
/// (hw::ElbowLimits, control::Limits). Throws util::ConfigError naming the file and keys.
template <typename Limits>
void read_elbow_limits(const util::ConfigReader& r, Limits& limits) {
  limits.max_velocity_deg_s =
      r.get<double>("limits.max_velocity_deg_s", limits.max_velocity_deg_s, util::positive());
  limits.min_flexion_deg = r.get<double>("limits.min_flexion_deg", limits.min_flexion_deg);
  limits.max_flexion_deg = r.get<double>("limits.max_flexion_deg", limits.max_flexion_deg);
  limits.braking_time_s =
      r.get<double>("limits.braking_time_s", limits.braking_time_s, util::in_range(0.0, 5.0));
  if (!(limits.min_flexion_deg < limits.max_flexion_deg))
    throw util::ConfigError(r.source() + ": key 'limits.min_flexion_deg' must be below " +
                            "'limits.max_flexion_deg'");
}

}  // namespace ceac::hw
