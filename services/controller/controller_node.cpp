#include "controller_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "util/clock.hpp"

namespace ceac::controller {

namespace {
constexpr size_t kTrunkQueue = 64;  // bounded: a flood cannot grow memory
constexpr size_t kParamsQueue = 16;
// The smallest delay of the last 2-4 s is the on-time path (util::QueueDelay); a clock step
// that lengthens every delay is forgiven within 4 s (the elbow stopped meanwhile).
constexpr int64_t kQueueDelayWindowNs = 2'000'000'000;
// Parameter requests logged per second at most: a flood of them (20 000/s from anyone on the
// domain, without security) wrote 8 000 log lines a second.
constexpr int kParamLogsPerSecond = 10;
constexpr size_t kQuotedModeBytes = 32;

/// A request's text as the refusal quotes it: at most kQuotedModeBytes, bytes that are not
/// printable ASCII as '?'. The refusal is echoed in every ControllerState until the next request:
/// a 100 KB mode made the state, and so the recording, grow by 25 MB/s.
std::string quoted(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size() && i < kQuotedModeBytes; ++i)
    out += (text[i] >= 0x20 && text[i] < 0x7f) ? text[i] : '?';
  if (text.size() > kQuotedModeBytes) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}
}  // namespace

std::vector<std::pair<const char*, const std::atomic<uint64_t>*>> NodeCounters::named() const {
  return {{"iterations", &iterations},
          {"stops", &stops},
          {"reseeds", &reseeds},
          {"input_deadline_missed", &input_deadline_missed},
          {"input_stale", &input_stale},
          {"input_late", &input_late},
          {"input_refused", &input_refused},
          {"input_foreign_source", &input_foreign_source},
          {"input_source_switches", &input_source_switches},
          {"input_dropped", &input_dropped},
          {"elbow_read_failures", &elbow_read_failures},
          {"elbow_write_failures", &elbow_write_failures},
          {"parameters_accepted", &parameters_accepted},
          {"parameters_refused", &parameters_refused},
          {"watchdog_trips", &watchdog_trips}};
}

std::optional<std::string> check_request(const ParameterRequest& request,
                                         const LiveBounds& bounds) {
  if (!control::parse_mode(request.mode))
    return "mode '" + quoted(request.mode) + "' is unknown (ceac, ccc, locked)";
  if (auto e = control::validate(request.law)) return e;
  if (const auto b = outside_live_bounds(request.law, bounds))
    return std::string(b->parameter) + " " + std::to_string(b->value) + " is " + b->rule + " " +
           std::to_string(b->limit) + " (live bounds in the controller's config)";
  return std::nullopt;
}

ControllerNode::ControllerNode(const NodeConfig& config, hw::ElbowInterface& elbow,
                               Clock monotonic_ns, Clock wall_ns, WatchdogCallback on_watchdog)
    : cfg_(config),
      elbow_(elbow),
      mono_(std::move(monotonic_ns)),
      wall_(std::move(wall_ns)),
      on_watchdog_(std::move(on_watchdog)),
      loop_(control::TrunkController(
                cfg_.law, control::parse_mode(cfg_.mode).value_or(control::Mode::kLocked)),
            cfg_.limits),
      supervisor_(elbow_),
      trunk_in_(kTrunkQueue, &doorbell_),
      params_in_(kParamsQueue, &doorbell_),
      source_(cfg_.input_source_id, util::s_to_ns(cfg_.input_deadline_s + cfg_.input_release_s)),
      queue_delay_(kQueueDelayWindowNs),
      stats_(cfg_.loop_period_s) {
  trunk_batch_.reserve(kTrunkQueue);
  params_batch_.reserve(kParamsQueue);
}

ControllerNode::~ControllerNode() { stop(); }

void ControllerNode::push_trunk(TrunkInput input) {
  input.arrival_mono_ns = mono_();
  if (!trunk_in_.push(std::move(input)))
    counters_.input_dropped.fetch_add(1, std::memory_order_relaxed);
}

void ControllerNode::push_parameters(ParameterRequest request) {
  if (!params_in_.push(std::move(request)))
    counters_.input_dropped.fetch_add(1, std::memory_order_relaxed);
}

