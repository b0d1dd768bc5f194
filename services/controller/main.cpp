// ceac-controller: the CEAC / CCC controller that runs on the prosthesis computer.
// Strictly read -> update -> write per iteration: the elbow is read, the trunk input is checked
// (fresh, valid), the law runs (common/control), limits apply, the command is written.
// A missing, late or invalid input stops the elbow at once; a watchdog stops it if the loop stalls.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <functional>
#include <iostream>
#include <mutex>
#include <thread>

#include "control/control_loop.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "elbow/elbow_limits_config.hpp"
#include "elbow/elbow_supervisor.hpp"
#include "elbow/sim_elbow.hpp"
#include "pwm/pwm_elbow.hpp"
#include "roboclaw/roboclaw_elbow.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"
#include "util/source_lock.hpp"

namespace ceac {
namespace {

struct ControllerConfig {
  std::string mode = "ceac";         ///< ceac | ccc | locked
  control::Parameters law;           ///< zeta, f_c, lambda (paper defaults)
  control::LoopConfig limits;        ///< actuator max, soft ROM limits, max dt
  double input_deadline_s = 0.05;    ///< trunk input older than this stops the elbow (s)
  std::string input_source_id;       ///< follow only this trunk source; empty = the first seen
  double loop_period_s = 0.005;      ///< loop runs at least this often, and on every sample (s)
  double watchdog_s = 0.1;           ///< loop stalled longer than this: motor stopped (s)
  std::string backend = "sim";       ///< elbow backend: sim (roboclaw, pwm: see docs/hardware.md)
  hw::EtwoModelParams sim;           ///< simulated E-TWO
  hw::RoboclawElbowConfig roboclaw;  ///< elbow.roboclaw (docs/hardware.md)
  hw::PwmElbowConfig pwm;            ///< elbow.pwm (docs/hardware.md)
};

ControllerConfig load(const std::string& path) {
  ControllerConfig c;
  if (path.empty()) return c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"mode", "law", "limits", "input", "loop", "elbow"});
  c.mode = r.get<std::string>("mode", c.mode, util::one_of({"ceac", "ccc", "locked"}));
  c.law.deadzone_deg = r.get<double>("law.deadzone_deg", c.law.deadzone_deg);
  c.law.cutoff_hz = r.get<double>("law.cutoff_hz", c.law.cutoff_hz);
  c.law.gain_per_s = r.get<double>("law.gain_per_s", c.law.gain_per_s);
  if (auto e = control::validate(c.law)) throw util::ConfigError(path + ": law: " + *e);
  hw::read_elbow_limits(r, c.limits);
  c.limits.max_dt_s = r.get<double>("input.max_dt_s", c.limits.max_dt_s, util::positive());
  c.input_deadline_s =
      r.get<double>("input.deadline_s", c.input_deadline_s, util::in_range(0.001, 5));
  c.input_source_id = r.get<std::string>("input.source_id", c.input_source_id);
  c.limits.max_abs_phi_deg =
      r.get<double>("input.max_abs_phi_deg", c.limits.max_abs_phi_deg, util::in_range(10, 180));
  c.loop_period_s = r.get<double>("loop.period_s", c.loop_period_s, util::in_range(0.0002, 0.1));
  c.watchdog_s = r.get<double>("loop.watchdog_s", c.watchdog_s, util::in_range(0.005, 5));
  c.backend =
      r.get<std::string>("elbow.backend", c.backend, util::one_of({"sim", "roboclaw", "pwm"}));
  c.sim.initial_flexion_deg =
      r.get<double>("elbow.sim.initial_flexion_deg", c.sim.initial_flexion_deg);
  c.sim.position_noise_deg =
      r.get<double>("elbow.sim.position_noise_deg", c.sim.position_noise_deg, util::non_negative());
  c.sim.motor_time_constant_s = r.get<double>("elbow.sim.motor_time_constant_s",
                                              c.sim.motor_time_constant_s, util::positive());
  if (r.has("elbow.roboclaw")) c.roboclaw = hw::roboclaw_config_from(r.child("elbow.roboclaw"));
  if (r.has("elbow.pwm")) c.pwm = hw::pwm_config_from(r.child("elbow.pwm"));
  return c;
}

