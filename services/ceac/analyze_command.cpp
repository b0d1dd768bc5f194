// ceac analyze: the paper's metrics of one trial, as one JSON object on stdout.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "analysis/metrics.hpp"
#include "commands.hpp"

namespace ceac::cli {

namespace {
struct AnalyzeArgs {
  std::string task;
  std::string path;
  std::string filtered_out;
  std::string trial;
};
}  // namespace

void add_analyze_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Metrics of one trial (completion time, precision, SPARC, PLR, SJVI, ROM) as JSON");
  cmd->add_option("--task", args->task, "Task of the trial")
      ->check(CLI::IsMember({"drawing", "reaching"}))
      ->required();
  cmd->add_option("--path", args->path, "Drawing path CSV x,y (m); required for --task drawing");
  cmd->add_option("--filtered-out", args->filtered_out,
                  "Write the zero-lag filtered trial here (same format)");
  cmd->add_option("TRIAL", args->trial, "Trial CSV (t,pen_x,pen_y,pen_z,...,target)")->required();
  cmd->callback([args, &run] {
    run = [args]() -> int {
      const analysis::AnalysisConfig cfg;
      if (args->task == "drawing" && args->path.empty())
        throw std::invalid_argument("--task drawing needs --path PATH.csv");
      // The filtered trial written over the raw one (or over the path) would lose the recording.
      std::error_code ec;
      for (const std::string* input : {&args->trial, &args->path})
        if (!args->filtered_out.empty() && !input->empty() &&
            std::filesystem::equivalent(args->filtered_out, *input, ec))
          throw std::invalid_argument("--filtered-out " + args->filtered_out + " is the input " +
                                      *input + ": it would be overwritten; give another file");
      const auto trial = analysis::load_trial(args->trial, analysis::min_samples(cfg));
      analysis::Trial filtered;
      analysis::Metrics m;
      if (args->task == "drawing")
        m = analysis::analyze_drawing(trial, analysis::load_path(args->path), cfg, &filtered);
      else
        m = analysis::analyze_reaching(trial, cfg, &filtered);
      if (!args->filtered_out.empty()) analysis::write_trial(args->filtered_out, filtered);
      for (const auto& w : m.warnings)
        std::fprintf(stderr, "ceac analyze: warning: %s: %s\n", args->trial.c_str(), w.c_str());
      std::printf("%s\n", analysis::to_json(m).c_str());
      return 0;
    };
  });
}

}  // namespace ceac::cli
