#include "pwm/pwm_elbow.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "elbow/elbow_limits_config.hpp"
#include "pwm/sysfs_io.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"

namespace ceac::hw {

PwmElbowConfig pwm_config_from(const util::ConfigReader& r, PwmElbowConfig c) {
  r.reject_unknown("", {"pwm_root", "pwm_chip", "pwm_channel", "period_ns", "max_velocity_deg_s",
                        "direction_driver", "gpio_chip", "gpio_line", "gpio_sysfs_root",
                        "extend_level", "limits", "initial_flexion_deg", "position_file",
                        "adc_counts_per_deg", "adc_offset", "export_timeout_ms"});
  const auto non_negative_int = [](const int& v) -> std::optional<std::string> {
    if (v < 0) return std::string("must be >= 0");
    return std::nullopt;
  };
  c.pwm_root = r.get<std::string>("pwm_root", c.pwm_root);
  c.pwm_chip = r.get<int>("pwm_chip", c.pwm_chip, non_negative_int);
  c.pwm_channel = r.get<int>("pwm_channel", c.pwm_channel, non_negative_int);
  c.period_ns = static_cast<int64_t>(
      r.get<double>("period_ns", static_cast<double>(c.period_ns), util::in_range(1000, 1e9)));
  c.max_velocity_deg_s = r.get("max_velocity_deg_s", c.max_velocity_deg_s, util::positive());
  c.direction_driver =
      r.get<std::string>("direction_driver", c.direction_driver, util::one_of({"gpiod", "sysfs"}));
  c.gpio_chip = r.get<std::string>("gpio_chip", c.gpio_chip);
  c.gpio_line = r.get<unsigned>("gpio_line", c.gpio_line);
  c.gpio_sysfs_root = r.get<std::string>("gpio_sysfs_root", c.gpio_sysfs_root);
  c.extend_level =
      r.get<int>("extend_level", c.extend_level, [](const int& v) -> std::optional<std::string> {
        if (v != 0 && v != 1) return std::string("must be 0 or 1");
        return std::nullopt;
      });
  hw::read_elbow_limits(r, c.limits);
  c.initial_flexion_deg = r.get("initial_flexion_deg", c.initial_flexion_deg);
  c.position_file = r.get<std::string>("position_file", c.position_file);
  c.adc_counts_per_deg = r.get<double>("adc_counts_per_deg", c.adc_counts_per_deg,
                                       [](const double& v) -> std::optional<std::string> {
                                         if (v == 0.0 || !std::isfinite(v))
                                           return std::string("must be non-zero");
                                         return std::nullopt;
                                       });
  c.adc_offset = r.get("adc_offset", c.adc_offset);
  c.export_timeout_ms = r.get<int>("export_timeout_ms", c.export_timeout_ms, non_negative_int);
  return c;
}

PwmElbow::PwmElbow(PwmElbowConfig config, std::unique_ptr<pwm::DirectionPin> pin)
    : cfg_(std::move(config)),
      pwm_(cfg_.pwm_root, cfg_.pwm_chip, cfg_.pwm_channel),
      pin_(std::move(pin)) {
  if (!pin_) {
    if (cfg_.direction_driver == "sysfs")
      pin_ = std::make_unique<pwm::SysfsDirectionPin>(cfg_.gpio_sysfs_root, cfg_.gpio_line,
                                                      cfg_.export_timeout_ms);
    else
      pin_ = std::make_unique<pwm::GpiodDirectionPin>(cfg_.gpio_chip, cfg_.gpio_line);
  }
}

PwmElbow::~PwmElbow() {
  deactivate();
  if (pin_) pin_->release();
}

util::Status PwmElbow::configure() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!(cfg_.max_velocity_deg_s > 0.0))
    return util::error_status("pwm: max_velocity_deg_s must be > 0");
  if (cfg_.period_ns <= 0) return util::error_status("pwm: period_ns must be > 0");
  if (auto s = pwm_.open(cfg_.period_ns, cfg_.export_timeout_ms); !s) return s.context("pwm");
  if (auto s = pin_->open(); !s) return s.context("pwm: direction pin");
  direction_ = 0;
  if (!cfg_.position_file.empty()) {
    if (auto text = pwm::read_attr(cfg_.position_file); !text)
      return text.status().context("pwm: cannot read the position sensor file");
  }
  estimate_deg_ = std::clamp(cfg_.initial_flexion_deg, cfg_.limits.min_flexion_deg,
                             cfg_.limits.max_flexion_deg);
  estimate_t_ns_ = util::monotonic_ns();
  applied_v_ = 0.0;
  configured_ = true;
  return util::ok_status();
}

util::Status PwmElbow::activate() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!configured_) return util::error_status("pwm: activate() before a successful configure()");
  integrate(util::monotonic_ns());
  if (auto s = pwm_.set_duty_ns(0); !s) return s.context("pwm");
  if (auto s = pwm_.enable(true); !s) return s.context("pwm");
  applied_v_ = 0.0;
  active_ = true;
  return util::ok_status();
}

