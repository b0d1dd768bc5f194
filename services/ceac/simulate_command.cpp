// ceac simulate: the simulated participant, offline (docs/simulation.md).
//   ceac simulate line     [--arm natural|ccc|ceac|all] [--speed-cm-s V] [--format png,svg,pdf]
//                          --output DIR   (+ DIR/fig3_line_demonstration.<format>, the figure)
//   ceac simulate drawing  --arm A --path PATH.csv --speed SLOW|MEDIUM|FAST --output DIR
//   ceac simulate reaching --arm A [--layout LAYOUT.csv] --output DIR
//   ceac simulate block    --arm A [--path-large P] [--path-small P] [--layout L] --output DIR
// Each trial is written as DIR/<name>.csv in the analysis trial format; a JSON summary is printed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "analysis/trial.hpp"
#include "commands.hpp"
#include "report/report.hpp"
#include "sim/offline.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"
#include "util/cli_checks.hpp"

namespace ceac::cli {

namespace {
struct SimArgs {
  std::string arm = "ceac";
  double speed_cm_s = 8.0;
  std::string speed = "MEDIUM";
  std::string path;
  std::string path_large;
  std::string path_small;
  std::string layout;
  uint64_t seed = 1;
  double stature_m = 1.80;
  int rounds = 3;
  std::string output;
  std::string speeds;           ///< line: also Fig. 4, CEAC at these speeds (cm/s, a list)
  std::string formats = "png";  ///< line: the figure's formats
  double dpi = 300.0;           ///< line: the PNG's resolution
};

// Paths and layouts are read by the task library, as ceac-task reads them (same checks, same
// file:line:col errors).
std::vector<Eigen::Vector2d> load_path(const std::string& file) {
  return tasks::load_path(file).points;
}

std::vector<Eigen::Vector3d> load_layout(const std::string& file) {
  if (file.empty()) return sim::default_reaching_targets();
  std::vector<Eigen::Vector3d> out;
  for (const tasks::Target& t : tasks::load_layout(file).targets) out.push_back(t.centre_m());
  return out;
}

sim::ArmSetup arm_of(const std::string& text) {
  auto arm = sim::parse_arm(text);
  if (!arm) throw std::invalid_argument("--arm '" + text + "' is not natural, ccc or ceac");
  return *arm;
}

sim::ParticipantConfig config_of(const SimArgs& a, const sim::ArmSetup& arm) {
  sim::ParticipantConfig c;
  c.stature_m = a.stature_m;
  c.seed = a.seed;
  c.arm = arm.arm;
  c.law = arm.law;
  return c;
}

// Writes the trial as DIR/<name>.csv in the trial format; returns the file's path.
std::string save_trial(const SimArgs& a, const std::string& name, const sim::TrialResult& r) {
  std::filesystem::create_directories(a.output);
  std::string file = (std::filesystem::path(a.output) / (name + ".csv")).string();
  sim::write_trial_csv(file, r);
  return file;
}

using Json = nlohmann::ordered_json;

// Summaries print figures to the resolution that means something (e.g. 0.001 mm, 1 ms).
double rounded(double v, int decimals) {
  const double k = std::pow(10.0, decimals);
  return std::round(v * k) / k;
}

// The trial summary. A figure that does not apply to the task, or a completion time of a trial
// that did not complete, is null (not 0, which would read as a value).
Json trial_json(const std::string& name, const sim::TrialResult& r, bool drawing,
                const std::string& file) {
  Json j;
  j["trial"] = name;
  j["completed"] = r.completed;
  const Json null;
  j["completion_time_s"] = r.completed ? Json(rounded(r.completion_time_s, 3)) : null;
  j["duration_s"] = rounded(r.duration_s, 3);
  j["precision_mm"] = drawing ? Json(rounded(r.precision_mm, 3)) : null;
  j["max_error_mm"] = drawing ? Json(rounded(r.max_error_mm, 3)) : null;
  j["pen_down_fraction"] = drawing ? Json(rounded(r.pen_down_fraction, 3)) : null;
  j["targets_acquired"] = drawing ? null : Json(r.targets_acquired);
  j["elbow_active_fraction"] = rounded(r.elbow_active_fraction, 3);
  j["file"] = file;
  return j;
}

// The paper's Fig. 3 from the trial files just written: a column per arm in the paper's order
// (CCC, CEAC, natural arm), the 20 cm line with the same arm's line to B' in its path panel.
std::vector<std::string> write_line_figure(const SimArgs& a, const std::vector<std::string>& arms,
                                           const std::vector<std::string>& line_files,
                                           const std::vector<std::string>& extended_files) {
  report::FigureStyle style;
  style.formats = report::parse_formats(a.formats);
  style.dpi = a.dpi;
  std::vector<report::LineColumn> columns;
  for (const char* name : {"ccc", "ceac", "natural"})
    for (size_t i = 0; i < arms.size(); ++i) {
      if (arms[i] != name) continue;
      const bool natural = arms[i] == "natural";
      const std::string label = natural ? "natural arm" : arms[i] == "ccc" ? "CCC" : "CEAC";
      report::LineColumn c = report::line_column(label, analysis::load_trial(line_files[i], 0),
                                                 natural            ? 5
                                                 : arms[i] == "ccc" ? 9
                                                                    : 11);
      if (natural) c.motor_active.clear();  // no motor: no ribbon
      c.extended = report::line_column(label, analysis::load_trial(extended_files[i], 0), 1).line;
      columns.push_back(std::move(c));
    }
  char title[96];
  std::snprintf(title, sizeof title, "20 cm line at %g cm/s (simulated, seed %llu)", a.speed_cm_s,
                static_cast<unsigned long long>(a.seed));
  const std::string base = (std::filesystem::path(a.output) / "fig3_line_demonstration").string();
  report::plot_line_demonstration(base, style, title, columns, report::LineMarks{0.0, 0.20, 0.30});
  std::vector<std::string> files;
  for (const auto& f : style.formats) files.push_back(base + "." + f);
  return files;
}

// "1.5,3,30" -> speeds in cm/s, each in the range of --speed-cm-s.
std::vector<double> parse_speeds(const std::string& text) {
  std::vector<double> out;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !(v >= 0.1 && v <= 100.0))
      throw std::invalid_argument("--speeds: '" + item + "' is not a speed in 0.1..100 cm/s");
    out.push_back(v);
  }
  return out;
}