hw::ElbowLimits elbow_limits(const control::LoopConfig& c) {
  return {c.max_velocity_deg_s, c.min_flexion_deg, c.max_flexion_deg};
}

/// The limits in force: the tighter of the top-level `limits:` and the backend's own
/// `elbow.<backend>.limits:` (a ROM narrowed for one participant on either is kept). The
/// controller and the drive then enforce the same ones.
void apply_tighter_limits(ControllerConfig& c) {
  hw::ElbowLimits* backend = c.backend == "roboclaw" ? &c.roboclaw.limits
                             : c.backend == "pwm"    ? &c.pwm.limits
                                                     : nullptr;
  hw::ElbowLimits limits = elbow_limits(c.limits);
  if (backend) limits = hw::tighter(limits, *backend, "limits and elbow." + c.backend + ".limits");
  c.limits.max_velocity_deg_s = limits.max_velocity_deg_s;
  c.limits.min_flexion_deg = limits.min_flexion_deg;
  c.limits.max_flexion_deg = limits.max_flexion_deg;
  c.roboclaw.limits = limits;
  c.pwm.limits = limits;
}

std::unique_ptr<hw::ElbowInterface> make_elbow(const ControllerConfig& c) {
  if (c.backend == "roboclaw") return std::make_unique<hw::RoboclawElbow>(c.roboclaw);
  if (c.backend == "pwm") return std::make_unique<hw::PwmElbow>(c.pwm);
  return std::make_unique<hw::SimElbow>(c.sim, hw::SimElbow::Clock{}, elbow_limits(c.limits));
}

msg::ControllerStatus to_msg(control::LoopStatus s) {
  switch (s) {
    case control::LoopStatus::kRunning:
      return msg::CONTROLLER_RUNNING;
    case control::LoopStatus::kNoInput:
      return msg::CONTROLLER_STOPPED_NO_INPUT;
    case control::LoopStatus::kInvalidInput:
      return msg::CONTROLLER_STOPPED_INVALID;
    case control::LoopStatus::kLocked:
      return msg::CONTROLLER_LOCKED;
    case control::LoopStatus::kElbowFault:
      return msg::CONTROLLER_FAULT;
  }
  return msg::CONTROLLER_FAULT;
}

/// The newest trunk sample, handed from the DDS thread to the loop.
struct InputSlot {
  static constexpr size_t kMaxPending = 64;  // bounded: a flood cannot grow memory
  std::mutex mutex;
  std::condition_variable arrived;
  // Every sample is handed to the law in order (a skipped one would change phi_ref).
  std::deque<std::pair<control::TrunkSample, int64_t>> pending;  // sample, its arrival stamp (ns)
  int64_t last_arrival_mono = 0;  // when the newest sample reached us
  uint64_t deadline_missed = 0;
  std::deque<msg::ControllerParameters> parameter_requests;
  // One trunk source drives the elbow: samples of any other (a second tracker, a replay on the
  // live domain) are dropped and counted, never mixed into the law.
  util::SourceLock source;
};

std::atomic<bool> g_stall_request{false};  // SIGUSR1: test hook that stalls the loop once

