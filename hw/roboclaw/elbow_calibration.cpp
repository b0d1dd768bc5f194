#include "roboclaw/elbow_calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <sstream>
#include <thread>
#include <utility>

#include "util/clock.hpp"

namespace ceac::hw::roboclaw {

int16_t duty_from_percent(double percent) {
  const double p = std::clamp(percent, -100.0, 100.0);
  return static_cast<int16_t>(std::lround(p / 100.0 * 32767.0));
}

util::Expected<int32_t> drive_to_stop(Client& client, int16_t duty, const StallDetection& stall,
                                      const std::function<void(const std::string&)>& progress,
                                      int64_t request_timeout_ns) {
  const auto deadline = [&] { return util::monotonic_ns() + request_timeout_ns; };
  // Whatever happens below, the motor is left stopped.
  struct StopOnExit {
    Client& c;
    std::function<int64_t()> d;
    ~StopOnExit() {
      for (int i = 0; i < 3 && !c.drive_m1_duty(0, d()).ok(); ++i) {
      }
    }
  } stop_on_exit{client, deadline};

  if (auto s = client.drive_m1_duty(duty, deadline()); !s.ok())
    return s.context("cannot start the motor");
  const int64_t t0 = util::monotonic_ns();
  const auto sample_ns = static_cast<int64_t>(stall.sample_s * 1e9);
  const auto window_ns = static_cast<int64_t>(stall.window_s * 1e9);
  std::deque<std::pair<int64_t, int32_t>> history;  // (time, count) over the last window
  double peak_counts_per_s = 0.0;
  int64_t next_report = t0 + 1'000'000'000;
  for (;;) {
    const auto encoder = client.read_encoder_m1(deadline());
    if (!encoder) return encoder.status().context("cannot read the encoder");
    const int32_t count = encoder->count;
    const int64_t now = util::monotonic_ns();
    history.emplace_back(now, count);
    while (history.size() > 2 && now - history[1].first >= window_ns) history.pop_front();
    const auto& [t_old, c_old] = history.front();
    const double span_s = (now - t_old) * 1e-9;
    const double moved = std::abs(static_cast<double>(count) - c_old);
    if (span_s > 0.0) peak_counts_per_s = std::max(peak_counts_per_s, moved / span_s);
    if (now - t0 >= static_cast<int64_t>(stall.settle_s * 1e9) && now - t_old >= window_ns) {
      const double still =
          std::max<double>(stall.still_counts, stall.still_fraction * peak_counts_per_s * span_s);
      if (moved <= still) return count;
    }
    if (now - t0 > static_cast<int64_t>(stall.max_s * 1e9)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "no end stop within %.0f s (count %d, moving %.0f counts/s): is the arm "
                    "free to move, and the encoder on EN1?",
                    stall.max_s, count, moved / std::max(span_s, 1e-9));
      return util::error_status(buf);
    }
    if (progress && now >= next_report) {
      next_report += 1'000'000'000;
      progress("  count " + std::to_string(count));
    }
    std::this_thread::sleep_for(std::chrono::nanoseconds(sample_ns));
  }
}

util::Expected<Calibration> solve_calibration(const EndStops& s, double margin_deg,
                                              double max_flexion_deg) {
  const double span_deg = s.flexion_stop_deg - s.extension_stop_deg;
  const double span_counts = static_cast<double>(s.flexion_counts) - s.extension_counts;
  if (!(span_deg >= 10.0))
    return util::error_status("the flexion stop (" + std::to_string(s.flexion_stop_deg) +
                              " deg) must be at least 10 deg beyond the extension stop (" +
                              std::to_string(s.extension_stop_deg) + " deg)");
  if (std::abs(span_counts) < 100.0)
    return util::error_status("the encoder moved " + std::to_string(std::lround(span_counts)) +
                              " counts between the two end stops: is the encoder connected to "
                              "EN1 and enabled for M1?");
  Calibration c;
  c.encoder_sign = span_counts > 0 ? 1 : -1;
  c.counts_per_deg = std::abs(span_counts) / span_deg;
  c.offset_counts = static_cast<int32_t>(
      std::lround(s.extension_counts - c.encoder_sign * c.counts_per_deg * s.extension_stop_deg));
  c.min_flexion_deg = s.extension_stop_deg + margin_deg;
  c.max_flexion_deg = s.flexion_stop_deg - margin_deg;
  if (std::isfinite(max_flexion_deg))
    c.max_flexion_deg = std::min(c.max_flexion_deg, max_flexion_deg);
  if (!(c.min_flexion_deg < c.max_flexion_deg))
    return util::error_status("no ROM is left inside the end stops with a margin of " +
                              std::to_string(margin_deg) + " deg");
  return c;
}

std::string calibration_yaml(const RoboclawElbowConfig& b, const Calibration& c, const EndStops& s,
                             const std::string& firmware) {
  std::ostringstream y;
  y.precision(10);
  y << "# Written by `ceac elbow calibrate` (docs/hardware.md). Drive firmware: " << firmware
    << "\n"
    << "# Measured: extension end stop at count " << s.extension_counts << " ("
    << s.extension_stop_deg << " deg), flexion end stop at count " << s.flexion_counts << " ("
    << s.flexion_stop_deg << " deg).\n"
    << "# The RoboClaw's count restarts at 0 at power-up: run `ceac elbow home` after each one\n"
    << "# (it drives to the extension stop and sets the count these keys expect there).\n"
    << "# Merge this into the controller configuration (/etc/ceac/controller.yaml).\n"
    << "elbow:\n"
    << "  backend: roboclaw\n"
    << "  roboclaw:\n"
    << "    device: " << b.device << "\n"
    << "    baud: " << b.baud << "\n"
    << "    address: " << b.address << "\n"
    << "    counts_per_deg: " << c.counts_per_deg << "\n"
    << "    encoder_sign: " << c.encoder_sign << "\n"
    << "    offset_counts: " << c.offset_counts << "\n"
    << "    max_qpps: " << b.max_qpps << "\n"
    << "    accel_deg_s2: " << b.accel_deg_s2 << "\n"
    << "    limits:\n"
    << "      max_velocity_deg_s: " << b.limits.max_velocity_deg_s << "\n"
    << "      min_flexion_deg: " << c.min_flexion_deg << "\n"
    << "      max_flexion_deg: " << c.max_flexion_deg << "\n"
    << "      braking_time_s: " << b.limits.braking_time_s << "\n"
    << "    command_mode: " << b.command_mode << "\n"
    << "    drive_serial_timeout_s: " << b.drive_serial_timeout_s << "\n"
    << "    status_format: " << b.status_format << "\n"
    << "    home_duty_percent: " << b.home_duty_percent << "\n"
    << "    home_stop_flexion_deg: " << s.extension_stop_deg << "\n";
  return y.str();
}

