#include "roboclaw/roboclaw_elbow.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include "elbow/elbow_limits_config.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"

namespace ceac::hw {

using roboclaw::Client;

RoboclawElbowConfig roboclaw_config_from(const util::ConfigReader& r, RoboclawElbowConfig c) {
  r.reject_unknown("", {"device",
                        "baud",
                        "address",
                        "counts_per_deg",
                        "offset_counts",
                        "encoder_sign",
                        "max_qpps",
                        "accel_deg_s2",
                        "limits",
                        "timeout_ms",
                        "max_attempts",
                        "loop_period_s",
                        "command_mode",
                        "resend_speed_fraction",
                        "drive_serial_timeout_s",
                        "status_every",
                        "status_bytes",
                        "status_format",
                        "home_duty_percent",
                        "home_stop_flexion_deg"});
  c.device = r.get<std::string>("device", c.device);
  c.baud = r.get<int>("baud", c.baud, [](const int& b) -> std::optional<std::string> {
    try {
      roboclaw::SerialPort::baud_constant(b);
    } catch (const roboclaw::SerialError& e) {
      return std::string("is not a RoboClaw baud rate");
    }
    return std::nullopt;
  });
  c.address = r.get<int>("address", c.address, [](const int& a) -> std::optional<std::string> {
    if (a < 0x80 || a > 0x87) return std::string("must be in [128, 135] (0x80..0x87)");
    return std::nullopt;
  });
  c.counts_per_deg = r.get("counts_per_deg", c.counts_per_deg, util::positive());
  c.offset_counts = r.get<int>("offset_counts", c.offset_counts);
  c.encoder_sign =
      r.get<int>("encoder_sign", c.encoder_sign, [](const int& s) -> std::optional<std::string> {
        if (s != 1 && s != -1) return std::string("must be 1 or -1");
        return std::nullopt;
      });
  c.max_qpps = r.get("max_qpps", c.max_qpps, util::positive());
  c.accel_deg_s2 = r.get("accel_deg_s2", c.accel_deg_s2, util::positive());
  hw::read_elbow_limits(r, c.limits);
  const auto positive_int = [](const int& v) -> std::optional<std::string> {
    if (v <= 0) return std::string("must be > 0");
    return std::nullopt;
  };
  c.timeout_ms = r.get<int>("timeout_ms", c.timeout_ms, positive_int);
  c.max_attempts = r.get<int>("max_attempts", c.max_attempts, positive_int);
  c.loop_period_s = r.get("loop_period_s", c.loop_period_s, util::positive());
  c.command_mode =
      r.get<std::string>("command_mode", c.command_mode, util::one_of({"position", "speed"}));
  c.resend_speed_fraction =
      r.get("resend_speed_fraction", c.resend_speed_fraction, util::in_range(0.0, 1.0));
  c.drive_serial_timeout_s =
      r.get("drive_serial_timeout_s", c.drive_serial_timeout_s, util::in_range(0.0, 25.5));
  c.status_every = r.get<int>("status_every", c.status_every, positive_int);
  if (r.has("status_bytes")) {
    // The older key: the width implies the bit map.
    const int bytes = r.get<int>("status_bytes", 4, [](const int& v) -> std::optional<std::string> {
      if (v != 2 && v != 4) return std::string("must be 2 or 4");
      return std::nullopt;
    });
    c.status_format = bytes == 2 ? "legacy" : "v4";
  }
  c.home_duty_percent = r.get<double>("home_duty_percent", c.home_duty_percent,
                                      [](const double& v) -> std::optional<std::string> {
                                        if (!(std::abs(v) >= 1.0 && std::abs(v) <= 50.0))
                                          return std::string(
                                              "must be within +-[1, 50] % (slow: the arm "
                                              "runs into its end stop)");
                                        return std::nullopt;
                                      });
  c.home_stop_flexion_deg =
      r.get("home_stop_flexion_deg", c.home_stop_flexion_deg, util::in_range(-30.0, 30.0));
  c.status_format =
      r.get<std::string>("status_format", c.status_format, util::one_of({"auto", "v4", "legacy"}));
  return c;
}

WireBudget wire_budget(const RoboclawElbowConfig& c) {
  WireBudget b;
  // Requests [address, command] and replies [data, CRC]; writes [address, command, data, CRC]
  // and the ack (manual, command list).
  const int status_data = c.status_format == "legacy" ? 2 : 4;
  b.read_bytes = (2 + 5 + 2) + (2 + 5 + 2) + (2 + status_data + 2);               // 16, 18, 90
  b.write_bytes = c.command_mode == "position" ? 2 + 17 + 2 + 1 : 2 + 8 + 2 + 1;  // 65 or 38
  const double byte_ms = 10.0 * 1000.0 / c.baud;
  b.read_ms = b.read_bytes * byte_ms;
  b.write_ms = b.write_bytes * byte_ms;
  b.cycle_ms = b.read_ms + b.write_ms;
  const double silence_ms = roboclaw::kResendSilenceNs * 1e-6;
  b.attempt_ms = (c.timeout_ms - (c.max_attempts - 1) * silence_ms) / c.max_attempts;
  // A USB connection (CDC ACM) has no baud-limited line.
  const bool usb = c.device.rfind("/dev/ttyACM", 0) == 0;
  char buf[512];
  if (b.attempt_ms <= 0.0) {
    std::snprintf(buf, sizeof buf,
                  "timeout_ms %d cannot hold %d attempts: each retry first waits %.0f ms of "
                  "silence (the drive's packet timeout), leaving %.1f ms per attempt; raise "
                  "timeout_ms or lower max_attempts",
                  c.timeout_ms, c.max_attempts, silence_ms, b.attempt_ms);
    b.problem = util::error_status(buf);
  } else if (!usb && std::max(b.read_ms, b.write_ms) > b.attempt_ms) {
    std::snprintf(buf, sizeof buf,
                  "%d baud is too slow for the loop: one read() is %d bytes = %.1f ms on the "
                  "wire and one write() %d bytes = %.1f ms, but one attempt has %.1f ms "
                  "(timeout_ms %d, max_attempts %d, %.0f ms of silence before a retry); use "
                  "230400 (the ISIR set-up) or 460800 baud, or raise timeout_ms",
                  c.baud, b.read_bytes, b.read_ms, b.write_bytes, b.write_ms, b.attempt_ms,
                  c.timeout_ms, c.max_attempts, silence_ms);
    b.problem = util::error_status(buf);
  } else if (!usb && b.cycle_ms > c.loop_period_s * 1000.0) {
    std::snprintf(buf, sizeof buf,
                  "%d baud is too slow for the loop: one read() + write() is %d bytes = %.1f ms "
                  "on the wire, longer than loop_period_s %.1f ms; use 230400 (the ISIR "
                  "set-up) or 460800 baud",
                  c.baud, b.read_bytes + b.write_bytes, b.cycle_ms, c.loop_period_s * 1000.0);
    b.problem = util::error_status(buf);
  }
  return b;
}

RoboclawElbow::RoboclawElbow(RoboclawElbowConfig config)
    : cfg_(std::move(config)),
      client_(port_, static_cast<uint8_t>(cfg_.address), cfg_.max_attempts, cfg_.baud) {}

RoboclawElbow::~RoboclawElbow() { deactivate(); }

int64_t RoboclawElbow::deadline() const {
  return util::monotonic_ns() + static_cast<int64_t>(cfg_.timeout_ms) * 1'000'000;
}

int32_t RoboclawElbow::deg_to_counts(double flexion_deg) const {
  return static_cast<int32_t>(
      std::lround(cfg_.offset_counts + cfg_.encoder_sign * cfg_.counts_per_deg * flexion_deg));
}

double RoboclawElbow::counts_to_deg(int32_t counts) const {
  return (static_cast<double>(counts) - cfg_.offset_counts) /
         (cfg_.encoder_sign * cfg_.counts_per_deg);
}

util::Status RoboclawElbow::configure() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!(cfg_.counts_per_deg > 0.0))
    return util::error_status("roboclaw: counts_per_deg must be > 0");
  if (cfg_.encoder_sign != 1 && cfg_.encoder_sign != -1)
    return util::error_status("roboclaw: encoder_sign must be 1 or -1");
  if (!(cfg_.limits.min_flexion_deg < cfg_.limits.max_flexion_deg))
    return util::error_status("roboclaw: min_flexion_deg must be below max_flexion_deg");
  if (const auto budget = wire_budget(cfg_); !budget.problem.ok())
    return budget.problem.context("roboclaw");
  try {
    port_.open(cfg_.device, cfg_.baud);
  } catch (const roboclaw::SerialError& e) {
    return util::error_status(std::string("roboclaw: ") + e.what());
  }
  // Start-up is not time-critical: give the first exchange a generous budget.
  const int64_t budget_ns = std::max<int64_t>(200, cfg_.timeout_ms) * 1'000'000;
  auto firmware = client_.read_firmware_version(util::monotonic_ns() + budget_ns);
  if (!firmware) {
    std::ostringstream what;
    what << "roboclaw: no answer from address 0x" << std::hex << cfg_.address << std::dec << " on "
         << cfg_.device << " at " << cfg_.baud << " baud";
    port_.close();
    return firmware.status().context(what.str());
  }
  firmware_ = std::move(firmware).value();
  version_ = roboclaw::parse_firmware_version(firmware_);
  if (cfg_.status_format == "auto") {
    if (!version_) {
      port_.close();
      return util::error_status(
          "roboclaw: cannot tell the firmware version from its reply '" + firmware_ +
          "' (command 21), so not which status bit map it uses: set status_format: v4 "
          "(firmware 4.x) or legacy (older)");
    }
    format_ = version_->major >= 4 ? roboclaw::StatusFormat::kV4 : roboclaw::StatusFormat::kLegacy;
  } else {
    format_ = cfg_.status_format == "legacy" ? roboclaw::StatusFormat::kLegacy
                                             : roboclaw::StatusFormat::kV4;
  }
  configured_ = true;
  return util::ok_status();
}

