// ceac-mocap: motion capture -> DDS. OptiTrack NatNet frames of data (UDP unicast or multicast) or
// a CSV recording -> pen tip in the task frame -> MocapFrame on ceac/mocap/frame, with a heartbeat.
// Bad datagrams are counted by kind and dropped; the loop never throws on input.
#include <CLI/CLI.hpp>
#include <chrono>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "bridge.hpp"
#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "mocap/csv_replay.hpp"
#include "mocap/natnet_client.hpp"
#include "mocap_config.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

msg::MocapFrame to_msg(const hw::mocap::MocapSample& s, const std::string& source_id) {
  msg::MocapFrame f;
  f.source_id(source_id);
  f.frame(s.frame);
  f.sample_time_ns(s.sample_time_ns);
  f.pen_m({s.pen_m.x(), s.pen_m.y(), s.pen_m.z()});
  f.pen_valid(s.pen_valid);
  f.trunk_deg(s.trunk_deg);
  f.shoulder_deg(s.shoulder_deg);
  f.elbow_deg(s.elbow_deg);
  f.publish_time_ns(util::wall_ns());
  return f;
}

int run(int argc, char** argv) {
  CLI::App app{"ceac-mocap: motion capture (OptiTrack NatNet / CSV replay) -> ceac/mocap/frame"};
  std::string config_path, source, csv, bind, group, source_id, server, pen_name;
  int port = -1, pen_id = std::numeric_limits<int>::min();
  double speed = std::numeric_limits<double>::quiet_NaN();
  bool loop = false;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (deploy/mocap.yaml)");
  app.add_option("--source", source, "natnet | csv")->check(CLI::IsMember({"natnet", "csv"}));
  app.add_option("--csv", csv, "Recording to replay (implies --source csv)");
  // Finite: NaN is this option's "not given", so `--speed nan` was silently ignored.
  app.add_option("--speed", speed, "CSV replay speed factor (<= 0: as fast as possible)")
      ->check(util::finite_in(-1000.0, 1000.0));
  app.add_flag("--loop", loop, "Replay the CSV forever");
  // 0: a port of the kernel's choosing, which only a unicast client can tell Motive (checked
  // below, once the config's server address is known).
  auto* port_option = app.add_option("--port", port, "NatNet data port (Motive default 1511)")
                          ->check(util::finite_in(0, 65535));
  app.add_option("--bind", bind, "Local address to bind (127.0.0.1; 0.0.0.0 in the lab)");
  app.add_option("--multicast-group", group, "Join this multicast group (Motive: 239.255.42.99)");
  app.add_option("--pen-rigid-body-id", pen_id, "Motive streaming id of the pen rigid body");
  app.add_option("--pen-rigid-body-name", pen_name, "Or the pen rigid body's name in Motive");
  app.add_option("--server", server, "Motive PC: NAT_CONNECT handshake (unicast needs it)");
  app.add_option("--source-id", source_id, "MocapFrame.source_id (default optitrack / replay)");
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  mocap::MocapConfig cfg = mocap::load_mocap_config(config_path);
  const bool source_id_configured = !config_path.empty() && cfg.source_id != "optitrack";
  if (!csv.empty()) {
    cfg.source = "csv";
    cfg.csv_path = csv;
  }
  if (!source.empty()) cfg.source = source;
  if (!std::isnan(speed)) cfg.csv_speed = speed;
  if (loop) cfg.csv_loop = true;
  if (port_option->count() > 0) cfg.port = port;
  if (!bind.empty()) cfg.bind = bind;
  if (!group.empty()) cfg.multicast_group = group;
  if (pen_id != std::numeric_limits<int>::min()) cfg.pen_rigid_body_id = pen_id;
  if (!pen_name.empty()) cfg.pen_rigid_body_name = pen_name;
  if (!server.empty()) cfg.server_address = server;
  if (cfg.source == "natnet" && cfg.port == 0 && cfg.server_address.empty())
    throw util::ConfigError(
        "NatNet data port 0 (natnet.port / --port) binds a port of the kernel's choosing, which "
        "Motive learns only from a unicast connect: give Motive's data port (1511), or "
        "natnet.server_address / --server");
  if (cfg.source == "natnet" && !cfg.pen_rigid_body_name.empty() && cfg.server_address.empty())
    throw util::ConfigError("the pen rigid body by name needs natnet.server_address / --server");
  if (!source_id.empty()) {
    cfg.source_id = source_id;
  } else if (cfg.source == "csv" && !source_id_configured) {
    cfg.source_id = "replay";  // the IDL's name for a recording
  }
  cfg.log_level = service.level_or(cfg.log_level);
  const dds::ParticipantOptions dds_options = service.participant("ceac-mocap");
  auto log = util::setup_logging("ceac-mocap", {cfg.log_level, service.log_file});

  mocap::BridgeOptions bridge_options;
  bridge_options.natnet_version = cfg.natnet_version;
  bridge_options.pen_rigid_body_id = cfg.pen_rigid_body_id;
  bridge_options.pen_rigid_body_name = cfg.pen_rigid_body_name;
  bridge_options.pen_tip_offset_m = cfg.pen_tip_offset_m;
  bridge_options.mocap_to_task = cfg.mocap_to_task;
  mocap::Bridge bridge(bridge_options);

  // Inputs first: a bad file or a busy port is a start-up error (exit 1), before DDS comes up.
  std::unique_ptr<hw::mocap::NatNetClient> udp;
  std::unique_ptr<hw::mocap::CsvReplaySource> replay;
  std::string input;
  if (cfg.source == "natnet") {
    hw::mocap::NatNetClientOptions o;
    o.server_address = cfg.server_address;
    o.command_port = cfg.command_port;
    o.bind_address = cfg.bind;
    o.data_port = cfg.port;
    o.multicast_group = cfg.multicast_group;
    o.multicast_interface = cfg.multicast_interface;
    o.version = cfg.natnet_version;
    o.keepalive_period_s = cfg.keepalive_period_s;
    o.want_model_defs = !cfg.pen_rigid_body_name.empty();
    udp = std::make_unique<hw::mocap::NatNetClient>(o);
    input = "NatNet " + cfg.bind + ":" + std::to_string(udp->data_port()) +
            (cfg.multicast_group.empty() ? " (unicast)" : " group " + cfg.multicast_group) +
            (cfg.server_address.empty()
                 ? std::string(", listening only")
                 : ", server " + cfg.server_address + ":" + std::to_string(cfg.command_port)) +
            ", version " + (cfg.natnet_version ? cfg.natnet_version->str() : "auto") +
            ", pen rigid body " +
            (cfg.pen_rigid_body_name.empty() ? std::to_string(cfg.pen_rigid_body_id)
                                             : "'" + cfg.pen_rigid_body_name + "'");
  } else {
    if (cfg.csv_path.empty()) throw util::ConfigError("source csv needs csv.path or --csv FILE");
    // As fast as possible, forever: a flood of the domain, not a replay.
    if (cfg.csv_loop && cfg.csv_speed <= 0)
      throw util::ConfigError(
          "--loop (csv.loop) with --speed (csv.speed) <= 0, as fast as "
          "possible, would publish " +
          cfg.csv_path + " without pause, forever: give a speed > 0");
    // Rows are taken as fast as asked; ReplayPacer paces them at csv_speed.
    replay = std::make_unique<hw::mocap::CsvReplaySource>(
        cfg.csv_path, hw::mocap::CsvReplayOptions{false, cfg.csv_loop});
    input = "CSV " + cfg.csv_path + " (" + std::to_string(replay->size()) + " rows, speed " +
            std::to_string(cfg.csv_speed) + ")";
  }

  dds::Participant participant(dds_options);
  dds::Writer<dds::MocapFrameTopic> out(participant);
  dds::HealthReporter health(participant, "ceac-mocap", cfg.heartbeat_period_s);
  util::install_stop_handlers();
  log->info("reading {} -> ceac/mocap/frame (domain {}), source id '{}', mocap->task: {}", input,
            dds_options.domain_id, cfg.source_id, cfg.transform_description);
  health.set_status(msg::SERVICE_OK, "waiting for frames from " + input);

  uint64_t published = 0, write_failures = 0;
  util::LoopStats loop_stats(0.0);
  int64_t last_health_ns = 0, last_frame_mono = 0;
  dds::InputHealth input_health(health, "publishing frames", "no frame for 0.5 s");
  uint64_t bad_logged = 0;
  std::string problem_logged;  // the client's last problem, as last logged
  auto report = [&] {
    for (const auto& [name, value] : bridge.counters().as_map()) health.set_counter(name, value);
    if (udp)
      for (const auto& [name, value] : udp->counters()) health.set_counter(name, value);
    health.set_counter("frames_published", published);
    health.set_counter("write_failures", write_failures);
    health.set_loop(loop_stats.snapshot());
  };
  auto publish = [&](const hw::mocap::MocapSample& s) {
    if (out.write(to_msg(s, cfg.source_id))) {
      ++published;
    } else {
      ++write_failures;
    }
    last_frame_mono = util::monotonic_ns();
    loop_stats.tick(last_frame_mono);
  };

  if (replay) {
    // A replay nobody hears is lost: give the subscribers a moment to match first.
    const int64_t until = util::monotonic_ns() + util::s_to_ns(cfg.wait_for_reader_s);
    while (out.matched() == 0 && util::monotonic_ns() < until && !util::stop_requested())
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (out.matched() == 0) log->warn("no subscriber on ceac/mocap/frame; replaying anyway");
  }

  mocap::ReplayPacer pacer(cfg.csv_speed);
  std::vector<uint8_t> buffer(65536);
  std::optional<hw::mocap::NatNetVersion> version_logged;
  uint64_t defs_seen = 0;
  while (!util::stop_requested()) {
    if (udp) {
      const long n = udp->receive(buffer.data(), buffer.size(), 0.05);
      // What the server told the client since: the version to read frames with, the names.
      if (udp->version() != version_logged) {
        version_logged = udp->version();
        bridge.set_natnet_version(version_logged);
        if (version_logged)
          log->info("reading NatNet {} frames{}", version_logged->str(),
                    udp->server_info() ? " (" + udp->server_info()->application + " replied)" : "");
      }
      if (udp->model_defs_generation() != defs_seen) {
        defs_seen = udp->model_defs_generation();
        bridge.set_model_defs(*udp->model_defs());
        if (bridge.pen_id())
          log->info("pen rigid body '{}' is streaming id {}", cfg.pen_rigid_body_name,
                    *bridge.pen_id());
        else
          log->warn("no rigid body named '{}' in Motive's model definitions ({} rigid bodies)",
                    cfg.pen_rigid_body_name, udp->model_defs()->rigid_bodies.size());
      }
      if (n >= 0) {
        if (auto s = bridge.ingest_datagram(buffer.data(), static_cast<size_t>(n), util::wall_ns()))
          publish(*s);
        if (bridge.take_models_changed()) udp->refresh_model_defs();
      }
      // The client retries on its own; the reason goes to the log once per distinct text.
      if (const auto& problem = udp->last_problem();
          !problem.ok() && problem.message() != problem_logged) {
        problem_logged = problem.message();
        log->warn(
            "NatNet client: {} (retried; counted in natnet_send_failures, "
            "natnet_bad_model_defs)",
            problem_logged);
      }
      if (bridge.counters().bad_packets > bad_logged) {
        bad_logged = bridge.counters().bad_packets;
        log->debug("bad NatNet datagram ({} so far): {}", bad_logged, bridge.counters().last_error);
      }
    } else {
      auto row = replay->next(0.0);
      if (!row) {
        log->info("end of recording {}", cfg.csv_path);
        break;
      }
      hw::mocap::MocapSample s = bridge.ingest_sample(*row);
      const int64_t due = pacer.schedule(s, util::monotonic_ns(), util::wall_ns());
      // Sleep in short slices so a stop request is honoured during long gaps of a recording.
      while (!util::stop_requested()) {
        const int64_t left = due - util::monotonic_ns();
        if (left <= 0) break;
        std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(left, 50'000'000)));
      }
      publish(s);
    }
    const int64_t now = util::monotonic_ns();
    input_health.update(last_frame_mono, now);
    if (now - last_health_ns > 200'000'000) {
      last_health_ns = now;
      report();
    }
  }
  report();
  health.publish_now();
  const auto& c = bridge.counters();
  log->info("stopping: {} frames in, {} published, {} bad datagrams, {} without pen", c.frames_in,
            published, c.bad_packets, c.pen_missing);
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-mocap", ceac::run, argc, argv);
}
