// ceac play: republishes a recording (SESSION_DIR or a .db) on DDS at its original timing, or
// faster, so a session can be re-watched on the monitor or re-run through a controller.
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "dds/service_options.hpp"
#include "recording/player.hpp"
#include "recording/store.hpp"
#include "util/cli_checks.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {
// Exit code: control-path topics refused (or stopped) for a live controller on the domain.
constexpr int kExitLiveController = 4;

struct PlayArgs {
  std::string source;
  double speed = 1.0;
  dds::DdsFlags dds;
  std::string topics;
  bool control_topics = false;
  double wait_s = 1.0;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}
}  // namespace

void add_play_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<PlayArgs>();
  CLI::App* cmd = app.add_subcommand("play", "Republish a recording on DDS at its original timing");
  cmd->add_option("SESSION_OR_DB", args->source, "Session directory (its recording.db) or database")
      ->required();
  cmd->add_option("--speed", args->speed, "Time scale: 2 = twice as fast, 0 = as fast as possible")
      ->check(util::finite_in(0.0, 1000.0));
  dds::add_dds_flags(*cmd, args->dds);
  cmd->add_option("--topics", args->topics,
                  "Comma-separated topic names (default: all recorded but heartbeats and the "
                  "control-path topics)");
  cmd->add_flag("--control-topics", args->control_topics,
                "Also play the control-path topics (ceac/trunk/angle, ceac/controller/parameters, "
                "ceac/tracker/command); refused while a controller that is not simulated is live "
                "on the domain");
  cmd->add_option("--wait", args->wait_s, "Seconds to let readers match before playing")
      ->check(util::finite_in(0.0, 600.0));
  cmd->callback([args, &run] {
    run = [args]() -> int {
      const dds::ParticipantOptions options = args->dds.participant("ceac-play");
      recording::PlayOptions play;
      play.speed = args->speed;
      play.topics = split(args->topics);
      play.control_topics = args->control_topics;
      play.discovery_wait_s = args->wait_s;
      const std::string db = recording::resolve_db_path(args->source);
      dds::Participant participant(options);
      util::install_stop_handlers();
      recording::PlayResult result;
      try {
        result = recording::play(participant, db, play, [] { return util::stop_requested(); });
      } catch (const recording::LiveControllerError& e) {
        std::cerr << "ceac play: domain " << options.domain_id << ": " << e.what() << std::endl;
        return kExitLiveController;
      }
      if (!result.control_topics_left_out.empty()) {
        std::cerr << "ceac play: not played (control path; --control-topics or --topics to play "
                     "them):";
        for (const auto& t : result.control_topics_left_out) std::cerr << " " << t;
        std::cerr << std::endl;
      }
      uint64_t total = 0;
      for (const auto& [topic, n] : result.published) {
        std::cout << topic << ": " << n << "\n";
        total += n;
      }
      std::cout << "published " << total << " samples in " << result.duration_s << " s";
      if (result.undecodable) std::cout << ", " << result.undecodable << " undecodable";
      if (result.write_failures) std::cout << ", " << result.write_failures << " write failures";
      std::cout << std::endl;
      if (!result.stopped_for_controller.empty()) {
        std::cerr << "ceac play: stopped: a controller not known to be simulated appeared on "
                     "domain "
                  << options.domain_id << " while control-path topics played ("
                  << result.stopped_for_controller << ")" << std::endl;
        return kExitLiveController;
      }
      return (result.undecodable || result.write_failures) ? 3 : 0;
    };
  });
}

}  // namespace ceac::cli
