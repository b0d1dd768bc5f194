// ceac simulate study --participants N --output DIR: simulated participants perform the paper's
// protocol with both arms; their sessions (in the export layout) and the validation table against
// the paper's Results (docs/simulation.md, "Simulated studies").
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "commands.hpp"
#include "sim/study.hpp"
#include "sim/validation.hpp"

namespace ceac::cli {

namespace {
struct StudyArgs {
  int participants = 12;
  int repetitions = 4;
  int rounds = 3;
  uint64_t seed = 1;
  std::string output;
};

// The population (docs/simulation.md): stature N(1.83 m, 0.07) within the paper's 1.70-1.96 m;
// per participant, one draw for both arms: its own pace for the instructed speeds (x N(1, 0.25)
// within 0.6-1.6), its reaching speed (x N(1, 0.10)), visuomotor delay N(120 ms, 15 ms), pen gain
// (x N(1, 0.10)), motor noise (12 % x N(1, 0.15)). The belief errors of ParticipantConfig come
// on top (sd 8 %).
struct Drawn {
  double stature_m, pace, reach, delay_s, pen_gain, noise;
};
Drawn draw(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Drawn d;
  d.stature_m = std::clamp(1.83 + 0.07 * n(rng), 1.70, 1.96);
  d.pace = std::clamp(1.0 + 0.25 * n(rng), 0.6, 1.6);
  d.reach = std::clamp(1.0 + 0.10 * n(rng), 0.7, 1.3);
  d.delay_s = std::clamp(0.12 + 0.015 * n(rng), 0.08, 0.16);
  d.pen_gain = std::clamp(1.0 + 0.10 * n(rng), 0.7, 1.3);
  d.noise = std::clamp(1.0 + 0.15 * n(rng), 0.6, 1.4);
  return d;
}

int run_study(const StudyArgs& a) {
  namespace fs = std::filesystem;
  const std::string src = CEAC_SOURCE_DIR;
  sim::ProtocolFiles files{src + "/experiment/paths/experimental_large.csv",
                           src + "/experiment/paths/experimental_small.csv",
                           src + "/experiment/layouts/reaching_main.csv"};
  std::mt19937_64 rng(a.seed);
  std::vector<std::string> dirs;
  const auto t0 = std::chrono::steady_clock::now();
  double simulated_s = 0;
  for (int i = 1; i <= a.participants; ++i) {
    const Drawn d = draw(rng);
    char id[16];
    std::snprintf(id, sizeof id, "SIM%02d", i);
    sim::ParticipantConfig c;
    c.stature_m = d.stature_m;
    c.seed = a.seed * 100 + static_cast<uint64_t>(i);
    c.user.reach_speed_m_s *= d.reach;
    c.user.delay_s = d.delay_s;
    c.user.pen_gain_per_s *= d.pen_gain;
    c.user.motor_noise_fraction *= d.noise;
    sim::SpeedTable speeds;
    speeds.slow_m_s *= d.pace;
    speeds.medium_m_s *= d.pace;
    speeds.fast_m_s *= d.pace;
    std::vector<sim::SessionTrial> trials;
    for (sim::ArmCondition arm : {sim::ArmCondition::kNatural, sim::ArmCondition::kProsthesis}) {
      c.arm = arm;
      auto t = sim::run_protocol(c, files, a.repetitions, a.rounds, speeds);
      for (auto& x : t) simulated_s += x.result.duration_s;
      trials.insert(trials.end(), std::make_move_iterator(t.begin()),
                    std::make_move_iterator(t.end()));
    }
    sim::SessionInfo info;
    info.session_id = std::string(id) + "-sim";
    info.participant = id;
    info.stature_m = d.stature_m;
    info.seed = c.seed;
    info.law_params = c.law_params;
    info.user_json = nlohmann::json{{"pace", d.pace},
                                    {"reach_speed_m_s", c.user.reach_speed_m_s},
                                    {"delay_s", d.delay_s},
                                    {"pen_gain_per_s", c.user.pen_gain_per_s},
                                    {"motor_noise_fraction", c.user.motor_noise_fraction}}
                         .dump();
    const std::string dir = (fs::path(a.output) / "sessions" / info.session_id).string();
    sim::write_session(dir, info, trials);
    dirs.push_back(dir);
    std::fprintf(stderr, "ceac simulate study: %s (%.2f m) done\n", id, d.stature_m);
  }
  const auto rows = sim::validate(dirs);
  const std::string csv = (fs::path(a.output) / "validation.csv").string();
  const std::string md = (fs::path(a.output) / "validation.md").string();
  sim::write_validation(csv, md, rows);
  int inside = 0, dir_ok = 0, dir_n = 0;
  for (const auto& r : rows) {
    inside += r.inside;
    if (r.direction_ok >= 0) dir_n++, dir_ok += r.direction_ok;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d participants, %zu sessions in %s/sessions; %.0f s simulated in %.1f s\n",
              a.participants, dirs.size(), a.output.c_str(), simulated_s, wall);
  std::printf(
      "validation: %d of %zu numbers inside the paper's mean +- 1 SD; %d of %d "
      "differences in the paper's direction (%s, %s)\n",
      inside, rows.size(), dir_ok, dir_n, csv.c_str(), md.c_str());
  return 0;
}
}  // namespace

void add_simulate_study(CLI::App* simulate, Run& run) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* cmd = simulate->add_subcommand(
      "study", "Simulated participants, both arms, the paper's protocol + validation table");
  cmd->add_option("--participants", a->participants, "Participants")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--repetitions", a->repetitions, "Drawing repetitions per condition")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  cmd->add_option("--rounds", a->rounds, "Reaching rounds per arm")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Random seed (same seed, same study)")->capture_default_str();
  cmd->add_option("--output", a->output, "Output directory")->required();
  cmd->callback([a, &run] { run = [a] { return run_study(*a); }; });
}

}  // namespace ceac::cli
