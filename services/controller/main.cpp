// ceac-controller: the CEAC / CCC controller that runs on the prosthesis computer.
// The wiring only: DDS topics in and out, the config, and the node (controller_node.hpp), which
// does read -> update -> write per iteration and owns every safety rule. The control thread
// never touches DDS: its outputs go to a publisher thread through a bounded queue, and its
// counters reach the heartbeat as atomics.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <thread>
#include <vector>

#include "contracts/contracts.hpp"
#include "controller_config.hpp"
#include "controller_node.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/participant_prefix.hpp"
#include "dds/service_options.hpp"
#include "peer_watch.hpp"
#include "realtime.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/inbound_queue.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"
#include "util/systemd_notify.hpp"

namespace ceac {
namespace {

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

/// The writer's identity: its DDS publication GUID, in hex.
std::string writer_id(const dds::fdds::SampleInfo& info) {
  char hex[33];
  for (size_t i = 0; i < 16; ++i)
    std::snprintf(hex + 2 * i, 3, "%02x", info.publication_handle.value[i]);
  return std::string(hex, 32);
}

msg::ElbowCommand stop_command(uint64_t sequence) {
  msg::ElbowCommand stop;
  stop.sequence_number(sequence);
  stop.time_ns(util::wall_ns());
  stop.extension_velocity_deg_s(0.0);
  stop.enabled(false);
  return stop;
}

/// The node's outputs on the three topics, written by the publisher thread.
struct Outputs {
  explicit Outputs(dds::Participant& p) : command(p), elbow(p), state(p) {}
  dds::Writer<dds::ElbowCommandTopic> command;
  dds::Writer<dds::ElbowStateTopic> elbow;
  dds::Writer<dds::ControllerStateTopic> state;