void PwmElbow::deactivate() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  deactivate_locked();
}

bool PwmElbow::emergency_stop() {
  std::unique_lock<std::mutex> lock(io_mutex_, std::try_to_lock);
  if (lock.owns_lock()) {
    deactivate_locked();
    return true;
  }
  // The loop is inside a device call: disable the output through its own file, without the
  // lock (channel_dir() is fixed once configured). The next activate() enables it again.
  if (!configured_) return false;
  const std::string path = pwm_.channel_dir() + "/enable";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::write(fd, "0", 1) == 1;
  ::close(fd);
  return ok;
}

void PwmElbow::deactivate_locked() {
  const bool was = active_;
  active_ = false;
  if (!configured_) return;
  if (was) integrate(util::monotonic_ns());
  applied_v_ = 0.0;
  // Best effort, both: a failed duty write must not prevent disabling the output.
  (void)pwm_.set_duty_ns(0);
  (void)pwm_.enable(false);
}

void PwmElbow::integrate(int64_t now_ns) {
  const double dt = util::ns_to_s(now_ns - estimate_t_ns_);
  estimate_t_ns_ = now_ns;
  if (dt <= 0.0) return;
  // Extension velocity: flexion decreases. Hard stops end the motion at the ROM.
  estimate_deg_ = std::clamp(estimate_deg_ - applied_v_ * dt, cfg_.limits.min_flexion_deg,
                             cfg_.limits.max_flexion_deg);
}

util::Status PwmElbow::read(ElbowReading& out) {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!configured_) return util::error_status("pwm: read() before a successful configure()");
  const int64_t now = util::monotonic_ns();
  integrate(now);
  out.fault = false;
  out.fault_detail.clear();
  if (cfg_.position_file.empty()) {
    out.flexion_deg = estimate_deg_;
    const bool at_stop = (applied_v_ > 0.0 && estimate_deg_ <= cfg_.limits.min_flexion_deg) ||
                         (applied_v_ < 0.0 && estimate_deg_ >= cfg_.limits.max_flexion_deg);
    out.extension_velocity_deg_s = at_stop ? 0.0 : applied_v_;
    return util::ok_status();
  }
  const auto text = pwm::read_attr(cfg_.position_file);
  if (!text) return text.status().context("pwm: position sensor");
  double raw = 0.0;
  try {
    raw = std::stod(*text);  // also accepts "nan" and "inf": refused below
  } catch (const std::exception&) {
    return util::error_status("pwm: cannot read a number from " + cfg_.position_file + " ('" +
                              *text + "')");
  }
  if (!std::isfinite(raw))
    return util::error_status("pwm: the position sensor file " + cfg_.position_file + " reads '" +
                              *text + "'");
  const double flexion = (raw - cfg_.adc_offset) / cfg_.adc_counts_per_deg;
  out.flexion_deg = flexion;
  out.extension_velocity_deg_s =
      have_measurement_ && now > last_measured_t_ns_
          ? -(flexion - last_measured_deg_) / util::ns_to_s(now - last_measured_t_ns_)
          : 0.0;
  last_measured_deg_ = flexion;
  last_measured_t_ns_ = now;
  have_measurement_ = true;
  estimate_deg_ = flexion;  // the soft ROM below uses the measurement when there is one
  return util::ok_status();
}

util::Status PwmElbow::write(double extension_velocity_deg_s) {
  std::lock_guard<std::mutex> lock(io_mutex_);
  if (!active_) return util::error_status("pwm: write while not active");
  integrate(util::monotonic_ns());
  // The clamp is also the bridge's (100 % duty = max_velocity_deg_s); the soft ROM is on the
  // estimate (or the last measurement).
  ElbowLimits limits = cfg_.limits;
  limits.max_velocity_deg_s = std::min(cfg_.max_velocity_deg_s, limits.max_velocity_deg_s);
  const double v = limited_velocity(extension_velocity_deg_s, estimate_deg_, limits);
  const auto duty = static_cast<int64_t>(
      std::llround(std::abs(v) / cfg_.max_velocity_deg_s * static_cast<double>(pwm_.period_ns())));
  const int want = v > 0.0 ? +1 : (v < 0.0 ? -1 : direction_);
  if (want != 0 && want != direction_) {
    // Reverse with the bridge unpowered: duty 0 first, then the direction pin.
    if (auto s = pwm_.set_duty_ns(0); !s) return s.context("pwm");
    applied_v_ = 0.0;
    const bool level = (want > 0) == (cfg_.extend_level == 1);
    if (auto s = pin_->set(level); !s) {
      direction_ = 0;
      return s.context("pwm: direction pin");
    }
    direction_ = want;
  }
  if (auto s = pwm_.set_duty_ns(duty); !s) return s.context("pwm");
  applied_v_ = v;
  return util::ok_status();
}

}  // namespace ceac::hw
