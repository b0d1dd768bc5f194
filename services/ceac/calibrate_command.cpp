// ceac calibrate: asks ceac-tracker to take the participant's current posture as upright
// (TrackerCommand "calibrate") and reports the result: the tracker's first valid trunk angle
// with a new calibration_id. Exit 0 when confirmed, 1 when not within --timeout, 130 on Ctrl-C.
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <thread>

#include "commands.hpp"
#include "dds/endpoint.hpp"
#include "dds/service_options.hpp"
#include "tracker/calibration_store.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {
struct CalibrateArgs {
  dds::DdsFlags dds;
  std::string source_id = "vive-back";
  double timeout_s = 5.0;
};

int calibrate(const CalibrateArgs& args) {
  dds::ParticipantOptions options = args.dds.participant("ceac-calibrate");
  // An operator tool: the session role is granted ceac/tracker/command (docs/security.md).
  if (options.security_role.empty()) options.security_role = "session";
  dds::Participant participant(options);
  std::mutex mutex;
  hw::CalibrationWatch watch(args.source_id);
  dds::Reader<dds::TrunkAngleTopic> angles(
      participant, [&](const msg::TrunkAngle& a, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        watch.observe(a.source_id(), a.calibration_id(), a.valid(), a.phi_deg());
      });
  dds::Writer<dds::TrackerCommandTopic> commands(participant);
  util::install_stop_handlers();
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(args.timeout_s));
  auto locked = [&](auto f) {
    std::lock_guard<std::mutex> lock(mutex);
    return f();
  };
  // The tracker must be heard first: its current calibration_id is what a new one differs from.
  while (!(locked([&] { return watch.heard(); }) && commands.matched() > 0)) {
    if (util::stop_requested()) return 130;
    if (Clock::now() > deadline) {
      std::fprintf(stderr,
                   "ceac calibrate: no trunk angle from source '%s' on DDS domain %d within %.1f s "
                   "(is ceac-tracker running and receiving poses?)\n",
                   args.source_id.c_str(), participant.domain_id(), args.timeout_s);
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  msg::TrackerCommand c;
  c.request_id(static_cast<uint64_t>(util::wall_ns() / 1000));
  c.action("calibrate");
  locked([&] {
    watch.requested();
    return 0;
  });
  if (!commands.write(c)) {
    std::fprintf(stderr, "ceac calibrate: the request could not be written\n");
    return 1;
  }
  while (!locked([&] { return watch.confirmed().has_value(); })) {
    if (util::stop_requested()) return 130;
    if (Clock::now() > deadline) {
      std::fprintf(stderr,
                   "ceac calibrate: request %llu sent, but source '%s' published no valid sample "
                   "with a new calibration within %.1f s (still calibration %u)\n",
                   static_cast<unsigned long long>(c.request_id()), args.source_id.c_str(),
                   args.timeout_s, locked([&] { return watch.before(); }));
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  locked([&] {
    std::printf("calibrated: source '%s', calibration_id %u (was %u), phi %.2f deg, request %llu\n",
                args.source_id.c_str(), *watch.confirmed(), watch.before(), watch.phi_deg(),
                static_cast<unsigned long long>(c.request_id()));
    return 0;
  });
  return 0;
}
}  // namespace

void add_calibrate_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Take the participant's current posture as upright (ceac-tracker) and report the result");
  dds::add_dds_flags(*cmd, args->dds);
  cmd->add_option("--source-id", args->source_id, "The tracker's source_id")->capture_default_str();
  cmd->add_option("--timeout", args->timeout_s, "Give up after S s")
      ->check(util::finite_positive(3600.0))
      ->capture_default_str();
  cmd->callback([args, &run] { run = [args]() -> int { return calibrate(*args); }; });
}

}  // namespace ceac::cli