namespace {
int32_t counts_at(const RoboclawElbowConfig& c, double flexion_deg) {
  return static_cast<int32_t>(
      std::lround(c.offset_counts + c.encoder_sign * c.counts_per_deg * flexion_deg));
}
int64_t soon() { return util::monotonic_ns() + 100'000'000; }
}  // namespace

util::Expected<BenchResult> calibrate_on_bench(Client& client, const RoboclawElbowConfig& base,
                                               const BenchOptions& o, const Operator& op) {
  BenchResult r;
  const auto say = [&](const std::string& line) {
    if (op.say) op.say(line);
  };
  auto firmware = client.read_firmware_version(soon());
  if (!firmware) return firmware.status().context("no answer from the drive");
  r.firmware = std::move(firmware).value();
  say("drive: " + r.firmware);
  const int16_t duty = duty_from_percent(o.duty_percent);
  char line[200];
  std::snprintf(line, sizeof line, "driving at %+.1f %% duty to the first end stop (extension)",
                o.duty_percent);
  say(line);
  const auto first = drive_to_stop(client, duty, o.stall, say);
  if (!first) return first.status().context("first end stop");
  say("  stopped at count " + std::to_string(*first));
  std::snprintf(line, sizeof line, "driving at %+.1f %% duty to the second end stop (flexion)",
                -o.duty_percent);
  say(line);
  const auto second = drive_to_stop(client, static_cast<int16_t>(-duty), o.stall, say);
  if (!second) return second.status().context("second end stop");
  say("  stopped at count " + std::to_string(*second));
  const bool flexed = op.confirm_flexed ? op.confirm_flexed() : true;
  r.stops.extension_counts = flexed ? *first : *second;
  r.stops.flexion_counts = flexed ? *second : *first;
  r.stops.extension_stop_deg = o.extension_stop_deg;
  r.stops.flexion_stop_deg = op.flexion_stop_deg ? op.flexion_stop_deg() : NAN;
  if (!std::isfinite(r.stops.flexion_stop_deg))
    return util::error_status("no angle for the flexion end stop");
  auto cal = solve_calibration(r.stops, o.margin_deg, o.max_flexion_deg);
  if (!cal) return cal.status();
  r.calibration = *cal;
  r.config = base;
  r.config.counts_per_deg = cal->counts_per_deg;
  r.config.encoder_sign = cal->encoder_sign;
  r.config.offset_counts = cal->offset_counts;
  r.config.limits.min_flexion_deg = cal->min_flexion_deg;
  r.config.limits.max_flexion_deg = cal->max_flexion_deg;
  r.config.home_duty_percent = flexed ? o.duty_percent : -o.duty_percent;
  r.config.home_stop_flexion_deg = o.extension_stop_deg;
  // The arm is (flexed ? at the second : at the first) stop only if it was not swapped; set the
  // count where it rests so that offset 0 holds from now on.
  if (!flexed) {
    say("(directions swapped: the second stop is the extension stop)");
  }
  const double here_deg = flexed ? r.stops.flexion_stop_deg : r.stops.extension_stop_deg;
  RoboclawElbowConfig zero = r.config;
  zero.offset_counts = 0;
  const int32_t count = counts_at(zero, here_deg);
  // Why the count could not be set, or empty when it was (and reads back within 2 counts).
  std::string not_set;
  if (auto s = client.set_encoder_m1(count, soon()); !s.ok()) {
    not_set = s.message();
  } else if (const auto back = client.read_encoder_m1(soon()); !back) {
    not_set = back.status().message();
  } else if (std::abs(static_cast<int64_t>(back->count) - count) > 2) {
    not_set = "it reads back as " + std::to_string(back->count);
  }
  if (not_set.empty()) {
    r.config.offset_counts = 0;
    r.calibration.offset_counts = 0;
    say("count set to " + std::to_string(count) + " at this stop: offset_counts 0");
  } else {
    say("could not set the count (" + not_set + "): offset_counts " +
        std::to_string(r.config.offset_counts) + " holds until the drive is powered off");
  }
  r.yaml = calibration_yaml(r.config, r.calibration, r.stops, r.firmware);
  return r;
}

util::Expected<int32_t> home(Client& client, const RoboclawElbowConfig& c,
                             const StallDetection& stall,
                             const std::function<void(const std::string&)>& progress) {
  const auto at = drive_to_stop(client, duty_from_percent(c.home_duty_percent), stall, progress);
  if (!at) return at.status().context("homing");
  const int32_t count = counts_at(c, c.home_stop_flexion_deg);
  if (auto s = client.set_encoder_m1(count, soon()); !s.ok())
    return s.context("cannot set the encoder count");
  return count;
}

}  // namespace ceac::hw::roboclaw