util::Status RoboclawElbow::activate() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!configured_)
    return util::error_status("roboclaw: activate() before a successful configure()");
  const int64_t budget = util::monotonic_ns() + std::max<int64_t>(200, cfg_.timeout_ms) * 1'000'000;
  if (cfg_.drive_serial_timeout_s > 0.0) {
    const auto tenths =
        static_cast<uint8_t>(std::clamp(std::lround(cfg_.drive_serial_timeout_s * 10.0), 1L, 255L));
    // Command 14 came with firmware 4.x: an older drive does not know it (no ack). Not a
    // reason to refuse the elbow, but the protection it gave is gone, and that is said.
    const bool known_missing = version_ && version_->major < 4;
    bool set = false;
    if (!known_missing) {
      const util::Status s = client_.set_serial_timeout(tenths, budget);
      if (!s.ok() && version_ && version_->major >= 4)
        return s.context("roboclaw: cannot set the drive serial timeout");
      set = s.ok();
    }
    if (!set) {
      const bool first = missing_protection_.empty();
      missing_protection_ =
          "firmware '" + firmware_ +
          "' has no serial timeout (command 14): the drive will NOT stop motor 1 by itself if "
          "the Pi stops sending. Only the controller's stops remain (deactivate, the "
          "watchdog's emergency_stop when the line is free); in position mode a move still "
          "ends at the ROM limit, in speed mode the last speed goes on. Update the drive to "
          "firmware 4.x (Motion Studio) to get the drive-side stop back";
      if (first) spdlog::warn("roboclaw: {}", missing_protection_);
    }
  }
  if (auto s = client_.drive_m1_speed(0, budget); !s.ok())
    return s.context("roboclaw: cannot stop motor 1");
  const auto bits = client_.read_status(format_, budget);
  if (!bits) return bits.status().context("roboclaw: cannot read the drive status");
  last_status_ = *bits;
  if (const uint32_t errors = roboclaw::status::error_bits(*bits, format_))
    return util::error_status("roboclaw: drive reports " +
                              roboclaw::status::describe(errors, format_));
  active_ = true;
  move_.reset();
  return util::ok_status();
}

