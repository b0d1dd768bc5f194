// ceac: the platform's command-line tool (offline replay, analysis, monitoring, sessions, ...).
#include <iostream>

#include "commands.hpp"
#include "util/guarded_main.hpp"

namespace {

// Everything, the CLI's set-up included, inside guarded_main: an exception while building the
// command tree is an error message, not std::terminate.
int run_cli(int argc, char** argv) {
  CLI::App app{"ceac - the CEAC prosthesis-control research platform (version " CEAC_VERSION ")"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(CEAC_VERSION));
  ceac::cli::Run run;
  // The Pi's build (CEAC_BUILD_EXPERIMENT=OFF) has monitor, launch, bench and elbow only.
#if CEAC_WITH_EXPERIMENT
  ceac::cli::add_replay_command(app, run);
#endif
  ceac::cli::add_monitor_command(app, run);
  ceac::cli::add_launch_command(app, run);
  ceac::cli::add_bench_command(app, run);
  ceac::cli::add_elbow_command(app, run);
  ceac::cli::add_calibrate_command(app, run);
#if CEAC_WITH_EXPERIMENT
  ceac::cli::add_analyze_command(app, run);
  ceac::cli::add_stats_command(app, run);
  ceac::cli::add_report_command(app, run);
  ceac::cli::add_snapshots_command(app, run);
  ceac::cli::add_simulate_command(app, run);
  ceac::cli::add_play_command(app, run);
  ceac::cli::add_export_command(app, run);
  ceac::cli::add_dump_command(app, run);
  ceac::cli::add_session_command(app, run);
  ceac::cli::add_whatif_command(app, run);
  ceac::cli::add_tune_command(app, run);
#endif
  ceac::cli::add_security_command(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return run ? run() : 0;
}

}  // namespace

int main(int argc, char** argv) { return ceac::util::guarded_main("ceac", run_cli, argc, argv); }
