// ceac whatif SESSION_DIR --controller ceac|ccc [--zeta --fc --gain] [--closed-loop] --output DIR:
// another law on an exported session's recorded trunk motion (docs/simulation.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "replay/whatif.hpp"
#include "util/cli_checks.hpp"

namespace ceac::cli {

namespace {
struct WhatIfArgs {
  std::string session_dir, controller = "ceac", output;
  control::Parameters params;
  bool closed_loop = false, no_figures = false;
  uint64_t seed = 1;
};

int run_whatif(const WhatIfArgs& a) {
  whatif::Options o;
  o.mode = *control::parse_mode(a.controller);
  o.params = a.params;
  o.closed_loop = a.closed_loop;
  o.seed = a.seed;
  o.figures = !a.no_figures;
  o.out_dir =
      a.output.empty() ? (std::filesystem::path(a.session_dir) / "whatif").string() : a.output;
  // Into the session itself, the what-if's trials/<id>.csv would replace the exported trials.
  std::error_code ec;
  if (std::filesystem::equivalent(o.out_dir, a.session_dir, ec))
    throw std::invalid_argument("--output " + o.out_dir + " is the session directory " +
                                a.session_dir +
                                ": its trials/ would be overwritten; give another directory "
                                "(default: SESSION_DIR/whatif)");
  const auto results = whatif::run(a.session_dir, o);
  std::printf("what-if %s (zeta %.2f deg, f_c %.3f Hz, lambda %.2f 1/s) on %s: %zu trials\n",
              a.controller.c_str(), a.params.deadzone_deg, a.params.cutoff_hz, a.params.gain_per_s,
              a.session_dir.c_str(), results.size());
  std::printf("%-34s %-10s %-8s %9s %9s %9s %9s %8s %9s", "trial", "arm", "task", "rec_ROM",
              "wi_ROM", "rec_tot", "wi_tot", "rms_deg", "dropout_s");
  if (a.closed_loop) std::printf(" %9s %9s %9s %9s", "rec_ct_s", "twin_ct_s", "rec_mm", "twin_mm");
  std::printf("\n");
  size_t failed = 0, unmodelled = 0;
  for (const auto& r : results) {
    if (!r.error.empty()) {
      ++failed;
      std::printf("%-34s error: %s\n", r.trial_id.c_str(), r.error.c_str());
      continue;
    }
    std::printf("%-34s %-10s %-8s %9.1f %9.1f %9.1f %9.1f %8.1f", r.trial_id.c_str(), r.arm.c_str(),
                r.task.c_str(), r.recorded_rom_elbow_deg, r.whatif_rom_elbow_deg,
                r.recorded_total_elbow_deg, r.whatif_total_elbow_deg, r.rms_difference_deg);
    // "none": no recorded input status (an export before controller_input_fresh), not "no dropout".
    if (r.dropout_model == "recorded")
      std::printf(" %9.2f", r.dropout_s);
    else
      std::printf(" %9s", "none");
    unmodelled += r.trunk_source == "phi_deg" && r.dropout_model != "recorded";
    if (a.closed_loop)
      std::printf(" %9.2f %9.2f %9.2f %9.2f", r.recorded_completion_s, r.closed_completion_s,
                  r.recorded_precision_mm, r.closed_precision_mm);
    std::printf("\n");
  }
  if (unmodelled)
    std::printf(
        "note: %zu trial(s) on the controller's input without its recorded status "
        "(controller_input_fresh, an older export): input dropouts not modelled (dropout_model "
        "none)\n",
        unmodelled);
  std::printf("table: %s/whatif.csv; per trial: %s/trials/, figures: %s/figures/\n",
              o.out_dir.c_str(), o.out_dir.c_str(), o.out_dir.c_str());
  return failed ? 2 : 0;
}
}  // namespace

void add_whatif_command(CLI::App& app, Run& run) {
  auto a = std::make_shared<WhatIfArgs>();
  CLI::App* cmd = app.add_subcommand(
      "whatif", "Another control law on an exported session's recorded trunk (docs/simulation.md)");
  cmd->add_option("SESSION_DIR", a->session_dir, "Exported session (trials.csv, trials/)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--controller", a->controller, "ceac | ccc")
      ->check(CLI::IsMember({"ceac", "ccc"}))
      ->capture_default_str();
  cmd->add_option("--zeta", a->params.deadzone_deg, "Deadzone zeta (deg)")
      ->check(zeta_deg_check())
      ->capture_default_str();
  cmd->add_option("--fc", a->params.cutoff_hz, "Reference cut-off f_c (Hz)")
      ->check(cutoff_hz_check())
      ->capture_default_str();
  cmd->add_option("--gain", a->params.gain_per_s, "Gain lambda (1/s)")
      ->check(gain_per_s_check())
      ->capture_default_str();
  cmd->add_flag("--closed-loop", a->closed_loop, "Also re-run each trial's goal through the twin");
  cmd->add_option("--seed", a->seed, "Closed loop: the twin's seed")
      ->check(util::seed_check())
      ->capture_default_str();
  cmd->add_option("--output", a->output, "Output directory (default: SESSION_DIR/whatif)");
  cmd->add_flag("--no-figures", a->no_figures, "Skip the PNG figures");
  cmd->callback([a, &run] { run = [a] { return run_whatif(*a); }; });
}

}  // namespace ceac::cli
