// ceac simulate: the simulated participant, offline (docs/simulation.md).
//   ceac simulate line     [--arm natural|ccc|ceac|all] [--speed-cm-s V] --output DIR
//   ceac simulate drawing  --arm A --path PATH.csv --speed SLOW|MEDIUM|FAST --output DIR
//   ceac simulate reaching --arm A [--layout LAYOUT.csv] --output DIR
//   ceac simulate block    --arm A [--path-large P] [--path-small P] [--layout L] --output DIR
// Each trial is written as DIR/<name>.csv in the analysis trial format; a JSON summary is printed.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "sim/offline.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"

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

std::string out_file(const SimArgs& a, const std::string& name) {
  std::filesystem::create_directories(a.output);
  return (std::filesystem::path(a.output) / (name + ".csv")).string();
}

std::string trial_json(const std::string& name, const sim::TrialResult& r,
                       const std::string& file) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"trial\": \"%s\", \"completed\": %s, \"completion_time_s\": %.3f, "
                "\"duration_s\": %.3f, \"precision_mm\": %.3f, \"max_error_mm\": %.3f, "
                "\"pen_down_fraction\": %.3f, \"targets_acquired\": %d, "
                "\"elbow_active_fraction\": %.3f, \"file\": \"%s\"}",
                name.c_str(), r.completed ? "true" : "false", r.completion_time_s, r.duration_s,
                r.precision_mm, r.max_error_mm, r.pen_down_fraction, r.targets_acquired,
                r.elbow_active_fraction, file.c_str());
  return buf;
}

int run_line(const SimArgs& a) {
  std::vector<std::string> arms = {"natural", "ccc", "ceac"};
  if (a.arm != "all") arms = {a.arm};
  std::ostringstream json;
  json << "{\"task\": \"line\", \"length_m\": 0.20, \"b_prime_m\": 0.30, \"speed_cm_s\": "
       << a.speed_cm_s << ", \"seed\": " << a.seed << ", \"arms\": [";
  std::printf("%-8s %22s %20s %16s %9s %11s %14s\n", "arm", "trunk_min_rel_start", "trunk_at_B_rel",
              "overshoot_B_mm", "reach_m", "reached_B'", "elbow_active");
  for (size_t i = 0; i < arms.size(); ++i) {
    const sim::ArmSetup arm = arm_of(arms[i]);
    const sim::LineMetrics m = sim::line_demo(config_of(a, arm), arm, a.speed_cm_s / 100.0);
    const std::string f1 = out_file(a, "line_" + arms[i]), f2 = out_file(a, "line_ext_" + arms[i]);
    sim::write_trial_csv(f1, m.line);
    sim::write_trial_csv(f2, m.extended);
    std::printf("%-8s %20.2f deg %16.2f deg %16.1f %9.3f %11s %14.2f\n", arms[i].c_str(),
                m.trunk_min_rel_start_deg, m.trunk_at_b_rel_start_deg, 1000 * m.overshoot_at_b_m,
                m.reach_m, m.reached_b_prime ? "yes" : "no", m.elbow_active_fraction);
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "{\"arm\": \"%s\", \"trunk_min_rel_start_deg\": %.3f, "
                  "\"trunk_at_b_rel_start_deg\": %.3f, \"overshoot_at_b_m\": %.4f, "
                  "\"reach_m\": %.4f, \"reached_b_prime\": %s, \"elbow_active_fraction\": %.3f, "
                  "\"max_pen_lift_mm\": %.2f, \"line_file\": \"%s\", \"extended_file\": \"%s\"}",
                  arms[i].c_str(), m.trunk_min_rel_start_deg, m.trunk_at_b_rel_start_deg,
                  m.overshoot_at_b_m, m.reach_m, m.reached_b_prime ? "true" : "false",
                  m.elbow_active_fraction, m.max_pen_lift_mm, f1.c_str(), f2.c_str());
    json << (i ? ", " : "") << buf;
  }
  json << "]}";
  std::printf("%s\n", json.str().c_str());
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
  std::ostringstream json;
  json << "{\"task\": \"block\", \"arm\": \"" << a.arm << "\", \"seed\": " << a.seed
       << ", \"trials\": [";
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
        const std::string f = out_file(a, name);
        sim::write_trial_csv(f, r);
        json << (n++ ? ", " : "") << trial_json(name, r, f);
      }
  for (int round = 1; round <= a.rounds; ++round) {
    sim::ParticipantConfig c = config_of(a, arm);
    c.seed = a.seed * 1000 + n;
    sim::SimulatedParticipant p(c);
    const auto r = sim::run_trial(p, sim::reaching_trial(targets));
    simulated_s += r.duration_s;
    const std::string name = "reaching_" + std::to_string(round);
    const std::string f = out_file(a, name);
    sim::write_trial_csv(f, r);
    json << (n++ ? ", " : "") << trial_json(name, r, f);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json << "], \"simulated_s\": " << simulated_s << ", \"wall_s\": " << wall
       << ", \"real_time_factor\": " << (wall > 0 ? simulated_s / wall : 0) << "}";
  std::printf("%s\n", json.str().c_str());
  return 0;
}

void common_options(CLI::App* cmd, SimArgs& a, bool arm_all) {
  cmd->add_option("--arm", a.arm, arm_all ? "natural | ccc | ceac | all" : "natural | ccc | ceac")
      ->capture_default_str();
  cmd->add_option("--seed", a.seed, "Random seed (same seed, same result)")->capture_default_str();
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
  line->add_option("--speed-cm-s", a->speed_cm_s, "Instructed speed (cm/s)")->capture_default_str();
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
      const std::string f = out_file(*a, name);
      sim::write_trial_csv(f, r);
      std::printf("%s\n", trial_json(name, r, f).c_str());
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
      const std::string f = out_file(*a, name);
      sim::write_trial_csv(f, r);
      std::printf("%s\n", trial_json(name, r, f).c_str());
      return r.completed ? 0 : 3;
    };
  });

  CLI::App* block =
      cmd->add_subcommand("block", "A participant's drawing block (24 trials) + reaching");
  common_options(block, *a, false);
  block->add_option("--path-large", a->path_large, "Large path CSV (default: experiment/paths)");
  block->add_option("--path-small", a->path_small, "Small path CSV (default: experiment/paths)");
  block->add_option("--layout", a->layout, "Reaching layout CSV (default: paper's)");
  block->add_option("--rounds", a->rounds, "Reaching rounds")->capture_default_str();
  block->callback([a, &run] { run = [a] { return run_block(*a); }; });
}

}  // namespace ceac::cli
