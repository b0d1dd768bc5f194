// ceac report: exported sessions -> metrics.csv, stats.json, PLplot figures, index.html.
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "report/report.hpp"
#include "util/cli_checks.hpp"

namespace ceac::cli {

namespace {
struct ReportArgs {
  std::vector<std::string> sessions;
  std::string out = "report";
  bool no_figures = false;
  std::string formats = "png";
  report::FigureStyle style;
};

/// "\r[#########-----------]  12/54 label" on stderr; a plain line per step if not a terminal.
void progress_bar(size_t done, size_t total, const std::string& label) {
  const int width = 30;
  const int filled = total ? static_cast<int>(width * done / total) : width;
  const bool tty = isatty(fileno(stderr));
  std::fprintf(stderr, "%s[%.*s%.*s] %zu/%zu %-40.40s%s", tty ? "\r" : "", filled,
               "##############################", width - filled, "------------------------------",
               done, total, label.c_str(), tty && done < total ? "" : "\n");
  std::fflush(stderr);
}
}  // namespace

void add_report_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Metrics, statistics and figures of exported sessions, as one HTML page");
  cmd->add_option("SESSION", args->sessions, "Exported session directories")->required();
  cmd->add_option("--out", args->out, "Output directory")->capture_default_str();
  cmd->add_flag("--no-figures", args->no_figures, "Only metrics.csv and stats.json");
  cmd->add_option("--format", args->formats, "Figure formats, comma-separated: png, svg, pdf")
      ->capture_default_str();
  cmd->add_option("--column-mm", args->style.column_mm,
                  "Figure width: one journal column (mm); composite grids are two columns")
      ->capture_default_str()
      ->check(util::finite_in(30.0, 400.0));
  cmd->add_option("--dpi", args->style.dpi, "PNG resolution (dots per inch)")
      ->capture_default_str()
      ->check(util::finite_in(50.0, 1200.0));
  cmd->add_option("--font-pt", args->style.font_pt, "Text size as printed (pt)")
      ->capture_default_str()
      ->check(util::finite_in(4.0, 24.0));
  cmd->callback([args, &run] {
    run = [args]() -> int {
      report::ReportOptions options;
      options.out_dir = args->out;
      options.figures = !args->no_figures;
      options.style = args->style;
      options.style.formats = report::parse_formats(args->formats);
      const size_t failed = report::make_report(args->sessions, options, progress_bar);
      std::printf("%s/index.html\n", args->out.c_str());
      if (failed)
        std::fprintf(stderr, "ceac report: %zu trial(s) could not be analysed (see the page)\n",
                     failed);
      return failed ? 3 : 0;
    };
  });
}

}  // namespace ceac::cli
