// ceac export: a recorded session -> trials.csv, trials/<trial_id>.csv and export.json, the input
// of `ceac report` and what a researcher opens in pandas / MATLAB (docs/recording.md).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "recording/export.hpp"

namespace ceac::cli {

namespace {
struct ExportArgs {
  std::string session_dir;
  std::string db;
  std::string source_dir = CEAC_SOURCE_DIR;
};
}  // namespace

void add_export_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand("export", "Export a recorded session to per-trial CSV + JSON");
  cmd->add_option("SESSION_DIR", args->session_dir, "Session directory (with recording.db)")
      ->required();
  cmd->add_option("--db", args->db, "Recording to read (default: SESSION_DIR/recording.db)");
  cmd->add_option("--source-dir", args->source_dir,
                  "Repository root the trials' path files are relative to");
  cmd->callback([args, &run] {
    run = [args]() -> int {
      recording::ExportOptions options;
      options.session_dir = args->session_dir;
      options.db_path = args->db;
      options.source_dir = args->source_dir;
      const auto result = recording::export_session(options);
      size_t rows = 0;
      for (const auto& t : result.trials) rows += t.rows;
      for (const auto& w : result.warnings) std::cerr << "ceac export: warning: " << w << "\n";
      std::cout << "exported " << result.trials.size() << " trials (" << rows << " rows) to "
                << args->session_dir << "; " << result.not_exported.size()
                << " not exported (see export.json)" << std::endl;
      return 0;
    };
  });
}

}  // namespace ceac::cli
