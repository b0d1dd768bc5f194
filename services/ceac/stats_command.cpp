// ceac stats: natural vs prosthesis per condition (3-SD exclusion, Welch t-test, stars).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "analysis/stats.hpp"
#include "commands.hpp"

namespace ceac::cli {

namespace {
struct StatsArgs {
  std::string metrics;
  std::string metric;
  std::string group;
  std::string by;
  bool json = false;
  bool per_participant = false;
  std::string participant = "participant";
};
}  // namespace

void add_stats_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<StatsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "stats", "Welch t-tests between the two values of --group, per combination of --by");
  cmd->add_option("METRICS", args->metrics, "Metrics CSV, one row per trial")->required();
  cmd->add_option("--metric", args->metric, "Column holding the values")->required();
  cmd->add_option("--group", args->group, "Column with the two groups (e.g. arm)")->required();
  cmd->add_option("--by", args->by, "Condition columns, comma-separated (e.g. size,speed)");
  cmd->add_flag("--json", args->json, "Print a JSON array instead of a table");
  cmd->add_flag("--per-participant", args->per_participant,
                "Average repetitions within each participant first; paired test where every "
                "participant has both groups (n = participants)");
  cmd->add_option("--participant-column", args->participant,
                  "Column naming the participant (with --per-participant)")
      ->capture_default_str();
  cmd->callback([args, &run] {
    run = [args]() -> int {
      analysis::StatsRequest req;
      req.metric = args->metric;
      req.group = args->group;
      std::stringstream by(args->by);
      std::string col;
      while (std::getline(by, col, ','))
        if (!col.empty()) {
          // The group inside a condition leaves one group per cell ("n/a" everywhere); a column
          // twice only repeats itself: both were accepted and printed as results.
          if (col == req.group)
            throw std::invalid_argument("--by " + col + ": it is the --group column");
          if (std::find(req.by.begin(), req.by.end(), col) != req.by.end())
            throw std::invalid_argument("--by " + col + ": listed twice");
          req.by.push_back(col);
        }
      const auto table = util::read_csv(args->metrics);
      const auto rows = args->per_participant ? analysis::compare_groups_per_participant(
                                                    table, req, args->participant)
                                              : analysis::compare_groups(table, req);
      const std::string out = args->json ? analysis::comparisons_json(rows, req) + "\n"
                                         : analysis::comparisons_table(rows, req);
      std::fputs(out.c_str(), stdout);
      return 0;
    };
  });
}

}  // namespace ceac::cli
