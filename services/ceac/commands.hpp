#pragma once
// Each subcommand of `ceac` lives in its own <name>_command.cpp and registers itself here.
// The callback returns the process exit code; errors at start-up are exceptions caught in main.
#include <CLI/CLI.hpp>
#include <functional>

namespace ceac::cli {

using Run = std::function<int()>;

/// Adds `replay` to the app; the returned pointer is set to the command to run when chosen.
void add_replay_command(CLI::App& app, Run& run);

}  // namespace ceac::cli
