// ceac tune [--zeta L --fc L --gain L] [--seeds N] [--path P --speed S] [--no-reaching] --output
// DIR: the CEAC gains searched over the digital twin; Pareto fronts with the paper's gains marked.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "report/report.hpp"
#include "sim/tune.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"

namespace ceac::cli {

namespace {
struct TuneArgs {
  sim::TuneOptions options;
  std::string path, speed = "MEDIUM", layout, output;
  bool no_reaching = false, no_figures = false;
};

int run_tune(TuneArgs a) {
  namespace fs = std::filesystem;
  const std::string src = CEAC_SOURCE_DIR;
  a.options.drawing_path =
      tasks::load_path(a.path.empty() ? src + "/experiment/paths/experimental_small.csv" : a.path)
          .points;
  const auto speed = sim::parse_speed(a.speed);
  if (!speed) throw std::invalid_argument("--speed '" + a.speed + "' is not SLOW, MEDIUM or FAST");
  a.options.drawing_speed_m_s = sim::SpeedTable{}.of(*speed);
  if (!a.no_reaching)
    for (const tasks::Target& t :
         tasks::load_layout(a.layout.empty() ? src + "/experiment/layouts/reaching_main.csv"
                                             : a.layout)
             .targets)
      a.options.reaching_targets.push_back(t.centre_m());
  // A value given twice is one candidate, not two rows that both sit on the front.
  for (std::vector<double>* values :
       {&a.options.zeta_deg, &a.options.cutoff_hz, &a.options.gain_per_s}) {
    std::vector<double> unique;
    for (const double v : *values)
      if (std::find(unique.begin(), unique.end(), v) == unique.end()) unique.push_back(v);
    *values = std::move(unique);
  }
  const auto c = sim::tune(a.options);
  fs::create_directories(a.output);
  std::ofstream csv(fs::path(a.output) / "tune.csv");
  csv << "zeta_deg,cutoff_hz,gain_per_s,paper,drawing_completion_s,drawing_precision_mm,"
         "drawing_trunk_rom_deg,reaching_completion_s,reaching_trunk_rom_deg,incomplete,"
         "pareto_drawing,pareto_reaching\n";
  std::printf("%6s %6s %6s %5s %9s %8s %9s %9s %9s %4s %s\n", "zeta", "f_c", "gain", "paper",
              "draw_ct_s", "prec_mm", "trunk_deg", "reach_ct", "trunk_deg", "inc", "pareto");
  // --no-reaching: the reaching columns are empty (CSV) or "-", not 0.000, which read as a
  // measured zero.
  const bool reaching = !a.no_reaching;
  auto value = [](bool known, const char* format, double v) {
    char text[32] = "";
    if (known) std::snprintf(text, sizeof text, format, v);
    return std::string(text);
  };
  for (const auto& x : c) {
    char line[512];
    std::snprintf(line, sizeof line, "%g,%g,%g,%d,%.3f,%.3f,%.2f,%s,%s,%d,%d,%d\n",
                  x.params.deadzone_deg, x.params.cutoff_hz, x.params.gain_per_s, x.paper ? 1 : 0,
                  x.drawing_completion_s, x.drawing_precision_mm, x.drawing_trunk_rom_deg,
                  value(reaching, "%.3f", x.reaching_completion_s).c_str(),
                  value(reaching, "%.2f", x.reaching_trunk_rom_deg).c_str(), x.incomplete,
                  x.pareto_drawing ? 1 : 0, x.pareto_reaching ? 1 : 0);
    csv << line;
    std::printf("%6g %6g %6g %5s %9.2f %8.2f %9.1f %9s %9s %4d %s%s\n", x.params.deadzone_deg,
                x.params.cutoff_hz, x.params.gain_per_s, x.paper ? "*" : "", x.drawing_completion_s,
                x.drawing_precision_mm, x.drawing_trunk_rom_deg,
                reaching ? value(true, "%.2f", x.reaching_completion_s).c_str() : "-",
                reaching ? value(true, "%.1f", x.reaching_trunk_rom_deg).c_str() : "-",
                x.incomplete, x.pareto_drawing ? "drawing " : "",
                x.pareto_reaching ? "reaching" : "");
  }
  if (!csv) throw std::runtime_error(a.output + "/tune.csv: cannot write");
  if (!a.no_figures) {
    // Drawing: completion time against precision; the front and the paper's gains marked.
    // PLplot symbols: 4 circle, 5 cross.
    report::Series all{"candidates", {}, {}, 15, 4}, front{"Pareto front", {}, {}, 3, 4},
        paper{"paper's gains (x)", {}, {}, 1, 5};
    report::Series rall{"candidates", {}, {}, 15, 4}, rfront{"Pareto front", {}, {}, 3, 4},
        rpaper{"paper's gains (x)", {}, {}, 1, 5};
    for (const auto& x : c) {
      auto& s = x.paper ? paper : x.pareto_drawing ? front : all;
      s.x.push_back(x.drawing_completion_s);
      s.y.push_back(x.drawing_precision_mm);
      auto& r = x.paper ? rpaper : x.pareto_reaching ? rfront : rall;
      r.x.push_back(x.reaching_completion_s);
      r.y.push_back(x.reaching_trunk_rom_deg);
    }
    report::plot_xy((fs::path(a.output) / "pareto_drawing").string(), report::FigureStyle{},
                    "CEAC gains over the twin: drawing", "completion time (s)", "precision (mm)",
                    {all, front, paper}, false);
    if (!a.no_reaching)
      report::plot_xy((fs::path(a.output) / "pareto_reaching").string(), report::FigureStyle{},
                      "CEAC gains over the twin: reaching", "completion time (s)",
                      "trunk ROM (deg)", {rall, rfront, rpaper}, false);
  }
  std::printf("%zu candidates; table %s/tune.csv\n", c.size(), a.output.c_str());
  return 0;
}
}  // namespace

void add_tune_command(CLI::App& app, Run& run) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tune", "Search the CEAC gains over the digital twin: Pareto fronts (docs/simulation.md)");
  cmd->add_option("--zeta", a->options.zeta_deg, "Deadzones to try (deg)")
      ->delimiter(',')
      ->check(zeta_deg_check())
      ->capture_default_str();
  cmd->add_option("--fc", a->options.cutoff_hz, "Cut-offs to try (Hz)")
      ->delimiter(',')
      ->check(cutoff_hz_check())
      ->capture_default_str();
  cmd->add_option("--gain", a->options.gain_per_s, "Gains to try (1/s)")
      ->delimiter(',')
      ->check(gain_per_s_check())
      ->capture_default_str();
  cmd->add_option("--seeds", a->options.seeds, "Simulated participants per candidate")
      ->check(CLI::Range(1, 50))
      ->capture_default_str();
  cmd->add_option("--path", a->path, "Drawing path (default: experimental_small)");
  cmd->add_option("--speed", a->speed, "Drawing speed SLOW | MEDIUM | FAST")->capture_default_str();
  cmd->add_option("--layout", a->layout, "Reaching layout (default: reaching_main)");
  cmd->add_flag("--no-reaching", a->no_reaching, "Drawing only");
  cmd->add_flag("--no-figures", a->no_figures, "Only tune.csv");
  cmd->add_option("--output", a->output, "Output directory")->required();
  cmd->callback([a, &run] { run = [a] { return run_tune(*a); }; });
}

}  // namespace ceac::cli
