#include "controller_config.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "elbow/elbow_limits_config.hpp"
#include "util/config.hpp"

namespace ceac::controller {
namespace {

std::string deg_s(double v) {
  std::ostringstream out;
  out << std::setprecision(4) << v << " deg/s";
  return out.str();
}

/// Throws unless `backend`'s maximum speed is plausible and `limit_deg_s` (key `key`) is not
/// above it. Refused rather than clamped: a limit the elbow cannot reach is a mistake to see.
void check_backend_speed(const ControllerConfig& cfg, const std::string& backend,
                         const std::string& key, double limit_deg_s) {
  ControllerConfig as = cfg;
  as.backend = backend;
  const double max_deg_s = backend_max_velocity_deg_s(as);
  const std::string max_key = backend == "roboclaw" ? "elbow.roboclaw.max_qpps / counts_per_deg"
                              : backend == "pwm"    ? "elbow.pwm.max_velocity_deg_s"
                                                    : "the simulated E-TWO model";
  if (!(max_deg_s > 0.0 && max_deg_s <= kElbowSpeedCeilingDegS))
    throw util::ConfigError(cfg.source + ": key '" + max_key + "' gives the " + backend +
                            " elbow a maximum speed of " + deg_s(max_deg_s) + ", outside (0, " +
                            deg_s(kElbowSpeedCeilingDegS) + "]");
  if (limit_deg_s > max_deg_s)
    throw util::ConfigError(cfg.source + ": key '" + key + "': " + deg_s(limit_deg_s) +
                            " is above what the " + backend + " elbow can do (" + deg_s(max_deg_s) +
                            ", from " + max_key + "); set it at or below that (docs/control.md)");
}

/// The `elbow:` section into `cfg` (the backend and its settings).
void read_elbow(const util::ConfigReader& r, const std::string& path, ControllerConfig& cfg) {
  // A mistyped key would silently keep its default (an elbow.sim.bogus, a whole section given as
  // a list): each section names its keys.
  r.reject_unknown("elbow", {"backend", "sim", "roboclaw", "pwm"});
  r.reject_unknown("elbow.sim",
                   {"initial_flexion_deg", "position_noise_deg", "motor_time_constant_s"});
  cfg.backend =
      r.get<std::string>("elbow.backend", cfg.backend, util::one_of({"sim", "roboclaw", "pwm"}));
  cfg.sim.initial_flexion_deg =
      r.get<double>("elbow.sim.initial_flexion_deg", cfg.sim.initial_flexion_deg,
                    util::in_range(kElbowMinFlexionDeg, kElbowMaxFlexionDeg));
  cfg.sim.position_noise_deg = r.get<double>("elbow.sim.position_noise_deg",
                                             cfg.sim.position_noise_deg, util::in_range(0, 10));
  cfg.sim.motor_time_constant_s = r.get<double>(
      "elbow.sim.motor_time_constant_s", cfg.sim.motor_time_constant_s, util::in_range(0.001, 1));
  if (r.has("elbow.roboclaw")) {
    if (r.has("elbow.roboclaw.loop_period_s"))
      throw util::ConfigError(path +
                              ": key 'elbow.roboclaw.loop_period_s' is the controller's "
                              "'loop.period_s': set that one");
    cfg.roboclaw = hw::roboclaw_config_from(r.child("elbow.roboclaw"));
  }
  if (r.has("elbow.pwm")) cfg.pwm = hw::pwm_config_from(r.child("elbow.pwm"));
}

}  // namespace

ControllerConfig load_elbow_config(const std::string& path) {
  ControllerConfig cfg;
  if (path.empty()) return cfg;
  read_elbow(util::ConfigReader::from_file(path), path, cfg);
  return cfg;
}

std::optional<LiveBoundBreach> outside_live_bounds(const control::Parameters& law,
                                                   const LiveBounds& bounds) {
  if (law.deadzone_deg > bounds.max_deadzone_deg)
    return LiveBoundBreach{"deadzone_deg", law.deadzone_deg, "above", "max_deadzone_deg",
                           bounds.max_deadzone_deg};
  if (law.gain_per_s > bounds.max_gain_per_s)
    return LiveBoundBreach{"gain_per_s", law.gain_per_s, "above", "max_gain_per_s",
                           bounds.max_gain_per_s};
  if (law.cutoff_hz < bounds.min_cutoff_hz)
    return LiveBoundBreach{"cutoff_hz", law.cutoff_hz, "below", "min_cutoff_hz",
                           bounds.min_cutoff_hz};
  if (law.cutoff_hz > bounds.max_cutoff_hz)
    return LiveBoundBreach{"cutoff_hz", law.cutoff_hz, "above", "max_cutoff_hz",
                           bounds.max_cutoff_hz};
  return std::nullopt;
}

ControllerConfig load_config(const std::string& path) {
  ControllerConfig cfg;
  if (path.empty()) return cfg;
  cfg.source = path;
  NodeConfig& c = cfg.node;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"mode", "law", "limits", "input", "loop", "elbow", "live", "realtime"});
  // Each section's keys too: a typo (limits.max_velocty_deg_s) kept the default without a word.
  r.reject_unknown("law", {"deadzone_deg", "cutoff_hz", "gain_per_s"});
  r.reject_unknown("limits",
                   {"max_velocity_deg_s", "min_flexion_deg", "max_flexion_deg", "braking_time_s"});
  r.reject_unknown("input", {"rate_hz", "deadline_periods", "deadline_s", "max_dt_s", "source_id",
                             "release_s", "max_abs_phi_deg", "start_max_abs_phi_deg"});
  r.reject_unknown("loop", {"period_s", "watchdog_s"});
  c.mode = r.get<std::string>("mode", c.mode, util::one_of({"ceac", "ccc", "locked"}));
  // Every law parameter and limit in a physically meaningful range, named with its key: 1e308
  // is a finite number, and limits.max_velocity_deg_s: 1e308 disabled the velocity clamp. The
  // law's ranges are the widest the live bounds (live.*) may be set to.
  c.law.deadzone_deg = r.get<double>("law.deadzone_deg", c.law.deadzone_deg, util::in_range(0, 45));
  c.law.cutoff_hz = r.get<double>("law.cutoff_hz", c.law.cutoff_hz, util::in_range(0.001, 10));
  c.law.gain_per_s = r.get<double>("law.gain_per_s", c.law.gain_per_s, util::in_range(0, 100));
  if (auto e = control::validate(c.law)) throw util::ConfigError(path + ": law: " + *e);
  // The velocity against the backend's own maximum: apply_tighter_limits (after --sim).
  r.get<double>("limits.max_velocity_deg_s", 0.0, util::in_range(0.1, kElbowSpeedCeilingDegS));
  for (const char* key : {"limits.min_flexion_deg", "limits.max_flexion_deg"})
    r.get<double>(key, 0.0, util::in_range(kElbowMinFlexionDeg, kElbowMaxFlexionDeg));
  // 0 s would let the elbow coast past its soft limit at full speed (no braking margin).
  r.get<double>("limits.braking_time_s", 0.0, util::in_range(0.01, 5));
  hw::read_elbow_limits(r, c.limits);
  c.limits.max_dt_s = r.get<double>("input.max_dt_s", c.limits.max_dt_s, util::in_range(0.001, 10));
  // The deadline is a number of tracker periods (a fixed 50 ms was 3 periods of a 60 Hz feed:
  // 10 % loss stopped the elbow 8 times in 20 s), unless set in seconds.
  const double rate_hz = r.get<double>("input.rate_hz", 90.0, util::in_range(1, 2000));
  const double periods = r.get<double>("input.deadline_periods", 5.0, util::in_range(1, 100));
  c.input_deadline_s = periods / rate_hz;
  if (r.has("input.deadline_s") && (r.has("input.rate_hz") || r.has("input.deadline_periods")))
    throw util::ConfigError(path + ": set input.deadline_s or input.rate_hz / " +
                            "input.deadline_periods, not both");
  c.input_deadline_s =
      r.get<double>("input.deadline_s", c.input_deadline_s, util::in_range(0.001, 5));
  if (!(c.input_deadline_s >= 0.001 && c.input_deadline_s <= 5))
    throw util::ConfigError(path + ": input.deadline_periods / input.rate_hz gives a deadline of " +
                            std::to_string(c.input_deadline_s) + " s, outside 0.001..5 s");
  c.input_source_id = r.get<std::string>("input.source_id", c.input_source_id);
  c.input_release_s = r.get<double>("input.release_s", c.input_release_s, util::in_range(0.0, 60));
  c.limits.max_abs_phi_deg =
      r.get<double>("input.max_abs_phi_deg", c.limits.max_abs_phi_deg, util::in_range(10, 180));
  c.limits.start_max_abs_phi_deg = r.get<double>(
      "input.start_max_abs_phi_deg", c.limits.start_max_abs_phi_deg, util::in_range(0, 45));
  c.loop_period_s = r.get<double>("loop.period_s", c.loop_period_s, util::in_range(0.0002, 0.1));
  c.watchdog_s = r.get<double>("loop.watchdog_s", c.watchdog_s, util::in_range(0.005, 5));
  if (!(c.watchdog_s > c.loop_period_s))  // else it trips between two healthy iterations
    throw util::ConfigError(path + ": key 'loop.watchdog_s' must exceed 'loop.period_s'");
  c.live.max_deadzone_deg =
      r.get<double>("live.max_deadzone_deg", c.live.max_deadzone_deg, util::in_range(0, 45));
  c.live.max_gain_per_s =
      r.get<double>("live.max_gain_per_s", c.live.max_gain_per_s, util::in_range(0, 100));
  c.live.min_cutoff_hz =
      r.get<double>("live.min_cutoff_hz", c.live.min_cutoff_hz, util::in_range(0.001, 10));
  c.live.max_cutoff_hz =
      r.get<double>("live.max_cutoff_hz", c.live.max_cutoff_hz, util::in_range(0.001, 10));
  if (!(c.live.min_cutoff_hz <= c.live.max_cutoff_hz))
    throw util::ConfigError(path + ": key 'live.min_cutoff_hz' must not exceed " +
                            "'live.max_cutoff_hz'");
  // The configured law must itself be inside the live bounds: otherwise a session could never
  // restore it.
  // Named, key and values: "law is outside the live bounds (live.*)" left the operator to guess.
  if (const auto b = outside_live_bounds(c.law, c.live)) {
    std::ostringstream m;
    m << path << ": key 'law." << b->parameter << "' (" << b->value << ") is " << b->rule
      << " 'live." << b->bound << "' (" << b->limit << "): the live bounds must admit the "
      << "configured law, or a session could never restore it";
    throw util::ConfigError(m.str());
  }
  if (r.has("live"))
    r.reject_unknown("live",
                     {"max_deadzone_deg", "max_gain_per_s", "min_cutoff_hz", "max_cutoff_hz"});
  if (r.has("realtime")) r.reject_unknown("realtime", {"priority", "lock_memory"});
  cfg.realtime.priority = r.get<int>(
      "realtime.priority", cfg.realtime.priority, [](const int& p) -> std::optional<std::string> {
        if (p < 0 || p > 99) return std::string("must be 0 (off) or a SCHED_FIFO priority 1..99");
        return std::nullopt;
      });
  cfg.realtime.lock_memory = r.get<bool>("realtime.lock_memory", cfg.realtime.lock_memory);
  read_elbow(r, path, cfg);
  // A backend section's own velocity limit, where written, against that backend's maximum
  // (whichever backend is selected: --sim may change it); the top-level limit is checked
  // against the backend in use by apply_tighter_limits.
  for (const std::string backend : {"roboclaw", "pwm"}) {
    const std::string key = "elbow." + backend + ".limits.max_velocity_deg_s";
    if (r.has(key))
      check_backend_speed(cfg, backend, key,
                          backend == "pwm" ? cfg.pwm.limits.max_velocity_deg_s
                                           : cfg.roboclaw.limits.max_velocity_deg_s);
  }
  // The drive's wire-time check (one read()+write() per loop period) uses the loop's own period.
  cfg.roboclaw.loop_period_s = c.loop_period_s;
  return cfg;
}