util::Status ControllerNode::start() {
  if (auto s = elbow_.activate(); !s) return s.context("elbow activate");
  last_iteration_mono_ = mono_();
  running_ = true;
  watchdog_ = std::thread([this] { watchdog_run(); });
  return {};
}

void ControllerNode::wait_for_input() {
  doorbell_.wait_for(std::chrono::duration<double>(cfg_.loop_period_s));
}

bool ControllerNode::log_parameter_request() {
  const int64_t now = mono_();
  if (now - param_log_window_ns_ >= 1'000'000'000) {
    if (param_logs_suppressed_ > 0)
      spdlog::warn(
          "{} parameter requests were not logged (at most {} a second); "
          "the counters have them all",
          param_logs_suppressed_, kParamLogsPerSecond);
    param_log_window_ns_ = now;
    param_logs_in_window_ = 0;
    param_logs_suppressed_ = 0;
  }
  if (param_logs_in_window_ < kParamLogsPerSecond) {
    ++param_logs_in_window_;
    return true;
  }
  ++param_logs_suppressed_;
  return false;
}

void ControllerNode::apply_parameters(Iteration& it) {
  params_batch_.clear();
  params_in_.drain(params_batch_);
  for (const auto& p : params_batch_) {
    last_request_id_ = p.request_id;
    const auto error = check_request(p, cfg_.live);
    if (!error) {
      // check_request() has validated both: neither can fail now.
      (void)loop_.controller().set_parameters(p.law);
      loop_.controller().set_mode(*control::parse_mode(p.mode));
    }
    last_accepted_ = !error;
    last_param_message_ = error.value_or("");
    (error ? counters_.parameters_refused : counters_.parameters_accepted)
        .fetch_add(1, std::memory_order_relaxed);
    if (!log_parameter_request()) continue;
    if (error) {
      spdlog::warn("parameter request {} refused: {}", p.request_id, *error);
    } else {
      spdlog::info("parameter request {} applied: mode {} zeta {} f_c {} lambda {}", p.request_id,
                   p.mode, p.law.deadzone_deg, p.law.cutoff_hz, p.law.gain_per_s);
    }
  }
  it.parameters_request_id = last_request_id_;
  it.parameters_accepted = last_accepted_;
  it.parameters_message = last_param_message_;
}

void ControllerNode::count_missed_deadlines(int64_t now) {
  const int64_t deadline_ns = util::s_to_ns(cfg_.input_deadline_s);
  if (last_accepted_arrival_ns_ == 0 || deadline_ns <= 0) return;
  const auto missed =
      static_cast<uint64_t>(std::max<int64_t>(0, now - last_accepted_arrival_ns_) / deadline_ns);
  if (missed <= deadlines_missed_in_gap_) return;
  counters_.input_deadline_missed.fetch_add(missed - deadlines_missed_in_gap_,
                                            std::memory_order_relaxed);
  deadlines_missed_in_gap_ = missed;
}