int run(int argc, char** argv) {
  CLI::App app{"ceac-controller: the CEAC / CCC elbow controller"};
  std::string config_path, mode;
  bool sim = false;
  double deadline = -1;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (deploy/controller.yaml)");
  app.add_flag("--sim", sim, "Simulated E-TWO elbow (same as elbow.backend: sim)");
  app.add_option("--mode", mode, "ceac | ccc | locked")
      ->check(CLI::IsMember({"ceac", "ccc", "locked"}));
  app.add_option("--deadline", deadline, "Trunk input deadline (s), as input.deadline_s")
      ->check(CLI::Range(0.001, 5.0));
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  util::LogOptions log_options{service.level_or("info"), service.log_file};
  log_options.non_blocking = true;  // a stalled log pipe or disk must never stall the loop
  auto log = util::setup_logging("ceac-controller", log_options);
  ControllerConfig cfg = load(config_path);
  if (sim) cfg.backend = "sim";
  apply_tighter_limits(cfg);
  if (!mode.empty()) cfg.mode = mode;
  if (deadline > 0) cfg.input_deadline_s = deadline;
  const dds::ParticipantOptions dds_options = service.participant("ceac-controller");

  control::ControlLoop loop(control::TrunkController(cfg.law, *control::parse_mode(cfg.mode)),
                            cfg.limits);
  std::unique_ptr<hw::ElbowInterface> elbow = make_elbow(cfg);
  if (auto e = elbow->configure()) throw std::runtime_error("elbow configure: " + *e);

  dds::Participant participant(dds_options);
  InputSlot slot;
  dds::EndpointOptions input_qos;
  // DDS needs requested >= offered deadline to match; the local staleness check below applies
  // the configured (possibly tighter) deadline.
  input_qos.deadline_s = std::max(cfg.input_deadline_s, dds::TrunkAngleTopic::qos.deadline_s);
  dds::Reader<dds::TrunkAngleTopic>::Callbacks on_trunk;
  slot.source = util::SourceLock(cfg.input_source_id);
  on_trunk.on_sample = [&](const msg::TrunkAngle& s, const dds::fdds::SampleInfo&) {
    std::lock_guard<std::mutex> lock(slot.mutex);
    const auto verdict = slot.source.check(s.source_id());
    if (verdict == util::SourceLock::Verdict::kLockedNow)
      log->info("following trunk source '{}'", slot.source.source());
    if (verdict == util::SourceLock::Verdict::kNewForeign)
      log->warn("trunk samples from source '{}' ignored: following '{}'", s.source_id(),
                slot.source.source());
    if (!util::SourceLock::accepted(verdict)) return;
    if (slot.pending.size() >= InputSlot::kMaxPending) slot.pending.pop_front();
    slot.pending.emplace_back(
        control::TrunkSample{s.sequence_number(), s.phi_deg(), s.device_time_s(), s.valid(),
                             s.calibration_id()},
        s.sample_time_ns());
    slot.last_arrival_mono = util::monotonic_ns();
    slot.arrived.notify_one();
  };
  on_trunk.on_deadline_missed = [&](uint32_t total) {
    std::lock_guard<std::mutex> lock(slot.mutex);
    slot.deadline_missed = total;
    slot.arrived.notify_one();  // let the loop stop the motor now
  };
  dds::Reader<dds::TrunkAngleTopic> trunk_in(participant, on_trunk, input_qos);
  dds::Reader<dds::ControllerParametersTopic> params_in(
      participant, [&](const msg::ControllerParameters& p, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(slot.mutex);
        slot.parameter_requests.push_back(p);
      });
  dds::Writer<dds::ElbowCommandTopic> command_out(participant);
  dds::Writer<dds::ElbowStateTopic> elbow_out(participant);
  dds::Writer<dds::ControllerStateTopic> state_out(participant);
  dds::HealthReporter health(participant, "ceac-controller");

  // The elbow is shared with the watchdog thread; hardware calls are serialised.
  std::timed_mutex elbow_mutex;
  std::atomic<int64_t> last_iteration_mono{util::monotonic_ns()};
  std::atomic<bool> watchdog_tripped{false};
  std::atomic<bool> running{true};
  if (auto e = elbow->activate()) throw std::runtime_error("elbow activate: " + *e);
  hw::ElbowSupervisor supervisor(*elbow);

  std::thread watchdog([&] {
    const auto limit_ns = util::s_to_ns(cfg.watchdog_s);
    while (running) {
      std::this_thread::sleep_for(std::chrono::duration<double>(cfg.watchdog_s / 4));
      if (util::monotonic_ns() - last_iteration_mono.load() <= limit_ns) continue;
      if (!watchdog_tripped.exchange(true)) {
        // The loop is stuck: stop the motor from here. If the loop holds the hardware (stuck in
        // a driver call), deactivate() is the backend's last resort, safe from any thread.
        if (elbow_mutex.try_lock_for(std::chrono::milliseconds(20))) {
          elbow->write(0.0);
          elbow_mutex.unlock();
        } else {
          elbow->deactivate();
          supervisor.mark_deactivated();
        }
        health.add_counter("watchdog_trips");
        health.set_status(msg::SERVICE_FAULT, "watchdog: control loop stalled, motor stopped");
        // Cleared by the loop itself when it runs again (it re-seeds: no jump on resume).
        spdlog::get("ceac-controller")
            ->critical("watchdog: loop stalled > {} s, motor stopped", cfg.watchdog_s);
      }
      // Said again every tick while the loop stays stalled: the command topic is best effort,
      // and a monitor or logger that lost one sample must still see the elbow stopped.
      msg::ElbowCommand stop;
      stop.time_ns(util::wall_ns());
      stop.extension_velocity_deg_s(0.0);
      stop.enabled(false);
      command_out.write(stop);
    }
  });

  // Whatever ends the loop (a stop signal, an exception), the motor is stopped and disabled.
  bool motor_stopped = false;
  auto stop_motor = [&] {
    if (motor_stopped) return;
    motor_stopped = true;
    running = false;
    if (watchdog.joinable()) watchdog.join();
    std::lock_guard<std::timed_mutex> lock(elbow_mutex);
    elbow->write(0.0);
    elbow->deactivate();
  };
  struct StopOnExit {
    std::function<void()> stop;
    ~StopOnExit() { stop(); }
  } stop_on_exit{stop_motor};

  util::install_stop_handlers();
  std::signal(SIGUSR1, [](int) { g_stall_request = true; });
  log->info(
      "mode {} (zeta {} deg, f_c {} Hz, lambda {} 1/s), backend {}, input deadline {} s, domain {}",
      cfg.mode, cfg.law.deadzone_deg, cfg.law.cutoff_hz, cfg.law.gain_per_s, elbow->backend(),
      cfg.input_deadline_s, dds_options.domain_id);
  health.set_status(msg::SERVICE_DEGRADED, "waiting for trunk input");

  util::LoopStats loop_stats(cfg.loop_period_s);
  uint64_t iteration = 0, stops = 0, writes_failed = 0, reads_failed = 0, params_accepted = 0,
           params_refused = 0, reseeds = 0;
  uint64_t last_request_id = 0;
  bool last_accepted = true;
  std::string last_param_message;
  control::LoopStatus previous_status = control::LoopStatus::kNoInput;
  uint64_t handled_deadline_missed = 0;
  const auto period = std::chrono::duration<double>(cfg.loop_period_s);
  const int64_t deadline_ns = util::s_to_ns(cfg.input_deadline_s);
  int64_t last_health_ns = 0;
  bool activation_error_logged = false;
  uint64_t refused_samples = 0;
  int64_t last_refusal_log_ns = 0;

  while (!util::stop_requested()) {
    control::LoopInput in;
    std::deque<std::pair<control::TrunkSample, int64_t>> samples;
    std::deque<msg::ControllerParameters> requests;
    {
      std::unique_lock<std::mutex> lock(slot.mutex);
      slot.arrived.wait_for(lock, period, [&] {
        return !slot.pending.empty() || slot.deadline_missed != handled_deadline_missed ||
               util::stop_requested();
      });
      samples.swap(slot.pending);
      const int64_t now = util::monotonic_ns();
      const bool deadline_event = slot.deadline_missed != handled_deadline_missed;
      handled_deadline_missed = slot.deadline_missed;
      in.input_stale =
          samples.empty() && (slot.last_arrival_mono == 0 ||
                              now - slot.last_arrival_mono > deadline_ns || deadline_event);
      requests.swap(slot.parameter_requests);
    }
    if (g_stall_request.exchange(false))
      std::this_thread::sleep_for(std::chrono::duration<double>(cfg.watchdog_s * 5));
    const int64_t now_mono = util::monotonic_ns();
    last_iteration_mono = now_mono;
    if (watchdog_tripped.exchange(false)) {
      // The loop runs again after a stall: resume as after an input dropout (re-seed, no jump).
      loop.force_reseed();
      previous_status = control::LoopStatus::kElbowFault;  // forces a fresh status report below
      log->warn("loop running again after a watchdog stop; control re-seeded");
    }
    loop_stats.tick(now_mono);
    ++iteration;

    // Live parameters: validated, applied between iterations, refusals reported.
    for (const auto& p : requests) {
      last_request_id = p.request_id();
      const auto mode_value = control::parse_mode(p.mode());
      const control::Parameters law{p.deadzone_deg(), p.cutoff_hz(), p.gain_per_s()};
      std::optional<std::string> error;
      if (!mode_value) error = "mode '" + p.mode() + "' is unknown (ceac, ccc, locked)";
      if (!error) error = loop.controller().set_parameters(law);
      if (!error) loop.controller().set_mode(*mode_value);
      last_accepted = !error;
      last_param_message = error.value_or("");
      if (error) {
        ++params_refused;
        log->warn("parameter request {} refused: {}", p.request_id(), *error);
      } else {
        ++params_accepted;
        log->info("parameter request {} applied: mode {} zeta {} f_c {} lambda {}", p.request_id(),
                  p.mode(), law.deadzone_deg, law.cutoff_hz, law.gain_per_s);
      }
    }

    // read
    hw::ElbowReading reading;
    std::unique_lock<std::timed_mutex> hw_lock(elbow_mutex);
    if (const auto service = supervisor.service(now_mono); service.reactivated) {
      activation_error_logged = false;
      loop.force_reseed();
      log->warn("elbow re-activated; control re-seeded");
    } else if (service.error && !activation_error_logged) {
      activation_error_logged = true;
      log->error("elbow re-activation failed (retrying every 0.5 s): {}", *service.error);
    }
    in.elbow_ok = elbow->read(reading);
    if (!in.elbow_ok) ++reads_failed;
    in.elbow_flexion_deg = reading.flexion_deg;
    // update: every pending sample through the law, in order; the last decision is applied.
    control::LoopDecision d;
    int64_t input_sample_time_ns = 0;
    uint64_t input_sequence = 0;
    if (samples.empty()) {
      d = loop.step(in);
    } else {
      for (const auto& [sample, arrival_ns] : samples) {
        in.sample = sample;
        d = loop.step(in);
        if (d.reseeded) ++reseeds;
        if (d.status == control::LoopStatus::kInvalidInput) {
          // Counted each, said at most once a second (a flood must not flood the log).
          ++refused_samples;
          if (now_mono - last_refusal_log_ns > 1'000'000'000) {
            last_refusal_log_ns = now_mono;
            log->warn("{} (refused so far: {})", d.detail, refused_samples);
          }
        }
        input_sample_time_ns = arrival_ns;
        input_sequence = sample.sequence;
      }
    }
    // write. A disabled elbow (after a failure) gets nothing until it is re-activated; a failed
    // write disables it, so that no backend is left applying its previous command.
    if (supervisor.disabled()) {
      d.command_deg_s = 0.0;
      d.status = control::LoopStatus::kElbowFault;
      d.detail = "elbow disabled after a failure; re-activating";
    }
    const double command = d.command_deg_s;
    if (!supervisor.write(command, now_mono)) {
      ++writes_failed;
      loop.force_reseed();
      d.status = control::LoopStatus::kElbowFault;
      d.detail = "elbow write failed: motor disabled";
      log->error("elbow write failed: motor disabled, re-activating in 0.5 s");
    }
    hw_lock.unlock();
    const int64_t applied_ns = util::wall_ns();
    if (d.status != control::LoopStatus::kRunning &&
        previous_status == control::LoopStatus::kRunning) {
      ++stops;
      log->warn("elbow stopped: {}", d.detail);
    } else if (d.status == control::LoopStatus::kRunning &&
               previous_status != control::LoopStatus::kRunning) {
      log->info("control running");
    }

    msg::ElbowCommand cmd;
    cmd.sequence_number(iteration);
    cmd.time_ns(applied_ns);
    cmd.input_sample_time_ns(input_sample_time_ns);
    cmd.input_sequence_number(input_sequence);
    cmd.extension_velocity_deg_s(command);
    cmd.enabled(d.status == control::LoopStatus::kRunning);
    command_out.write(cmd);

    msg::ElbowState es;
    es.sequence_number(iteration);
    es.time_ns(applied_ns);
    es.flexion_deg(reading.flexion_deg);
    es.extension_velocity_deg_s(reading.extension_velocity_deg_s);
    es.at_soft_limit(d.at_soft_limit);
    es.fault(!in.elbow_ok);
    es.backend(elbow->backend());
    elbow_out.write(es);

    auto& c = loop.controller();
    msg::ControllerState st;
    st.sequence_number(iteration);
    st.time_ns(applied_ns);
    st.input_sample_time_ns(input_sample_time_ns);
    st.input_sequence_number(input_sequence);
    st.mode(control::to_string(c.mode()));
    st.status(to_msg(d.status));
    st.status_detail(d.detail);
    st.phi_deg(d.law.phi_deg);
    st.phi_ref_deg(d.law.phi_ref_deg);
    st.phi_ref0_deg(c.phi_ref0_deg());
    st.error_deg(d.law.error_deg);
    st.omega_law_deg_s(d.law.omega_deg_s);
    st.omega_command_deg_s(command);
    st.reference_frozen(d.law.reference_frozen);
    st.deadzone_deg(c.parameters().deadzone_deg);
    st.cutoff_hz(c.parameters().cutoff_hz);
    st.gain_per_s(c.parameters().gain_per_s);
    st.parameters_request_id(last_request_id);
    st.parameters_accepted(last_accepted);
    st.parameters_message(last_param_message);
    state_out.write(st);

    if (d.status != previous_status) {
      health.set_status(
          d.status == control::LoopStatus::kRunning ? msg::SERVICE_OK : msg::SERVICE_DEGRADED,
          d.status == control::LoopStatus::kRunning ? "control running" : d.detail);
    }
    previous_status = d.status;
    if (now_mono - last_health_ns > 200'000'000) {
      last_health_ns = now_mono;
      health.set_counter("iterations", iteration);
      health.set_counter("stops", stops);
      health.set_counter("reseeds", reseeds);
      health.set_counter("input_deadline_missed", handled_deadline_missed);
      health.set_counter("elbow_read_failures", reads_failed);
      health.set_counter("elbow_write_failures", writes_failed);
      health.set_counter("input_refused", refused_samples);
      {
        std::lock_guard<std::mutex> lock(slot.mutex);
        health.set_counter("input_foreign_source", slot.source.foreign());
      }
      health.set_counter("parameters_accepted", params_accepted);
      health.set_counter("parameters_refused", params_refused);
      health.set_loop(loop_stats.snapshot());
    }
  }

  // SIGINT / SIGTERM: the motor is stopped before the process exits.
  stop_motor();
  msg::ElbowCommand stop;
  stop.sequence_number(iteration + 1);
  stop.time_ns(util::wall_ns());
  stop.extension_velocity_deg_s(0.0);
  stop.enabled(false);
  command_out.write(stop);
  log->info("stopped: motor disabled after {} iterations", iteration);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the last samples go out
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-controller", ceac::run, argc, argv);
}