// The paper's Fig. 4: the CEAC user draws the 20 cm line at each speed with the same gains; a
// column per speed, each on its own time axis.
Json run_speeds(const SimArgs& a, const std::vector<double>& speeds) {
  const sim::ArmSetup ceac = arm_of("ceac");
  report::FigureStyle style;
  style.formats = report::parse_formats(a.formats);
  style.dpi = a.dpi;
  std::vector<report::LineColumn> columns;
  Json out = Json::array();
  for (double v : speeds) {
    sim::SimulatedParticipant p(config_of(a, ceac));
    const sim::TrialResult r = sim::run_trial(p, sim::line_trial(0.20, v / 100.0));
    char name[48], label[48];
    std::snprintf(name, sizeof name, "line_speed_%g", v);
    std::snprintf(label, sizeof label, "%g cm/s", v);
    const std::string file = save_trial(a, name, r);
    columns.push_back(report::line_column(label, analysis::load_trial(file, 0), 11));
    out.push_back({{"speed_cm_s", v},
                   {"completed", r.completed},
                   {"elbow_active_fraction", rounded(r.elbow_active_fraction, 3)},
                   {"file", file}});
  }
  char title[96];
  std::snprintf(title, sizeof title, "CEAC at %zu speeds (simulated, seed %llu)", speeds.size(),
                static_cast<unsigned long long>(a.seed));
  const std::string base = (std::filesystem::path(a.output) / "fig4_line_speeds").string();
  report::plot_line_demonstration(base, style, title, columns, report::LineMarks{0.0, 0.20, NAN},
                                  false);
  return out;
}

