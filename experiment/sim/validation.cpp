#include "sim/validation.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "analysis/metrics.hpp"
#include "analysis/trial.hpp"
#include "report/report.hpp"

namespace ceac::sim {

const std::vector<PaperNumber>& paper_numbers() {
  // Fitted (`ceac simulate fit`, sim/fit.hpp; docs/simulation.md "Fitted vs held out"): the
  // natural arm's rows that its free parameters act on directly (cruise speeds and transport
  // speed: completion times; pen resolution: precision; elbow and trunk weights: the joints'
  // ROM and the drawing elbow's total movement), and the same elbow rows of the prosthesis arm
  // (the prosthesis plan's elbow weight acts on them: drawing FAST ROM and total, reaching ROM;
  // chosen before that fit). Held out: the other prosthesis rows (times, precision, trunk,
  // shape and smoothness: they test the controller and the release-catch model) and the
  // natural reaching totals, path-length ratio, SPARC and SJVI.
  static const std::vector<PaperNumber> numbers = {
      {"drawing", "large MEDIUM", "completion_time_s", "prosthesis", 26.62, 4.71, false},
      {"drawing", "large MEDIUM", "completion_time_s", "natural", 20.68, 6.36, true},
      {"drawing", "large FAST", "completion_time_s", "prosthesis", 13.64, 3.62, false},
      {"drawing", "large FAST", "completion_time_s", "natural", 9.45, 2.47, true},
      {"drawing", "small MEDIUM", "completion_time_s", "prosthesis", 18.40, 3.56, false},
      {"drawing", "small MEDIUM", "completion_time_s", "natural", 14.14, 4.11, true},
      {"drawing", "small FAST", "completion_time_s", "prosthesis", 9.86, 2.29, false},
      {"drawing", "small FAST", "completion_time_s", "natural", 6.69, 1.92, true},
      {"drawing", "large SLOW", "precision_mm", "prosthesis", 1.43, 0.44, false},
      {"drawing", "large SLOW", "precision_mm", "natural", 1.13, 0.15, true},
      {"drawing", "small SLOW", "precision_mm", "prosthesis", 1.54, 0.42, false},
      {"drawing", "small SLOW", "precision_mm", "natural", 1.17, 0.33, true},
      {"drawing", "large FAST", "rom_elbow_deg", "prosthesis", 42.5, 8.4, true},
      {"drawing", "large FAST", "rom_elbow_deg", "natural", 30.8, 8.5, true},
      {"drawing", "large FAST", "total_movement_elbow_deg", "prosthesis", 90.2, 15.1, true},
      {"drawing", "large FAST", "total_movement_elbow_deg", "natural", 109.2, 27.7, true},
      {"drawing", "small FAST", "rom_elbow_deg", "prosthesis", 22.2, 7.3, true},
      {"drawing", "small FAST", "rom_elbow_deg", "natural", 25.8, 7.6, true},
      {"drawing", "small FAST", "total_movement_elbow_deg", "prosthesis", 45.0, 13.5, true},
      {"drawing", "small FAST", "total_movement_elbow_deg", "natural", 90.6, 23.5, true},
      {"reaching", "", "completion_time_s", "prosthesis", 39.9, 5.4, false},
      {"reaching", "", "completion_time_s", "natural", 28.9, 2.2, true},
      {"reaching", "", "path_length_ratio", "prosthesis", 1.39, 0.10, false},
      {"reaching", "", "path_length_ratio", "natural", 1.27, 0.10, false},
      {"reaching", "", "sparc_paper", "prosthesis", -1200, 175, false},
      {"reaching", "", "sparc_paper", "natural", -865, 66, false},
      {"reaching", "", "rom_trunk_deg", "prosthesis", 28, 4.5, false},
      {"reaching", "", "rom_trunk_deg", "natural", 37, 10.7, true},
      {"reaching", "", "total_movement_trunk_deg", "prosthesis", 167, 20.5, false},
      {"reaching", "", "total_movement_trunk_deg", "natural", 129, 29.4, false},
      {"reaching", "", "rom_elbow_deg", "prosthesis", 66, 14.1, true},
      {"reaching", "", "rom_elbow_deg", "natural", 59, 8.2, true},
      {"reaching", "", "total_movement_elbow_deg", "prosthesis", 238, 64.8, false},
      {"reaching", "", "total_movement_elbow_deg", "natural", 371, 55.6, false},
      {"reaching", "", "sjvi", "prosthesis", 0.60, 0.05, false},
      {"reaching", "", "sjvi", "natural", 0.80, 0.04, false},
  };
  return numbers;
}

namespace {
double metric_of(const analysis::Metrics& m, const std::string& name) {
  if (name == "completion_time_s") return m.completion_time_s;
  if (name == "precision_mm") return m.precision_mm;
  if (name == "rom_elbow_deg") return m.rom_deg.elbow;
  if (name == "total_movement_elbow_deg") return m.total_movement_deg.elbow;
  if (name == "rom_trunk_deg") return m.rom_deg.trunk;
  if (name == "total_movement_trunk_deg") return m.total_movement_deg.trunk;
  if (name == "path_length_ratio") return m.path_length_ratio;
  if (name == "sparc_paper") return m.sparc_paper;
  if (name == "sjvi") return m.sjvi;
  throw std::logic_error("unknown metric " + name);
}
std::string key(const std::string& task, const std::string& cond, const std::string& metric,
                const std::string& arm) {
  return task + "|" + cond + "|" + metric + "|" + arm;
}
}  // namespace

std::vector<ValidationRow> validate(const std::vector<std::string>& session_dirs) {
  // participant -> key -> values over repetitions
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  const analysis::AnalysisConfig cfg;
  std::map<std::string, analysis::Path> paths;
  for (const std::string& dir : session_dirs)
    for (const report::TrialEntry& e : report::read_session(dir)) {
      const analysis::Trial trial = analysis::load_trial(e.trial_file, analysis::min_samples(cfg));
      analysis::Metrics m;
      if (e.task == "drawing") {
        if (!paths.count(e.path_file)) paths[e.path_file] = analysis::load_path(e.path_file);
        m = analysis::analyze_drawing(trial, paths[e.path_file], cfg);
      } else {
        m = analysis::analyze_reaching(trial, cfg);
      }
      const std::string cond = e.task == "drawing" ? e.size + " " + e.speed : "";
      for (const PaperNumber& p : paper_numbers())
        if (p.task == e.task && p.condition == cond && p.arm == e.arm) {
          const double v = metric_of(m, p.metric);
          if (std::isfinite(v))
            values[e.participant][key(p.task, p.condition, p.metric, p.arm)].push_back(v);
        }
    }
  std::vector<ValidationRow> rows;
  std::map<std::string, double> sim_mean;
  for (const PaperNumber& p : paper_numbers()) {
    ValidationRow r;
    r.paper = p;
    std::vector<double> per_participant;
    for (auto& [participant, by_key] : values) {
      const auto it = by_key.find(key(p.task, p.condition, p.metric, p.arm));
      if (it == by_key.end() || it->second.empty()) continue;
      double s = 0;
      for (double v : it->second) s += v;
      per_participant.push_back(s / static_cast<double>(it->second.size()));
    }
    r.n = static_cast<int>(per_participant.size());
    if (r.n > 0) {
      double s = 0;
      for (double v : per_participant) s += v;
      r.sim_mean = s / r.n;
      double q = 0;
      for (double v : per_participant) q += (v - r.sim_mean) * (v - r.sim_mean);
      r.sim_sd = r.n > 1 ? std::sqrt(q / (r.n - 1)) : 0.0;
      r.inside = std::fabs(r.sim_mean - p.mean) <= p.sd;
    } else {
      r.sim_mean = r.sim_sd = std::nan("");
    }
    sim_mean[key(p.task, p.condition, p.metric, p.arm)] = r.sim_mean;
    rows.push_back(r);
  }
  for (ValidationRow& r : rows) {
    if (r.paper.arm != "prosthesis") continue;
    const PaperNumber* natural = nullptr;
    for (const PaperNumber& p : paper_numbers())
      if (p.arm == "natural" && p.task == r.paper.task && p.condition == r.paper.condition &&
          p.metric == r.paper.metric)
        natural = &p;
    if (!natural) continue;
    const double sim_natural =
        sim_mean[key(r.paper.task, r.paper.condition, r.paper.metric, "natural")];
    const double paper_diff = r.paper.mean - natural->mean, sim_diff = r.sim_mean - sim_natural;
    // No simulated value on one side (a study without reaching rounds): no direction to judge.
    r.direction_ok = !std::isfinite(sim_diff) ? -1 : (paper_diff > 0) == (sim_diff > 0) ? 1 : 0;
  }
  return rows;
}

ValidationCounts count_validation(const std::vector<ValidationRow>& rows) {
  ValidationCounts c;
  for (const ValidationRow& r : rows) {
    if (r.direction_ok >= 0) ++c.directions, c.directions_ok += r.direction_ok;
    if (r.n == 0) continue;
    ++c.with_data;
    c.inside += r.inside;
    (r.paper.fitted ? c.fitted : c.held_out) += 1;
    (r.paper.fitted ? c.fitted_inside : c.held_out_inside) += r.inside;
  }
  return c;
}

void write_validation(const std::string& csv_file, const std::string& md_file,
                      const std::vector<ValidationRow>& rows) {
  std::ofstream csv(csv_file), md(md_file);
  if (!csv) throw std::runtime_error(csv_file + ": cannot write");
  if (!md) throw std::runtime_error(md_file + ": cannot write");
  csv << "task,condition,metric,arm,paper_mean,paper_sd,sim_mean,sim_sd,n,inside_paper_sd,"
         "direction_as_paper,fitted\n";
  const ValidationCounts c = count_validation(rows);
  md << "| task | condition | metric | arm | paper | simulated | inside | direction | set |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  // A number without a simulated value (n = 0: e.g. `--rounds 0` has no reaching trial) is
  // "n/a" and left out of the counts: it was "no", and counted against the twin.
  char line[512];
  for (const ValidationRow& r : rows) {
    const PaperNumber& p = r.paper;
    const bool known = r.n > 0;
    std::snprintf(line, sizeof line, "%s,%s,%s,%s,%g,%g,%.4g,%.4g,%d,%s,%s,%d\n", p.task.c_str(),
                  p.condition.c_str(), p.metric.c_str(), p.arm.c_str(), p.mean, p.sd, r.sim_mean,
                  r.sim_sd, r.n, !known ? "" : (r.inside ? "1" : "0"),
                  r.direction_ok < 0 ? "" : (r.direction_ok ? "1" : "0"), p.fitted ? 1 : 0);
    csv << line;
    std::snprintf(line, sizeof line,
                  "| %s | %s | %s | %s | %g ± %g | %.3g ± %.2g | %s | %s | %s |\n", p.task.c_str(),
                  p.condition.c_str(), p.metric.c_str(), p.arm.c_str(), p.mean, p.sd, r.sim_mean,
                  r.sim_sd, !known ? "n/a" : (r.inside ? "yes" : "no"),
                  r.direction_ok < 0 ? "" : (r.direction_ok ? "yes" : "**no**"),
                  p.fitted ? "fitted" : "held out");
    md << line;
  }
  std::snprintf(line, sizeof line,
                "\n%d of %d numbers inside the paper's mean ± 1 SD (fitted: %d of %d, held out: "
                "%d of %d); %d of %d prosthesis-natural differences in the paper's direction.\n",
                c.inside, c.with_data, c.fitted_inside, c.fitted, c.held_out_inside, c.held_out,
                c.directions_ok, c.directions);
  md << line;
  if (c.with_data < static_cast<int>(rows.size()))
    md << rows.size() - static_cast<size_t>(c.with_data)
       << " numbers have no simulated value (n/a: the study ran no trial they come from).\n";
  if (!csv || !md) throw std::runtime_error(csv_file + ": write failed");
}

}  // namespace ceac::sim