void RoboclawElbow::deactivate() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  active_ = false;
  move_.reset();
  if (!port_.is_open()) return;
  // Speed 0 without a ramp: stop at once. Best effort within the usual budget.
  (void)client_.drive_m1_speed(0, deadline());
}

bool RoboclawElbow::emergency_stop() {
  std::unique_lock<std::mutex> lock(io_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return false;  // a packet is on the wire: the drive's timeout acts
  active_ = false;
  move_.reset();
  if (!port_.is_open()) return true;
  return client_.drive_m1_speed(0, deadline()).ok();
}

util::Status RoboclawElbow::read(ElbowReading& out) {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!configured_) return util::error_status("roboclaw: read() before a successful configure()");
  const int64_t until = deadline();
  const auto encoder = client_.read_encoder_m1(until);
  if (!encoder) return encoder.status().context("roboclaw: encoder");
  const auto qpps = client_.read_speed_m1(until);
  if (!qpps) return qpps.status().context("roboclaw: speed");
  if (reads_++ % static_cast<unsigned>(cfg_.status_every) == 0) {
    const auto bits = client_.read_status(format_, until);
    if (!bits) return bits.status().context("roboclaw: status");
    last_status_ = *bits;
  }
  out.flexion_deg = counts_to_deg(encoder->count);
  // Flexion rate = counts rate / (sign * cpd); extension velocity is its opposite.
  out.extension_velocity_deg_s =
      -static_cast<double>(*qpps) / (cfg_.encoder_sign * cfg_.counts_per_deg);
  const uint32_t errors = roboclaw::status::error_bits(last_status_, format_);
  out.fault = errors != 0;
  out.fault_detail = errors ? roboclaw::status::describe(errors, format_) : std::string();
  last_flexion_deg_ = out.flexion_deg;
  have_reading_ = true;
  return util::ok_status();
}

