// ceac-clock: one per host. Answers the clock probe with this host's wall clock, so that every
// other host can measure its offset and round trip (docs/deployment.md "Clocks"); the
// reference host's instance (the laptop: --reference) also probes every host once a second and
// publishes the estimates on ceac/clock/offset, which the logger records and `ceac export` uses.
//
// A host service, not a thread in each service: the offset is a property of the host's clock,
// which all its processes share, and the controller's process then does no clock work at all.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <thread>

#include "dds/clock_probe.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/guarded_main.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

int run(int argc, char** argv) {
  CLI::App app{"ceac-clock: answers the clock probe; --reference also measures every host"};
  dds::ServiceOptions service;
  std::string host = dds::local_hostname();
  bool reference = false;
  double period_s = 1.0;
  size_t window = 8;
  double duration_s = 0.0;
  double test_offset_ms = 0.0;
  app.add_option("--host-name", host, "Name this host answers as (default: its hostname)");
  app.add_flag("--reference", reference,
               "This host's clock is the reference: probe every host, publish ClockOffset");
  app.add_option("--period", period_s, "Probe period with --reference (s)")
      ->check(util::finite_positive(3600.0));
  app.add_option("--window", window, "Probes per host the estimate is taken from")
      ->check(CLI::Range(1, 64));
  util::add_duration_option(app, duration_s);
  app.add_option("--test-clock-offset-ms", test_offset_ms,
                 "Tests only: answer with this host's clock shifted by MS milliseconds");
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  auto log = util::setup_logging("ceac-clock", {service.level_or("info"), service.log_file});
  const dds::ParticipantOptions options = service.participant("ceac-clock");
  const clock::WallClock wall(static_cast<int64_t>(test_offset_ms * 1e6));
  if (wall.offset_ns() != 0)
    log->warn("test clock offset {} ms: this host's answers are deliberately wrong",
              test_offset_ms);
  dds::Participant participant(options);
  // The heartbeat names the host: two hosts' instances are two services for the monitor.
  dds::HealthReporter health(participant, "ceac-clock@" + host);
  dds::ClockResponder responder(participant, host, wall);
  std::unique_ptr<dds::ClockProber> prober;
  if (reference) {
    dds::ClockProber::Options o;
    o.period_s = period_s;
    o.window = window;
    o.publish_offsets = true;
    o.reference_host = host;
    prober = std::make_unique<dds::ClockProber>(
        participant, "ceac-clock@" + host + "/" + std::to_string(getpid()), wall, o);
  }
  util::install_stop_handlers();
  health.set_status(msg::SERVICE_OK, reference ? "reference clock, probing" : "answering");
  log->info("answering as '{}'{}, domain {}", host, reference ? ", reference: probing" : "",
            options.domain_id);
  const int64_t start = util::monotonic_ns();
  while (!util::stop_requested() &&
         (duration_s <= 0 || util::ns_to_s(util::monotonic_ns() - start) < duration_s)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    health.set_counter("answered", responder.answered());
    health.set_counter("answer_queue_dropped", responder.dropped());
    if (prober) {
      health.set_counter("probes_sent", prober->sent());
      health.set_counter("hosts_answering", prober->hosts().size());
    }
  }
  log->info("stopped after {} answers", responder.answered());
  return 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-clock", ceac::run, argc, argv);
}