int run_line(const SimArgs& a) {
  std::vector<std::string> arms = {"natural", "ccc", "ceac"};
  if (a.arm != "all") {
    if (!sim::parse_arm(a.arm))  // the line's own word "all" belongs in its refusal
      throw std::invalid_argument("--arm '" + a.arm + "' is not natural, ccc, ceac or all");
    arms = {a.arm};
  }
  report::parse_formats(a.formats);  // refused before anything is simulated
  const std::vector<double> speeds = parse_speeds(a.speeds);
  // All three first, so that bad input is refused before anything is printed.
  std::vector<sim::LineMetrics> metrics;
  for (const std::string& name : arms) {
    const sim::ArmSetup arm = arm_of(name);
    metrics.push_back(sim::line_demo(config_of(a, arm), arm, a.speed_cm_s / 100.0));
  }
  Json summary{{"task", "line"},    {"length_m", 0.20},
               {"b_prime_m", 0.30}, {"speed_cm_s", a.speed_cm_s},
               {"seed", a.seed},    {"arms", Json::array()}};
  std::printf("%-8s %22s %20s %16s %9s %11s %14s\n", "arm", "trunk_min_rel_start", "trunk_at_B_rel",
              "overshoot_B_mm", "reach_m", "reached_B'", "elbow_active");
  std::vector<std::string> line_files, extended_files;
  for (size_t i = 0; i < arms.size(); ++i) {
    const sim::LineMetrics& m = metrics[i];
    const std::string f1 = save_trial(a, "line_" + arms[i], m.line);
    const std::string f2 = save_trial(a, "line_ext_" + arms[i], m.extended);
    line_files.push_back(f1);
    extended_files.push_back(f2);
    std::printf("%-8s %20.2f deg %16.2f deg %16.1f %9.3f %11s %14.2f\n", arms[i].c_str(),
                m.trunk_min_rel_start_deg, m.trunk_at_b_rel_start_deg, 1000 * m.overshoot_at_b_m,
                m.reach_m, m.reached_b_prime ? "yes" : "no", m.elbow_active_fraction);
    Json arm;
    arm["arm"] = arms[i];
    arm["trunk_min_rel_start_deg"] = rounded(m.trunk_min_rel_start_deg, 3);
    arm["trunk_at_b_rel_start_deg"] = rounded(m.trunk_at_b_rel_start_deg, 3);
    arm["overshoot_at_b_m"] = rounded(m.overshoot_at_b_m, 4);
    arm["reach_m"] = rounded(m.reach_m, 4);
    arm["reached_b_prime"] = m.reached_b_prime;
    arm["elbow_active_fraction"] = rounded(m.elbow_active_fraction, 3);
    arm["max_pen_lift_mm"] = rounded(m.max_pen_lift_mm, 2);
    arm["line_file"] = f1;
    arm["extended_file"] = f2;
    summary["arms"].push_back(arm);
  }
  summary["figure"] = write_line_figure(a, arms, line_files, extended_files);
  if (!speeds.empty()) {
    summary["speeds"] = run_speeds(a, speeds);
    summary["speeds_figure"] = Json::array();
    for (const auto& f : report::parse_formats(a.formats))
      summary["speeds_figure"].push_back(
          (std::filesystem::path(a.output) / ("fig4_line_speeds." + f)).string());
  }
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

sim::TrialSpec drawing_spec(const std::vector<Eigen::Vector2d>& path, sim::Speed speed) {
  sim::TrialSpec spec;
  spec.kind = sim::TaskKind::kDrawing;
  spec.path = path;
  spec.speed_m_s = sim::SpeedTable{}.of(speed);
  return spec;
}

sim::Speed speed_of(const std::string& text) {
  auto s = sim::parse_speed(text);
  if (!s) throw std::invalid_argument("--speed '" + text + "' is not SLOW, MEDIUM or FAST");
  return *s;
}

int run_block(const SimArgs& a) {
  const sim::ArmSetup arm = arm_of(a.arm);
  const std::string src = CEAC_SOURCE_DIR;
  const auto large = load_path(
      a.path_large.empty() ? src + "/experiment/paths/experimental_large.csv" : a.path_large);
  const auto small = load_path(
      a.path_small.empty() ? src + "/experiment/paths/experimental_small.csv" : a.path_small);
  const auto targets = load_layout(a.layout);
  const auto t0 = std::chrono::steady_clock::now();
  double simulated_s = 0;
  Json summary{{"task", "block"}, {"arm", a.arm}, {"seed", a.seed}, {"trials", Json::array()}};
  int n = 0;
  // The paper's fixed sequence: large path at the three speeds, then small; 4 repetitions each.
  for (int size = 0; size < 2; ++size)
    for (sim::Speed speed : {sim::Speed::kSlow, sim::Speed::kMedium, sim::Speed::kFast})
      for (int rep = 1; rep <= 4; ++rep) {
        sim::ParticipantConfig c = config_of(a, arm);
        c.seed = a.seed * 1000 + n;
        sim::SimulatedParticipant p(c);
        const auto r = sim::run_trial(p, drawing_spec(size == 0 ? large : small, speed));
        simulated_s += r.duration_s;
        const std::string name = std::string("drawing_") + (size == 0 ? "large_" : "small_") +
                                 sim::to_string(speed) + "_" + std::to_string(rep);
        summary["trials"].push_back(trial_json(name, r, true, save_trial(a, name, r)));
        ++n;
      }
  for (int round = 1; round <= a.rounds; ++round) {
    sim::ParticipantConfig c = config_of(a, arm);
    c.seed = a.seed * 1000 + n;
    sim::SimulatedParticipant p(c);
    const auto r = sim::run_trial(p, sim::reaching_trial(targets));
    simulated_s += r.duration_s;
    const std::string name = "reaching_" + std::to_string(round);
    summary["trials"].push_back(trial_json(name, r, false, save_trial(a, name, r)));
    ++n;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary["simulated_s"] = rounded(simulated_s, 3);
  summary["wall_s"] = rounded(wall, 3);
  summary["real_time_factor"] = rounded(wall > 0 ? simulated_s / wall : 0.0, 1);
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

void common_options(CLI::App* cmd, SimArgs& a, bool arm_all) {
  CLI::Option* arm = cmd->add_option(
      "--arm", a.arm,
      arm_all ? "natural | ccc | ceac | all (default: all)" : "natural | ccc | ceac");
  if (!arm_all) arm->capture_default_str();
  cmd->add_option("--seed", a.seed, "Random seed (same seed, same result)")
      ->check(util::seed_check())
      ->capture_default_str();
  cmd->add_option("--stature", a.stature_m, "Participant stature (m)")->capture_default_str();
  cmd->add_option("--output", a.output, "Output folder for the trial CSVs")->required();
}
}  // namespace

void add_simulate_command(CLI::App& app, Run& run) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulated participant, offline (docs/simulation.md)");
  cmd->require_subcommand(1);

  CLI::App* line =
      cmd->add_subcommand("line", "The 20 cm forward-and-back line: natural, CCC, CEAC");
  common_options(line, *a, true);
  line->add_option("--speed-cm-s", a->speed_cm_s, "Instructed speed (cm/s)")
      ->check(util::finite_in(0.1, 100.0))
      ->capture_default_str();
  line->add_option("--format", a->formats,
                   "Formats of the figure fig3_line_demonstration: png, svg, pdf (comma-separated)")
      ->capture_default_str();
  line->add_option("--speeds", a->speeds,
                   "Also the paper's Fig. 4 (fig4_line_speeds): CEAC at these speeds, cm/s, "
                   "comma-separated, e.g. 1.5,3,7.5,15,30");
  line->add_option("--dpi", a->dpi, "PNG resolution of the figure (dots per inch)")
      ->capture_default_str()
      ->check(util::finite_in(50.0, 1200.0));
  line->callback([a, line, &run] {
    if (line->count("--arm") == 0) a->arm = "all";  // the comparison is the point
    run = [a] { return run_line(*a); };
  });

  CLI::App* drawing = cmd->add_subcommand("drawing", "One drawing trial");
  common_options(drawing, *a, false);
  drawing->add_option("--path", a->path, "Path CSV x,y (m), first point = start")->required();
  drawing->add_option("--speed", a->speed, "SLOW | MEDIUM | FAST")->capture_default_str();
  drawing->callback([a, &run] {
    run = [a] {
      const sim::ArmSetup arm = arm_of(a->arm);
      sim::SimulatedParticipant p(config_of(*a, arm));
      const auto r = sim::run_trial(p, drawing_spec(load_path(a->path), speed_of(a->speed)));
      const std::string name = "drawing_" + a->arm + "_" + sim::to_string(speed_of(a->speed));
      std::printf("%s\n", trial_json(name, r, true, save_trial(*a, name, r)).dump().c_str());
      return r.completed ? 0 : 3;
    };
  });

  CLI::App* reaching = cmd->add_subcommand("reaching", "One nine-target reaching round");
  common_options(reaching, *a, false);
  reaching->add_option("--layout", a->layout, "Layout CSV target,x,y,depth_m (default: paper's)");
  reaching->callback([a, &run] {
    run = [a] {
      const sim::ArmSetup arm = arm_of(a->arm);
      sim::SimulatedParticipant p(config_of(*a, arm));
      const auto r = sim::run_trial(p, sim::reaching_trial(load_layout(a->layout)));
      const std::string name = "reaching_" + a->arm;
      std::printf("%s\n", trial_json(name, r, false, save_trial(*a, name, r)).dump().c_str());
      return r.completed ? 0 : 3;
    };
  });

  CLI::App* block =
      cmd->add_subcommand("block", "A participant's drawing block (24 trials) + reaching");
  common_options(block, *a, false);
  block->add_option("--path-large", a->path_large, "Large path CSV (default: experiment/paths)");
  block->add_option("--path-small", a->path_small, "Small path CSV (default: experiment/paths)");
  block->add_option("--layout", a->layout, "Reaching layout CSV (default: paper's)");
  block->add_option("--rounds", a->rounds, "Reaching rounds")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  block->callback([a, &run] { run = [a] { return run_block(*a); }; });
  add_simulate_study(cmd, run);
}

}  // namespace ceac::cli