util::Status RoboclawElbow::write(double extension_velocity_deg_s) {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!active_) return util::error_status("roboclaw: write while not active");
  const int64_t until = deadline();
  double v = extension_velocity_deg_s;
  if (!std::isfinite(v)) v = 0.0;
  v = std::clamp(v, -cfg_.limits.max_velocity_deg_s, cfg_.limits.max_velocity_deg_s);
  // Software ROM (speed mode; position mode targets the ROM ends and the drive decelerates):
  // slow down towards, and stop at, each limit from the last measured position.
  if (cfg_.command_mode == "speed" && have_reading_)
    v = control::soft_limited(v, last_flexion_deg_, cfg_.limits.min_flexion_deg,
                              cfg_.limits.max_flexion_deg, cfg_.limits.braking_time_s);
  const double counts_rate =
      std::clamp(cfg_.encoder_sign * cfg_.counts_per_deg * -v, -cfg_.max_qpps, cfg_.max_qpps);
  auto qpps = static_cast<int32_t>(std::lround(counts_rate));
  const auto accel = static_cast<uint32_t>(std::lround(cfg_.accel_deg_s2 * cfg_.counts_per_deg));
  if (qpps == 0 || cfg_.command_mode == "speed") {
    move_.reset();
    return client_.drive_m1_speed_accel(accel, qpps, until).context("roboclaw: speed command");
  }
  // Position mode: move at |qpps| towards the ROM end we are heading to; the drive decelerates
  // and holds there on its own. The same move is not sent again: each command 65 restarts the
  // drive's profile, and 22 bytes every loop period would take the line from the reads.
  const double target_deg = v > 0.0 ? cfg_.limits.min_flexion_deg : cfg_.limits.max_flexion_deg;
  const Move next{deg_to_counts(target_deg), static_cast<uint32_t>(std::abs(qpps))};
  if (move_ && move_->target_counts == next.target_counts &&
      std::abs(static_cast<double>(next.speed_qpps) - move_->speed_qpps) <=
          cfg_.resend_speed_fraction * move_->speed_qpps)
    return util::ok_status();
  move_.reset();  // unknown if the command fails
  if (auto s = client_.drive_m1_position(accel, next.speed_qpps, accel, next.target_counts,
                                         roboclaw::kExecuteImmediately, until);
      !s.ok())
    return s.context("roboclaw: position command");
  move_ = next;
  return util::ok_status();
}

}  // namespace ceac::hw