hw::ElbowLimits elbow_limits(const control::LoopConfig& c) {
  return {c.max_velocity_deg_s, c.min_flexion_deg, c.max_flexion_deg, c.braking_time_s};
}

double backend_max_velocity_deg_s(const ControllerConfig& c) {
  if (c.backend == "roboclaw") return c.roboclaw.max_qpps / c.roboclaw.counts_per_deg;
  if (c.backend == "pwm") return c.pwm.max_velocity_deg_s;
  return std::min(c.sim.max_flexion_velocity_deg_s, c.sim.max_extension_velocity_deg_s);
}

void apply_tighter_limits(ControllerConfig& c) {
  hw::ElbowLimits* backend = c.backend == "roboclaw" ? &c.roboclaw.limits
                             : c.backend == "pwm"    ? &c.pwm.limits
                                                     : nullptr;
  check_backend_speed(c, c.backend, "limits.max_velocity_deg_s", c.node.limits.max_velocity_deg_s);
  hw::ElbowLimits limits = elbow_limits(c.node.limits);
  if (backend) limits = hw::tighter(limits, *backend, "limits and elbow." + c.backend + ".limits");
  hw::set_loop_limits(c.node.limits, limits);
  c.roboclaw.limits = limits;
  c.pwm.limits = limits;
}

std::unique_ptr<hw::ElbowInterface> make_elbow(const ControllerConfig& c) {
  if (c.backend == "roboclaw") return std::make_unique<hw::RoboclawElbow>(c.roboclaw);
  if (c.backend == "pwm") return std::make_unique<hw::PwmElbow>(c.pwm);
  return std::make_unique<hw::SimElbow>(c.sim, hw::SimElbow::Clock{}, elbow_limits(c.node.limits));
}

}  // namespace ceac::controller