  void publish(const controller::Iteration& it, const char* backend) {
    const auto& d = it.decision;
    msg::ElbowCommand cmd;
    cmd.sequence_number(it.sequence);
    cmd.time_ns(it.applied_wall_ns);
    cmd.input_sample_time_ns(it.input_sample_time_ns);
    cmd.input_sequence_number(it.input_sequence);
    cmd.extension_velocity_deg_s(it.command_deg_s);
    cmd.enabled(it.enabled);
    command.write(cmd);

    msg::ElbowState es;
    es.sequence_number(it.sequence);
    es.time_ns(it.applied_wall_ns);
    es.flexion_deg(it.reading.flexion_deg);
    es.extension_velocity_deg_s(it.reading.extension_velocity_deg_s);
    es.at_soft_limit(d.at_soft_limit);
    es.fault(!it.elbow_ok);
    es.backend(backend);
    elbow.write(es);

    msg::ControllerState st;
    st.sequence_number(it.sequence);
    st.time_ns(it.applied_wall_ns);
    st.input_sample_time_ns(it.input_sample_time_ns);
    st.input_sequence_number(it.input_sequence);
    st.mode(control::to_string(it.mode));
    st.status(to_msg(d.status));
    st.status_detail(d.detail);
    st.phi_deg(d.law.phi_deg);
    st.phi_ref_deg(d.law.phi_ref_deg);
    st.phi_ref0_deg(it.phi_ref0_deg);
    st.error_deg(d.law.error_deg);
    st.omega_law_deg_s(d.law.omega_deg_s);
    st.omega_command_deg_s(it.command_deg_s);
    st.reference_frozen(d.law.reference_frozen);
    st.deadzone_deg(it.law.deadzone_deg);
    st.cutoff_hz(it.law.cutoff_hz);
    st.gain_per_s(it.law.gain_per_s);
    st.parameters_request_id(it.parameters_request_id);
    st.parameters_accepted(it.parameters_accepted);
    st.parameters_message(it.parameters_message);
    state.write(st);
  }
};

/// --stop-motor (systemd's ExecStopPost, after a crash or a kill): reads only what stopping the
/// elbow needs, the `elbow:` section, so that a mistake anywhere else in controller.yaml (the
/// likely cause of the crash) cannot leave the motor running. The rest is best effort: its
/// errors are warnings. Exit 0 = the elbow was stopped and disabled; 1 = it could not be (why).
int stop_configured_motor(const std::string& config_path, bool sim, spdlog::logger& log) {
  controller::ControllerConfig cfg;
  try {
    cfg = controller::load_elbow_config(config_path);
  } catch (const std::exception& e) {
    log.critical("--stop-motor: cannot read the elbow: section, the motor was NOT stopped: {}",
                 e.what());
    return 1;
  }
  try {  // the whole file when it reads: the same limits and loop period as the controller's
    cfg = controller::load_config(config_path);
  } catch (const std::exception& e) {
    log.warn("--stop-motor: ignored (only elbow: is needed to stop the motor): {}", e.what());
  }
  if (sim) cfg.backend = "sim";
  // The RoboClaw's wire-time check is against the loop period (loop.period_s, maybe unread
  // here): a stop is one command, not a loop, so only the largest period allowed is checked.
  cfg.roboclaw.loop_period_s = std::max(cfg.roboclaw.loop_period_s, 0.1);
  try {
    controller::apply_tighter_limits(cfg);
  } catch (const std::exception& e) {
    log.warn("--stop-motor: ignored (only elbow: is needed to stop the motor): {}", e.what());
  }
  try {
    std::unique_ptr<hw::ElbowInterface> elbow = controller::make_elbow(cfg);
    if (auto s = elbow->configure(); !s) {
      log.critical("--stop-motor: the motor was NOT stopped: {}",
                   s.context("elbow configure").message());
      return 1;
    }
    // configure() left the output at duty 0 / disabled (PWM) or opened the port; deactivate()
    // sends the stop (RoboClaw speed 0) and disables it.
    elbow->deactivate();
    log.info("elbow {} stopped and disabled", elbow->backend());
  } catch (const std::exception& e) {
    log.critical("--stop-motor: the motor was NOT stopped: {}", e.what());
    return 1;
  }
  return 0;
}

int run(int argc, char** argv) {
  // First, before any hardware is touched: from here every stop signal (SIGHUP from a closed
  // terminal included) is a request that the code below honours, with the motor stopped if it
  // was activated. Before this line nothing has touched the elbow.
  util::install_hardware_stop_handlers();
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
      ->check(util::finite_in(0.001, 5.0));
  bool stop_motor = false;
  app.add_flag("--stop-motor", stop_motor,
               "Only stop and disable the configured elbow, then exit (systemd's ExecStopPost: a "
               "killed controller must not leave a motor running)");
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  util::LogOptions log_options{service.level_or("info"), service.log_file};
  log_options.non_blocking = true;  // a stalled log pipe or disk must never stall the loop
  auto log = util::setup_logging("ceac-controller", log_options);
  if (stop_motor) return stop_configured_motor(config_path, sim, *log);
  controller::ControllerConfig cfg = controller::load_config(config_path);
  if (sim) cfg.backend = "sim";
  controller::apply_tighter_limits(cfg);
  if (!mode.empty()) cfg.node.mode = mode;
  if (deadline > 0) cfg.node.input_deadline_s = deadline;
  if (auto s = controller::lock_memory(cfg.realtime); !s.ok())
    throw std::runtime_error(s.message());
  const dds::ParticipantOptions dds_options = service.participant("ceac-controller");

  std::unique_ptr<hw::ElbowInterface> elbow = controller::make_elbow(cfg);
  if (auto s = elbow->configure(); !s)
    throw std::runtime_error(s.context("elbow configure").message());

  dds::Participant participant(dds_options);
  Outputs out(participant);
  dds::HealthReporter health(participant, "ceac-controller");
  const int64_t start_mono_ns = util::monotonic_ns();  // our uptime, as our heartbeats count it
  // While the loop is stalled the watchdog says "stopped" on the command topic (sequence 0:
  // not one of the loop's iterations).
  controller::ControllerNode node(
      cfg.node, *elbow, util::monotonic_ns, util::wall_ns, [&](bool first_trip) {
        if (first_trip)  // cleared by the loop's next status report when it runs again
          health.set_status(msg::SERVICE_FAULT, "watchdog: control loop stalled, motor stopped");
        out.command.write(stop_command(0));
      });
  for (const auto& [name, counter] : node.counters().named())
    health.add_counter_source(name, counter);

  // No DDS deadline on this reader, whatever a profile says: Fast DDS 2.9 restarts a reader's
  // deadline timer for every sample on the receive thread, before the sample reaches us
  // (19-34 us of a 1 kHz sample's 135 us, docs/benchmarks.md). The node applies the input
  // deadline itself, on the followed source's arrivals, and counts the misses; the tracker
  // still offers the topic's deadline, and `ceac monitor` still requests it.
  dds::EndpointOptions input_qos;
  input_qos.deadline_s = 0.0;
  dds::Reader<dds::TrunkAngleTopic>::Callbacks on_trunk;
  on_trunk.on_sample = [&](const msg::TrunkAngle& s, const dds::fdds::SampleInfo& info) {
    controller::TrunkInput in;
    in.sample = {s.sequence_number(), s.phi_deg(), s.device_time_s(), s.valid(),
                 s.calibration_id()};
    in.sample_time_ns = s.sample_time_ns();
    in.source_id = s.source_id();
    in.writer = writer_id(info);
    node.push_trunk(std::move(in));
  };
  dds::Reader<dds::TrunkAngleTopic> trunk_in(participant, on_trunk, input_qos);
  // Another ceac-controller on the domain (Heartbeat is keyed by service name: a second
  // instance shares our key). Its beats reach the loop through a queue; the loop decides
  // (controller::PeerWatch): the one started later holds its motor stopped.
  util::InboundQueue<controller::PeerBeat> peer_beats(16);
  std::unique_ptr<dds::Reader<dds::HeartbeatTopic>> peers_in;
  try {
    peers_in = std::make_unique<dds::Reader<dds::HeartbeatTopic>>(
        participant, [&](const msg::Heartbeat& h, const dds::fdds::SampleInfo& info) {
          if (h.service() != "ceac-controller") return;
          peer_beats.push({dds::to_hex(dds::writer_participant(info)), h.host(), h.pid(),
                           h.uptime_ns(), h.status() == msg::SERVICE_STOPPING,
                           util::monotonic_ns()});
        });
  } catch (const dds::DdsError& e) {
    // Permissions issued before the controller read heartbeats (DDS-Security) deny the reader:
    // drive as before, and say what is missing (`ceac security init` grants it now).
    log->warn("cannot watch for a second controller on the domain: {}", e.what());
  }
  controller::PeerWatch peers(dds::to_hex(dds::participant_prefix(participant)),
                              util::s_to_ns(1.5));
  health.set_counter("duplicate_controller", 0);
  dds::Reader<dds::ControllerParametersTopic> params_in(
      participant, [&](const msg::ControllerParameters& p, const dds::fdds::SampleInfo&) {
        node.push_parameters(
            {p.request_id(), p.mode(), {p.deadzone_deg(), p.cutoff_hz(), p.gain_per_s()}});
      });

  // Under systemd (Type=notify, WatchdogSec=): the keep-alive is sent only while the loop
  // iterates and the node's own watchdog has not tripped, so a stalled loop gets the service
  // restarted (deploy/systemd/ceac-controller.service).
  util::SystemdNotifier systemd;
  uint64_t iterations_at_keep_alive = 0;
  auto keep_alive_if_healthy = [&] {
    const uint64_t iterations = node.counters().iterations.load();
    if (iterations == iterations_at_keep_alive || node.watchdog_tripped()) return;
    iterations_at_keep_alive = iterations;
    systemd.keep_alive(util::monotonic_ns());
  };

  // The publisher thread: the loop's outputs reach DDS from here, never from the loop.
  util::Doorbell publish_bell;
  util::InboundQueue<controller::Iteration> to_publish(8, &publish_bell);
  std::atomic<bool> publishing{true};
  std::thread publisher([&] {
    std::vector<controller::Iteration> batch;
    batch.reserve(to_publish.capacity());
    while (publishing || to_publish.size() > 0) {
      publish_bell.wait_for(std::chrono::milliseconds(50));
      batch.clear();
      to_publish.drain(batch);
      for (const auto& it : batch) out.publish(it, elbow->backend());
      keep_alive_if_healthy();
    }
  });
  // Stops the publisher once its queue is drained: on the normal exit below, and on any
  // exception out of the loop.
  struct JoinOnExit {
    std::atomic<bool>& flag;
    util::Doorbell& bell;
    std::thread& thread;
    void join() {
      flag = false;
      bell.ring();
      if (thread.joinable()) thread.join();
    }
    ~JoinOnExit() { join(); }
  } join_publisher{publishing, publish_bell, publisher};

  // SCHED_FIFO from here on: this thread (the loop) and the watchdog it starts; the DDS,
  // heartbeat and publisher threads above keep the normal policy.
  if (auto s = controller::make_thread_realtime(cfg.realtime); !s.ok())
    throw std::runtime_error(s.message());
  // A stop requested during start-up: the elbow is configured (output at duty 0 / disabled, or
  // the port open) but not activated. Stop and disable it, as --stop-motor does, and exit as
  // after a stop in the loop.
  if (util::stop_requested()) {
    elbow->deactivate();
    log->info("stopped ({}) during start-up, before the elbow was activated: motor disabled",
              util::signal_name(util::stop_signal_number().load()));
    return 0;
  }
  if (auto s = node.start(); !s.ok()) throw std::runtime_error(s.message());
  // From here a stop request ends the loop below (or skips it, if it came already) and the
  // motor is stopped and disabled before exit.
  log->info(
      "mode {} (zeta {} deg, f_c {} Hz, lambda {} 1/s), backend {}, input deadline {} s, domain {}",
      cfg.node.mode, cfg.node.law.deadzone_deg, cfg.node.law.cutoff_hz, cfg.node.law.gain_per_s,
      elbow->backend(), cfg.node.input_deadline_s, dds_options.domain_id);
  health.set_status(msg::SERVICE_DEGRADED, "waiting for trunk input");
  systemd.ready("control loop running, backend " + std::string(elbow->backend()));

  int64_t last_loop_report_ns = 0;
  // Kept in the running detail: a monitor cut off while the elbow stopped reads why on return.
  std::string last_stop_reason;
  std::vector<controller::PeerBeat> beats;
  std::string duplicate_detail;  // the last verdict's (empty: alone on the domain)
  bool duplicate_yield = false;
  while (!util::stop_requested()) {
    node.wait_for_input();
    beats.clear();
    peer_beats.drain(beats);
    for (const auto& b : beats) peers.heard(b);
    const int64_t now_mono_ns = util::monotonic_ns();
    const auto verdict = peers.check(now_mono_ns, now_mono_ns - start_mono_ns);
    const bool duplicate_changed = verdict.detail != duplicate_detail;
    if (duplicate_changed) {
      duplicate_detail = verdict.detail;
      duplicate_yield = verdict.yield;
      node.set_hold(verdict.yield ? verdict.detail : std::string());
      health.set_counter("duplicate_controller", peers.instances_seen());
      if (verdict.detail.empty())
        log->warn("no other controller on the domain any more");
      else if (verdict.yield)
        log->critical("{}", verdict.detail);
      else
        log->error("{}", verdict.detail);
    }
    controller::Iteration it = node.iterate();
    if (it.status_changed || duplicate_changed) {
      const bool ok = it.decision.status == control::LoopStatus::kRunning;
      if (!ok && !duplicate_yield) last_stop_reason = it.decision.detail;
      if (duplicate_yield)  // held: cannot do its job while the other one drives
        health.set_status(msg::SERVICE_FAULT, duplicate_detail);
      else if (!duplicate_detail.empty())  // driving, but the operator must stop the other one
        health.set_status(
            msg::SERVICE_DEGRADED,
            duplicate_detail + "; " +
                (ok ? contracts::running_detail(last_stop_reason) : it.decision.detail));
      else
        health.set_status(ok ? msg::SERVICE_OK : msg::SERVICE_DEGRADED,
                          ok ? contracts::running_detail(last_stop_reason) : it.decision.detail);
    }
    if (it.applied_wall_ns - last_loop_report_ns > 200'000'000) {
      last_loop_report_ns = it.applied_wall_ns;
      health.set_loop(node.loop_snapshot());
    }
    to_publish.push(std::move(it));
  }

  // A stop signal (install_hardware_stop_handlers): the motor is stopped before the process
  // exits.
  systemd.stopping();
  node.stop();
  const uint64_t iterations = node.counters().iterations.load();
  join_publisher.join();
  out.command.write(stop_command(iterations + 1));
  log->info("stopped ({}): motor disabled after {} iterations",
            util::signal_name(util::stop_signal_number().load()), iterations);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the last samples go out
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-controller", ceac::run, argc, argv);
}
