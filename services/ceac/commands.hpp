#pragma once
// Each subcommand of `ceac` lives in its own <name>_command.cpp and registers itself here.
// The callback returns the process exit code; errors at start-up are exceptions caught in main.
#include <CLI/CLI.hpp>
#include <functional>

#include "util/cli_checks.hpp"

namespace ceac::cli {

using Run = std::function<int()>;

/// The law's flags (--zeta, --fc, --gain) of every offline command: finite and physically
/// meaningful, so `--gain 1e308` is refused by name instead of writing inf and nan rows.
inline CLI::Validator zeta_deg_check() { return util::finite_in(0.0, 30.0); }
inline CLI::Validator cutoff_hz_check() { return util::finite_in(0.001, 10.0); }
inline CLI::Validator gain_per_s_check() { return util::finite_in(0.0, 50.0); }

/// Adds `replay` to the app; the returned pointer is set to the command to run when chosen.
void add_replay_command(CLI::App& app, Run& run);
/// `monitor`: topic rates / jitter / latency / deadlines and service heartbeats.
void add_monitor_command(CLI::App& app, Run& run);
/// `launch`: a deployment's services from one YAML file.
void add_launch_command(CLI::App& app, Run& run);
/// `bench latency`: the control path across processes vs a raw-UDP baseline.
void add_bench_command(CLI::App& app, Run& run);
/// `elbow calibrate | home`: the E-TWO bench calibration on its RoboClaw (docs/hardware.md).
void add_elbow_command(CLI::App& app, Run& run);
/// `analyze` (one trial's metrics as JSON) and `stats` (Welch t-tests over a metrics CSV).
void add_analyze_command(CLI::App& app, Run& run);
void add_stats_command(CLI::App& app, Run& run);
/// `report`: exported sessions -> metrics CSV, statistics, PLplot figures, HTML (docs/analysis.md).
void add_report_command(CLI::App& app, Run& run);
/// `snapshots`: the task server's screens rendered to PNG (docs/tasks.md).
void add_snapshots_command(CLI::App& app, Run& run);
/// `simulate`: the simulated participant offline: line / drawing / reaching / block.
void add_simulate_command(CLI::App& app, Run& run);
/// `play` (republish a recording on DDS) and `export` (recording -> trial CSVs + JSON).
void add_play_command(CLI::App& app, Run& run);
void add_export_command(CLI::App& app, Run& run);
/// `dump`: a recording's samples with every field by name (JSON lines / CSV).
void add_dump_command(CLI::App& app, Run& run);
/// `session`: run / resume a participant's protocol session through ceac-task (docs/protocol.md).
void add_session_command(CLI::App& app, Run& run);
/// `calibrate`: ceac-tracker takes the current posture as upright; waits for its new calibration.
void add_calibrate_command(CLI::App& app, Run& run);
/// `whatif`: another law on an exported session, open loop / through the twin (issue 20).
void add_whatif_command(CLI::App& app, Run& run);
/// `simulate study`: simulated participants' sessions + the validation table (issue 20).
void add_simulate_study(CLI::App* simulate, Run& run);
/// `tune`: the CEAC gains searched over the twin, Pareto fronts (issue 20).
void add_tune_command(CLI::App& app, Run& run);
/// `security init`: the lab's DDS-Security CAs, identities, governance, permissions.
void add_security_command(CLI::App& app, Run& run);

}  // namespace ceac::cli
