#include "replay/whatif.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "analysis/trial.hpp"
#include "control/control_loop.hpp"
#include "elbow/elbow_interface.hpp"
#include "report/report.hpp"
#include "sim/offline.hpp"
#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"

namespace ceac::whatif {

namespace fs = std::filesystem;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The extra column `name` as numbers; empty if the column is missing or any cell is empty.
std::vector<double> extra_column(const analysis::Trial& trial, const std::string& name) {
  const auto it = std::find(trial.extra_names.begin(), trial.extra_names.end(), name);
  if (it == trial.extra_names.end()) return {};
  const size_t k = static_cast<size_t>(it - trial.extra_names.begin());
  std::vector<double> out;
  out.reserve(trial.size());
  for (const auto& row : trial.extra_cells) {
    if (k >= row.size() || row[k].empty()) return {};
    out.push_back(std::strtod(row[k].c_str(), nullptr));
  }
  return out;
}

// The extra column `name` as text; empty if the column is missing or any cell is empty.
std::vector<std::string> extra_text(const analysis::Trial& trial, const std::string& name) {
  const auto it = std::find(trial.extra_names.begin(), trial.extra_names.end(), name);
  if (it == trial.extra_names.end()) return {};
  const size_t k = static_cast<size_t>(it - trial.extra_names.begin());
  std::vector<std::string> out;
  out.reserve(trial.size());
  for (const auto& row : trial.extra_cells) {
    if (k >= row.size() || row[k].empty()) return {};
    out.push_back(row[k]);
  }
  return out;
}

// Whether the recorded controller ran on a fresh input at a row (the export's
// controller_input_fresh): 1, or 0 where its loop had stopped (a stale input: tracker dropout,
// link cut, a state the recording lost; an invalid sample; an elbow fault: the loop halts and
// re-seeds on the next sample alike).
bool fresh_cell(const std::string& cell, size_t row) {
  if (cell == "1") return true;
  if (cell == "0") return false;
  throw std::runtime_error("controller_input_fresh '" + cell + "' at data row " +
                           std::to_string(row + 1) + " is neither 0 nor 1");
}

double rom(const std::vector<double>& v) {
  if (v.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}
double total(const std::vector<double>& v) {
  double s = 0;
  for (size_t i = 1; i < v.size(); ++i) s += std::fabs(v[i] - v[i - 1]);
  return s;
}

double stature_of(const std::string& session_dir) {
  std::ifstream in(fs::path(session_dir) / "session.json");
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_object() && j.contains("stature_m") && j["stature_m"].is_number()) {
    const double s = j["stature_m"].get<double>();
    if (s >= 1.40 && s <= 2.20) return s;
  }
  return 1.80;
}

std::string fmt(double v) {
  if (!std::isfinite(v)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.4f", v);
  return b;
}

// Closed loop: the trial's goal through the twin with the prosthesis on the new law.
void closed_loop(const report::TrialEntry& e, const Options& opt, double stature_m, size_t index,
                 TrialResult& r) {
  sim::ParticipantConfig c;
  c.stature_m = stature_m;
  c.arm = sim::ArmCondition::kProsthesis;
  c.law = opt.mode;
  c.law_params = opt.params;
  c.seed = opt.seed * 1000 + index;
  sim::SimulatedParticipant p(c);
  sim::TrialSpec spec;
  if (e.task == "drawing") {
    const auto speed = sim::parse_speed(e.speed);
    if (!speed) throw std::runtime_error("speed '" + e.speed + "' is not SLOW, MEDIUM or FAST");
    spec.path = tasks::load_path(e.path_file).points;
    spec.speed_m_s = sim::SpeedTable{}.of(*speed);
  } else {
    spec = sim::reaching_trial();  // the paper's layout unless the session names a file
  }
  const sim::TrialResult t = sim::run_trial(p, spec);
  r.closed_completed = t.completed;
  r.closed_completion_s = t.completed ? t.completion_time_s : kNaN;
  r.closed_precision_mm = e.task == "drawing" ? t.precision_mm : kNaN;
  std::vector<double> trunk, elbow;
  for (const auto& row : t.rows) {
    trunk.push_back(row.trunk_deg);
    elbow.push_back(row.elbow_deg);
  }
  r.closed_rom_trunk_deg = rom(trunk);
  r.closed_rom_elbow_deg = rom(elbow);
}
}  // namespace

std::vector<TrialResult> run(const std::string& session_dir, const Options& opt) {
  if (auto error = control::validate(opt.params)) throw std::invalid_argument(*error);
  const auto entries = report::read_session(session_dir);
  // Nothing to re-run is an error, not an empty table with exit 0.
  if (entries.empty())
    throw std::invalid_argument(session_dir + ": trials.csv lists no trial: nothing to re-run");
  const fs::path out(opt.out_dir);
  fs::create_directories(out / "trials");
  if (opt.figures) fs::create_directories(out / "figures");
  const double stature_m = stature_of(session_dir);
  const hw::ElbowLimits limits;
  std::vector<TrialResult> results;
  for (size_t i = 0; i < entries.size(); ++i) {
    const report::TrialEntry& e = entries[i];
    TrialResult r;
    r.trial_id = e.trial_id;
    r.arm = e.arm;
    r.task = e.task;
    r.size = e.size;
    r.speed = e.speed;
    r.recorded_completion_s = r.closed_completion_s = kNaN;
    r.recorded_precision_mm = r.closed_precision_mm = kNaN;
    r.closed_rom_trunk_deg = r.closed_rom_elbow_deg = kNaN;
    try {
      const analysis::Trial trial = analysis::load_trial(e.trial_file, 2);
      std::vector<double> phi = extra_column(trial, "phi_deg");
      r.trunk_source = "phi_deg";
      if (phi.empty()) {
        r.trunk_source = "trunk_deg";
        for (double v : trial.trunk_deg) phi.push_back(v - trial.trunk_deg.front());
      }
      // Input availability per row: the recorded controller's status, where the export wrote
      // it and the input is the controller's (phi_deg); else every row is fresh (exports before
      // the column, natural trials on motion capture: today's behaviour, said in dropout_model).
      std::vector<std::string> status;
      if (r.trunk_source == "phi_deg") status = extra_text(trial, "controller_input_fresh");
      r.dropout_model = status.empty() ? "none" : "recorded";
      // The service's own loop (control::ControlLoop): a stale input stops the
      // elbow at once and the next fresh sample re-seeds the law, so nothing jumps on resume.
      // Its limits are the service's (hw::ElbowLimits: E-TWO speed, soft ROM with braking).
      // max_dt_s is off: rows are motion-capture frames, not the controller's samples, and the
      // recorded status already says when the controller's input was lost.
      control::LoopConfig loop_config;
      hw::set_loop_limits(loop_config, limits);
      loop_config.max_dt_s = std::numeric_limits<double>::infinity();
      control::ControlLoop loop(control::TrunkController(opt.params, opt.mode), loop_config);
      // CEAC's reference is a filter that ran before the trial (placement, the previous trial):
      // where the session recorded it, the law starts from the recorded reference, not from the
      // trial's first sample, or the same law on the same input drifts from the recorded elbow
      // by the start's error (4-8 deg on the demo's recorded drawing trials). phi_ref0 stays the
      // tracker's calibration posture, phi's zero.
      const std::vector<double> recorded_ref = extra_column(trial, "phi_ref_deg");
      if (opt.mode == control::Mode::kCeac && r.trunk_source == "phi_deg" &&
          !recorded_ref.empty() && std::isfinite(recorded_ref.front())) {
        loop.controller().calibrate(0.0);
        loop.controller().reseed(recorded_ref.front());
      }
      std::vector<double> elbow(trial.size()), omega(trial.size(), 0.0);
      std::vector<bool> active(trial.size(), false), dropout(trial.size(), false);
      elbow[0] = trial.elbow_deg[0];
      size_t n_active = 0;
      for (size_t k = 0; k < trial.size(); ++k) {
        const double dt = k == 0 ? 0.0 : trial.t_s[k] - trial.t_s[k - 1];
        if (k > 0) elbow[k] = elbow[k - 1] - omega[k - 1] * dt;  // + omega = extension
        const bool fresh = status.empty() || fresh_cell(status[k], k);
        control::LoopInput in;
        in.elbow_flexion_deg = elbow[k];
        in.input_stale = !fresh;
        if (fresh) in.sample = control::TrunkSample{k, phi[k], trial.t_s[k], true, 0};
        const control::LoopDecision d = loop.step(in);
        omega[k] = d.command_deg_s;
        active[k] = d.law.outside_deadzone && omega[k] != 0.0;
        n_active += active[k];
        dropout[k] = !fresh;
        if (dropout[k]) {
          ++r.dropout_rows;
          r.dropout_s += dt;
        }
      }
      r.duration_s = trial.t_s.back() - trial.t_s.front();
      r.recorded_rom_elbow_deg = rom(trial.elbow_deg);
      r.recorded_total_elbow_deg = total(trial.elbow_deg);
      r.whatif_rom_elbow_deg = rom(elbow);
      r.whatif_total_elbow_deg = total(elbow);
      double sq = 0;
      for (size_t k = 0; k < trial.size(); ++k)
        sq += (elbow[k] - trial.elbow_deg[k]) * (elbow[k] - trial.elbow_deg[k]);
      r.rms_difference_deg = std::sqrt(sq / static_cast<double>(trial.size()));
      r.active_fraction = static_cast<double>(n_active) / static_cast<double>(trial.size());
      {
        std::ofstream csv(out / "trials" / (e.trial_id + ".csv"));
        csv << "t,phi_deg,recorded_elbow_deg,whatif_elbow_deg,whatif_omega_deg_s,whatif_active,"
               "dropout\n";
        for (size_t k = 0; k < trial.size(); ++k)
          csv << fmt(trial.t_s[k]) << ',' << fmt(phi[k]) << ',' << fmt(trial.elbow_deg[k]) << ','
              << fmt(elbow[k]) << ',' << fmt(omega[k]) << ',' << (active[k] ? 1 : 0) << ','
              << (dropout[k] ? 1 : 0) << '\n';
        if (!csv) throw std::runtime_error((out / "trials").string() + ": cannot write");
      }
      if (opt.figures) {
        report::Series rec{"recorded elbow", trial.t_s, trial.elbow_deg, 1};
        report::Series wi{std::string(control::to_string(opt.mode)) + " what-if elbow", trial.t_s,
                          elbow, 3};
        report::Series trunk{"trunk input (rel.)", trial.t_s, phi, 9};
        // Where the recorded controller had no fresh input the what-if elbow holds: shaded, so
        // a flat stretch of the what-if curve is not read as the law's deadzone.
        std::vector<report::Shading> shading;
        if (r.dropout_rows > 0)
          shading.push_back(
              {"grey: no fresh input (recorded)", report::spans_where(trial.t_s, dropout), 10});
        report::plot_xy((out / "figures" / e.trial_id).string(), report::FigureStyle{},
                        e.trial_id + ": " + control::to_string(opt.mode) + " on the recorded trunk",
                        "time (s)", "angle (deg)", {rec, wi, trunk}, false, shading);
      }
      if (opt.closed_loop) {
        if (e.task == "drawing") {
          const analysis::Path path = analysis::load_path(e.path_file);
          const analysis::Metrics m = analysis::analyze_drawing(trial, path, {});
          r.recorded_completion_s = m.completion_time_s;
          r.recorded_precision_mm = m.precision_mm;
        } else {
          r.recorded_completion_s = analysis::analyze_reaching(trial, {}).completion_time_s;
        }
        closed_loop(e, opt, stature_m, i, r);
      }
    } catch (const std::exception& ex) {
      r.error = ex.what();
    }
    results.push_back(r);
  }
  std::ofstream csv(out / "whatif.csv");
  csv << "trial_id,arm,task,size,speed,trunk_source,duration_s,recorded_rom_elbow_deg,"
         "recorded_total_elbow_deg,whatif_rom_elbow_deg,whatif_total_elbow_deg,"
         "rms_difference_deg,whatif_active_fraction,recorded_completion_s,closed_completion_s,"
         "recorded_precision_mm,closed_precision_mm,closed_rom_trunk_deg,closed_rom_elbow_deg,"
         "error,dropout_model,dropout_rows,dropout_s\n";
  for (const TrialResult& r : results)
    csv << r.trial_id << ',' << r.arm << ',' << r.task << ',' << r.size << ',' << r.speed << ','
        << r.trunk_source << ',' << fmt(r.duration_s) << ',' << fmt(r.recorded_rom_elbow_deg) << ','
        << fmt(r.recorded_total_elbow_deg) << ',' << fmt(r.whatif_rom_elbow_deg) << ','
        << fmt(r.whatif_total_elbow_deg) << ',' << fmt(r.rms_difference_deg) << ','
        << fmt(r.active_fraction) << ',' << fmt(r.recorded_completion_s) << ','
        << fmt(r.closed_completion_s) << ',' << fmt(r.recorded_precision_mm) << ','
        << fmt(r.closed_precision_mm) << ',' << fmt(r.closed_rom_trunk_deg) << ','
        << fmt(r.closed_rom_elbow_deg) << ",\"" << r.error << "\"," << r.dropout_model << ','
        << r.dropout_rows << ',' << fmt(r.dropout_s) << '\n';
  if (!csv) throw std::runtime_error((out / "whatif.csv").string() + ": cannot write");
  return results;
}

}  // namespace ceac::whatif