Iteration ControllerNode::iterate() {
  Iteration it;
  trunk_batch_.clear();
  trunk_in_.drain(trunk_batch_);
  const int64_t now = mono_();
  last_iteration_mono_ = now;
  if (watchdog_tripped_.exchange(false)) {
    // The loop runs again after a stall: resume as after an input dropout (re-seed, no jump).
    loop_.force_reseed();
    previous_status_known_ = false;  // forces a fresh status report
    spdlog::warn("loop running again after a watchdog stop; control re-seeded");
  }
  if (held_last_ && hold_reason_.empty()) {
    // Released: resume as after a dropout. The law ran on through the hold (phi_ref tracked),
    // but its output was not applied: re-seeded, it starts from omega = 0, never a jump.
    held_last_ = false;
    loop_.force_reseed();
  }
  stats_.tick(now);
  it.sequence = ++sequence_;
  counters_.iterations.store(sequence_, std::memory_order_relaxed);

  // Live parameters: checked against the live bounds, applied between iterations.
  apply_parameters(it);

  // One source drives the elbow (the configured or the first heard, and its writer); the
  // others are dropped and counted, never mixed into the law.
  const int64_t input_deadline_ns = util::s_to_ns(cfg_.input_deadline_s);
  size_t kept = 0;
  for (auto& s : trunk_batch_) {
    const auto verdict = source_.check(s.source_id, s.writer, s.arrival_mono_ns);
    switch (verdict) {
      case util::SourceLock::Verdict::kLockedNow:
        spdlog::info("following trunk source '{}' (writer {})", s.source_id, s.writer);
        break;
      case util::SourceLock::Verdict::kSwitched:
        counters_.input_source_switches.fetch_add(1, std::memory_order_relaxed);
        loop_.force_reseed();  // another source, another time base: resume without a jump
        spdlog::warn("trunk source silent for {} s: now following '{}' (writer {})",
                     cfg_.input_deadline_s + cfg_.input_release_s, s.source_id, s.writer);
        break;
      case util::SourceLock::Verdict::kNewForeign:
        spdlog::warn("trunk samples from source '{}' ignored (writer {}): following '{}'",
                     s.source_id, s.writer, source_.source());
        break;
      default:
        break;
    }
    if (!util::SourceLock::accepted(verdict)) {
      counters_.input_foreign_source.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (verdict != util::SourceLock::Verdict::kFollowed) queue_delay_.reset();
    // A sample that waited longer than the input deadline on its way (this process stalled and
    // reads its socket's backlog, a queue in the network) is as stale as a missing one: it
    // arrives "now" but shows the trunk of the past. It neither drives the law nor counts as
    // input, so the loop stops on a stale input and re-seeds on the first sample on time.
    if (queue_delay_.extra_ns(s.arrival_mono_ns, s.sample_time_ns) > input_deadline_ns) {
      if (counters_.input_late.fetch_add(1, std::memory_order_relaxed) == 0 ||
          now - last_late_log_ns_ > 1'000'000'000) {
        last_late_log_ns_ = now;
        spdlog::warn(
            "trunk samples older than the input deadline ({} s) on arrival ignored "
            "(late so far: {})",
            cfg_.input_deadline_s, counters_.input_late.load(std::memory_order_relaxed));
      }
      continue;
    }
    last_accepted_arrival_ns_ = s.arrival_mono_ns;
    deadlines_missed_in_gap_ = 0;
    trunk_batch_[kept++] = std::move(s);
  }
  trunk_batch_.resize(kept);
  count_missed_deadlines(now);

  control::LoopInput in;
  // Stale: nothing from the followed source within the deadline. Only its own arrivals count.
  in.input_stale = trunk_batch_.empty() &&
                   (last_accepted_arrival_ns_ == 0 ||
                    now - last_accepted_arrival_ns_ > util::s_to_ns(cfg_.input_deadline_s));

  // read
  std::unique_lock<std::timed_mutex> hw_lock(elbow_mutex_);
  if (const auto service = supervisor_.service(now); service.reactivated) {
    activation_error_logged_ = false;
    loop_.force_reseed();
    spdlog::warn("elbow re-activated; control re-seeded");
  } else if (!service.error && !activation_error_logged_) {
    activation_error_logged_ = true;
    spdlog::error("elbow re-activation failed (retrying every 0.5 s): {}", service.error.message());
  }
  const util::Status read_status = elbow_.read(it.reading);
  it.elbow_ok = read_status.ok();
  if (!it.elbow_ok) {
    const uint64_t failures =
        counters_.elbow_read_failures.fetch_add(1, std::memory_order_relaxed) + 1;
    // Counted each, said at most once a second, with the backend's reason.
    if (now - last_read_failure_log_ns_ > 1'000'000'000) {
      last_read_failure_log_ns_ = now;
      spdlog::error("elbow read failed: {} (failures so far: {})", read_status.message(), failures);
    }
  }
  in.elbow_ok = it.elbow_ok;
  in.elbow_flexion_deg = it.reading.flexion_deg;

  // update: every pending sample through the law, in order (a skipped one would change
  // phi_ref); the last decision is applied.
  control::LoopDecision& d = it.decision;
  if (trunk_batch_.empty()) {
    d = loop_.step(in);
    if (in.input_stale) counters_.input_stale.fetch_add(1, std::memory_order_relaxed);
  } else {
    for (const auto& s : trunk_batch_) {
      in.sample = s.sample;
      d = loop_.step(in);
      if (d.reseeded) counters_.reseeds.fetch_add(1, std::memory_order_relaxed);
      if (d.status == control::LoopStatus::kInvalidInput) {
        // Counted each, said at most once a second (a flood must not flood the log).
        const uint64_t refused =
            counters_.input_refused.fetch_add(1, std::memory_order_relaxed) + 1;
        if (now - last_refusal_log_ns_ > 1'000'000'000) {
          last_refusal_log_ns_ = now;
          spdlog::warn("{} (refused so far: {})", d.detail, refused);
        }
      }
      it.input_sample_time_ns = s.sample_time_ns;
      it.input_sequence = s.sample.sequence;
    }
  }

  // write. A disabled elbow (after a failure) gets nothing until it is re-activated; a failed
  // write disables it, so that no backend is left applying its previous command.
  if (supervisor_.disabled()) {
    d.command_deg_s = 0.0;
    d.status = control::LoopStatus::kElbowFault;
    d.detail = "elbow disabled after a failure; re-activating";
  } else if (!hold_reason_.empty()) {
    d.command_deg_s = 0.0;
    d.status = control::LoopStatus::kLocked;
    d.detail = hold_reason_;
    held_last_ = true;
  }
  if (auto written = supervisor_.write(d.command_deg_s, now); !written) {
    counters_.elbow_write_failures.fetch_add(1, std::memory_order_relaxed);
    loop_.force_reseed();
    d.command_deg_s = 0.0;
    d.status = control::LoopStatus::kElbowFault;
    d.detail = "elbow write failed: motor disabled";
    spdlog::error("elbow write failed ({}): motor disabled, re-activating in 0.5 s",
                  written.message());
  }
  hw_lock.unlock();
  it.applied_wall_ns = wall_();
  it.command_deg_s = d.command_deg_s;
  it.enabled = d.status == control::LoopStatus::kRunning;

  const bool was_running =
      previous_status_known_ && previous_status_ == control::LoopStatus::kRunning;
  if (!it.enabled && was_running) {
    counters_.stops.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("elbow stopped: {}", d.detail);
  } else if (it.enabled && !was_running) {
    spdlog::info("control running");
  }
  it.status_changed = !previous_status_known_ || d.status != previous_status_;
  previous_status_ = d.status;
  previous_status_known_ = true;

  auto& c = loop_.controller();
  it.mode = c.mode();
  it.law = c.parameters();
  it.phi_ref0_deg = c.phi_ref0_deg();
  return it;
}

void ControllerNode::watchdog_run() {
  const int64_t limit_ns = util::s_to_ns(cfg_.watchdog_s);
  const auto tick = std::chrono::duration<double>(cfg_.watchdog_s / 4);
  while (running_) {
    std::this_thread::sleep_for(tick);
    if (!running_) break;
    if (mono_() - last_iteration_mono_.load() <= limit_ns) continue;
    const bool first = !watchdog_tripped_.exchange(true);
    if (first) {
      counters_.watchdog_trips.fetch_add(1, std::memory_order_relaxed);
      // The loop is stuck. If it is not inside a hardware call, stop the motor the usual way;
      // if it is (a driver call that hangs), the backend's emergency_stop() acts without
      // waiting for it, or says it cannot, and the drive's own timeout is the last resort.
      if (elbow_mutex_.try_lock_for(std::chrono::milliseconds(2))) {
        (void)elbow_.write(0.0);  // the stop's outcome is the supervisor's next check
        elbow_mutex_.unlock();
      } else {
        const bool stopped = elbow_.emergency_stop();
        supervisor_.mark_deactivated();
        if (!stopped)
          spdlog::critical(
              "watchdog: the elbow is inside a driver call; its hardware-side timeout must "
              "stop it");
      }
      spdlog::critical("watchdog: loop stalled > {} s, motor stopped", cfg_.watchdog_s);
    }
    // Said again every tick while the loop stays stalled: the command topic is best effort,
    // and a monitor or logger that lost one sample must still see the elbow stopped.
    if (on_watchdog_) on_watchdog_(first);
  }
}

void ControllerNode::stop() {
  if (stopped_) return;
  stopped_ = true;
  running_ = false;
  if (watchdog_.joinable()) watchdog_.join();
  std::lock_guard<std::timed_mutex> lock(elbow_mutex_);
  (void)elbow_.write(0.0);  // deactivate() stops the motor whether this worked or not
  elbow_.deactivate();
}

}  // namespace ceac::controller
