// ceac simulate study --participants N --output DIR: simulated participants perform the paper's
// protocol with both arms; their sessions (in the export layout) and the validation table against
// the paper's Results (docs/simulation.md, "Simulated studies").
// ceac simulate fit --output DIR: the population's free parameters fitted on the table's fitted
// rows (docs/simulation.md, "Fitted vs held out").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "sim/fit.hpp"
#include "sim/study.hpp"
#include "sim/validation.hpp"
#include "util/cli_checks.hpp"

namespace ceac::cli {

namespace {
struct StudyArgs {
  int participants = 12;
  int repetitions = 4;
  int rounds = 3;
  uint64_t seed = 1;
  std::vector<std::string> set;  ///< name=value: a fitted centre changed (an ablation)
  std::string output;
};

// NAME=VALUE of one of sim::fit_parameters() into the population; throws naming the option.
// An ablation may go beyond the fit's bounds, but not to a value no participant can have: a
// negative SD ran as 0 while session.json recorded it, inf wrote NaN pens, "abc" said "stod".
void apply_setting(sim::Population& pop, const std::string& option, const std::string& kv) {
  const size_t eq = kv.find('=');
  const auto& all = sim::fit_parameters();
  const auto it = std::find_if(all.begin(), all.end(),
                               [&](const auto& p) { return p.name == kv.substr(0, eq); });
  if (eq == std::string::npos || it == all.end()) {
    std::string names;
    for (const auto& p : all) names += (names.empty() ? "" : ", ") + p.name;
    throw std::invalid_argument(option + " " + kv + ": not name=value of a fitted parameter (" +
                                names + ")");
  }
  const std::string text = kv.substr(eq + 1);
  // nan unsets the corrections' own weight (they then use the elbow's): the one nan allowed.
  const bool may_unset = it->name == "correction_elbow_weight";
  double value = 0.0;
  size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const double most = 10.0 * it->upper;
  char most_text[32];
  std::snprintf(most_text, sizeof most_text, "%g", most);
  const bool ok =
      used == text.size() && !text.empty() &&
      ((std::isnan(value) && may_unset) ||
       (std::isfinite(value) && (it->log_scale ? value > 0.0 : value >= 0.0) && value <= most));
  if (!ok)
    throw std::invalid_argument(option + " " + kv + ": " + it->name + " must be a number " +
                                (it->log_scale ? "> 0" : ">= 0") + " and at most " + most_text +
                                " (10 x the fit's upper bound)" +
                                (may_unset ? ", or nan to unset it" : ""));
  pop.*(it->field) = value;
}

sim::ProtocolFiles protocol_files() {
  const std::string src = CEAC_SOURCE_DIR;
  return {src + "/experiment/paths/experimental_large.csv",
          src + "/experiment/paths/experimental_small.csv",
          src + "/experiment/layouts/reaching_main.csv"};
}

// The population is sim::Population's defaults (experiment/sim/population.hpp): the fitted
// centres of `ceac simulate fit` and the a-priori spreads (docs/simulation.md "Population").
int run_study(const StudyArgs& a) {
  namespace fs = std::filesystem;
  sim::StudyOptions o;
  o.participants = a.participants;
  o.repetitions = a.repetitions;
  o.rounds = a.rounds;
  o.seed = a.seed;
  o.output = a.output;
  o.files = protocol_files();
  const auto t0 = std::chrono::steady_clock::now();
  sim::Population population;
  for (const std::string& kv : a.set) apply_setting(population, "--set", kv);
  const sim::StudyRun run = sim::run_study(population, o, [](const auto& d) {
    std::fprintf(stderr, "ceac simulate study: %s (%.2f m) done\n", d.id.c_str(),
                 d.config.stature_m);
  });
  const auto rows = sim::validate(run.session_dirs);
  const std::string csv = (fs::path(a.output) / "validation.csv").string();
  const std::string md = (fs::path(a.output) / "validation.md").string();
  sim::write_validation(csv, md, rows);
  const sim::ValidationCounts c = sim::count_validation(rows);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d participants, %zu sessions in %s/sessions; %.0f s simulated in %.1f s\n",
              a.participants, run.session_dirs.size(), a.output.c_str(), run.simulated_s, wall);
  std::printf(
      "validation: %d of %d numbers inside the paper's mean +- 1 SD (fitted: %d of %d, held "
      "out: %d of %d); %d of %d differences in the paper's direction (%s, %s)\n",
      c.inside, c.with_data, c.fitted_inside, c.fitted, c.held_out_inside, c.held_out,
      c.directions_ok, c.directions, csv.c_str(), md.c_str());
  if (c.with_data < static_cast<int>(rows.size()))
    std::printf(
        "%zu numbers have no simulated value (n/a: the study ran no trial they come from)\n",
        rows.size() - static_cast<size_t>(c.with_data));
  return 0;
}

struct FitArgs {
  int participants = 4;
  int repetitions = 1;
  int rounds = 1;
  uint64_t seed = 2;
  int max_evaluations = 60;
  double step = 0.15;
  std::vector<std::string> start;  ///< name=value: another start than the defaults
  std::vector<std::string> free;   ///< the parameters searched (empty: all)
  std::string output;
};

// `ceac simulate fit`: the population's free centres (sim::fit_parameters) searched by
// Nelder-Mead on the table's fitted rows; writes fit.json (start, fitted values, losses),
// fit_history.csv (every evaluation) and the fitted rows of the best population.
int run_fit(const FitArgs& a) {
  namespace fs = std::filesystem;
  fs::create_directories(a.output);
  sim::StudyOptions o;
  o.participants = a.participants;
  o.repetitions = a.repetitions;
  o.rounds = a.rounds;
  o.seed = a.seed;
  o.output = (fs::path(a.output) / "work").string();
  o.files = protocol_files();
  // --free: a subset of the parameters to search (the rest stay at their start values).
  std::vector<sim::FitParameter> params;
  for (const auto& p : sim::fit_parameters())
    if (a.free.empty() || std::find(a.free.begin(), a.free.end(), p.name) != a.free.end())
      params.push_back(p);
  for (const std::string& name : a.free)
    if (std::none_of(params.begin(), params.end(), [&](const auto& p) { return p.name == name; }))
      throw std::invalid_argument("--free " + name + ": not a fitted parameter");
  std::ofstream history(fs::path(a.output) / "fit_history.csv");
  if (!history) throw std::runtime_error(a.output + "/fit_history.csv: cannot write");
  history << "evaluation,loss";
  for (const auto& p : params) history << "," << p.name;
  history << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  int evaluation = 0;
  sim::NelderMeadOptions nm;
  nm.max_evaluations = a.max_evaluations;
  nm.initial_step = a.step;
  sim::Population start = sim::hand_set_population();
  std::string start_text;
  for (const std::string& kv : a.start) {
    apply_setting(start, "--start", kv);
    start_text += " --start " + kv;
  }
  const sim::FitResult fit = sim::fit_population(
      start, params,
      [&](const sim::Population& pop) { return sim::fit_loss(sim::fit_set_rows(pop, o)); }, nm,
      [&](const sim::FitEvaluation& e) {
        ++evaluation;
        history << evaluation << "," << e.loss;
        std::fprintf(stderr, "ceac simulate fit: %3d loss %8.3f", evaluation, e.loss);
        for (size_t i = 0; i < params.size(); ++i) {
          history << "," << e.values[i];
          std::fprintf(stderr, " %s=%.4g", params[i].name.c_str(), e.values[i]);
        }
        history << "\n" << std::flush;
        std::fprintf(stderr, "\n");
      });
  // The best population once more, for its rows.
  const auto rows = sim::fit_set_rows(fit.population, o);
  nlohmann::ordered_json out;
  out["command"] = "ceac simulate fit --participants " + std::to_string(a.participants) +
                   " --repetitions " + std::to_string(a.repetitions) + " --rounds " +
                   std::to_string(a.rounds) + " --seed " + std::to_string(a.seed) +
                   " --max-evaluations " + std::to_string(a.max_evaluations) + " --step " +
                   std::to_string(a.step) + start_text;
  for (const auto& p : params)
    out["command"] = out["command"].get<std::string>() + " --free " + p.name;
  out["loss"] = "sum over the fitted rows of ((sim mean - paper mean) / paper SD)^2";
  out["start_loss"] = fit.start_loss;
  out["fitted_loss"] = fit.loss;
  out["evaluations"] = fit.history.size();
  for (const auto& p : params)
    out["parameters"][p.name] = {{"start", start.*p.field},
                                 {"fitted", fit.population.*p.field},
                                 {"lower", p.lower},
                                 {"upper", p.upper}};
  for (const auto& r : rows)
    if (r.paper.fitted)
      out["fitted_rows"].push_back({{"task", r.paper.task},
                                    {"condition", r.paper.condition},
                                    {"metric", r.paper.metric},
                                    {"arm", r.paper.arm},
                                    {"paper_mean", r.paper.mean},
                                    {"paper_sd", r.paper.sd},
                                    {"sim_mean", r.sim_mean},
                                    {"sim_sd", r.sim_sd}});
  std::ofstream json(fs::path(a.output) / "fit.json");
  json << out.dump(2) << "\n";
  if (!json) throw std::runtime_error(a.output + "/fit.json: cannot write");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("fit: loss %.3f -> %.3f in %zu evaluations (%.0f s)\n", fit.start_loss, fit.loss,
              fit.history.size(), wall);
  for (const auto& p : params)
    std::printf("  %-18s %.4g -> %.4g\n", p.name.c_str(), start.*p.field, fit.population.*p.field);
  std::printf("(%s/fit.json, %s/fit_history.csv)\n", a.output.c_str(), a.output.c_str());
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
  cmd->add_option("--seed", a->seed, "Random seed (same seed, same study)")
      ->check(util::seed_check())
      ->capture_default_str();
  cmd->add_option("--set", a->set,
                  "name=value: change a fitted centre of the population (repeatable; ablations)");
  cmd->add_option("--output", a->output, "Output directory")->required();
  cmd->callback([a, &run] { run = [a] { return run_study(*a); }; });

  auto f = std::make_shared<FitArgs>();
  CLI::App* fit = simulate->add_subcommand(
      "fit", "Fit the population's parameters on the fitted rows of the validation table");
  fit->add_option("--participants", f->participants, "Participants per evaluation")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  fit->add_option("--repetitions", f->repetitions, "Drawing repetitions per condition")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  fit->add_option("--rounds", f->rounds, "Reaching rounds")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  fit->add_option("--seed", f->seed, "Seed of the fit's participants (not the study's)")
      ->check(util::seed_check())
      ->capture_default_str();
  fit->add_option("--max-evaluations", f->max_evaluations, "Nelder-Mead evaluations")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  fit->add_option("--step", f->step, "Initial simplex edge (share of each parameter's range)")
      ->check(util::finite_in(0.01, 0.5))
      ->capture_default_str();
  fit->add_option("--start", f->start, "name=value: start a parameter elsewhere (repeatable)");
  fit->add_option("--free", f->free, "Search only these parameters (repeatable; default all)");
  fit->add_option("--output", f->output, "Output directory")->required();
  fit->callback([f, &run] { run = [f] { return run_fit(*f); }; });
}

}  // namespace ceac::cli
