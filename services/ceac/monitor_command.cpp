// ceac monitor: loop health at a glance. A live, refreshing terminal table of every host
// (reachable, clock offset and round trip from its ceac-clock), every topic (rate, jitter,
// clock-corrected latency, missed deadlines) and every service's heartbeat, with warnings and the
// returns of silent services; --json --duration S prints one JSON document for scripts.
#include <chrono>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "dds/monitor.hpp"
#include "dds/service_options.hpp"
#include "util/cli_checks.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {
struct MonitorArgs {
  dds::DdsFlags dds;
  double duration_s = 0.0;
  double refresh_s = 1.0;
  bool json = false;
  dds::MonitorOptions monitor;
};
}  // namespace

void add_monitor_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<MonitorArgs>();
  CLI::App* cmd = app.add_subcommand(
      "monitor", "Watch topic rates, jitter, latency, deadlines and service heartbeats");
  dds::add_dds_flags(*cmd, args->dds);
  cmd->add_option("--duration", args->duration_s, "Stop after S seconds (0 = until Ctrl-C)")
      ->check(util::finite_non_negative());
  cmd->add_option("--refresh", args->refresh_s, "Table refresh period (s)")
      ->check(util::finite_positive());
  cmd->add_flag("--json", args->json, "Print one JSON document at the end instead of a live table");
  cmd->add_option("--clock-warn-ms", args->monitor.clock_warn_ms,
                  "Warn when a host's clock is off this one's by more than MS (default 2 ms)")
      ->check(util::finite_positive());
  cmd->add_option("--probe-period", args->monitor.probe_period_s,
                  "Clock probe period (s; every host's ceac-clock answers)")
      ->check(util::finite_positive());
  cmd->add_option("--missing-after", args->monitor.missing_after_s,
                  "Heartbeat silence after which a service is missing (s)")
      ->check(util::finite_positive());
  cmd->add_flag(
      "--no-clock-probe", [args](int64_t) { args->monitor.probe_clocks = false; },
      "Do not probe the hosts' clocks (latency from other hosts then stays uncorrected)");
  cmd->callback([args, &run] {
    run = [args]() -> int {
      const dds::ParticipantOptions options = args->dds.participant("ceac-monitor");
      if (args->json && args->duration_s <= 0) args->duration_s = 5.0;
      dds::Participant participant(options);
      dds::Monitor monitor(participant, args->monitor);
      util::install_stop_handlers();
      const auto start = std::chrono::steady_clock::now();
      auto elapsed = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      };
      auto next_refresh = start;
      while (!util::stop_requested() && (args->duration_s <= 0 || elapsed() < args->duration_s)) {
        if (!args->json && std::chrono::steady_clock::now() >= next_refresh) {
          std::cout << "\033[2J\033[H"
                    << "ceac monitor - domain " << options.domain_id << " - "
                    << static_cast<int>(elapsed()) << " s\n\n"
                    << monitor.to_table() << std::flush;
          next_refresh += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
              std::chrono::duration<double>(args->refresh_s));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (args->json) {
        auto j = monitor.to_json();
        j["domain"] = options.domain_id;
        j["duration_s"] = elapsed();
        std::cout << j.dump(2) << std::endl;
      }
      return 0;
    };
  });
}

}  // namespace ceac::cli
