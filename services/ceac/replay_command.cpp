// ceac replay: a trunk recording through the CEAC / CCC law, offline.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "replay/replay.hpp"

namespace ceac::cli {

namespace {
struct ReplayArgs {
  std::string controller = "ceac";
  double zeta_deg = 2.0;
  double fc_hz = 0.1;
  double gain_per_s = 3.0;
  std::string up = "0,1,0";
  std::string forward = "0,0,-1";
  std::string input;
  std::string output;
  bool summary = false;
};

Eigen::Vector3d vector_arg(const std::string& flag, const std::string& text) {
  auto v = kinematics::parse_vector3(text);
  if (!v) throw std::invalid_argument(flag + " '" + text + "' is not of the form X,Y,Z");
  return *v;
}
}  // namespace

void add_replay_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Replay a trunk recording (t,phi_deg or t,qw,qx,qy,qz) through the control law");
  cmd->add_option("--controller", args->controller, "Control law")
      ->check(CLI::IsMember({"ceac", "ccc"}))
      ->capture_default_str();
  cmd->add_option("--zeta", args->zeta_deg, "Deadzone zeta (deg)")
      ->check(zeta_deg_check())
      ->capture_default_str();
  cmd->add_option("--fc", args->fc_hz, "Reference cut-off f_c (Hz)")
      ->check(cutoff_hz_check())
      ->capture_default_str();
  cmd->add_option("--gain", args->gain_per_s, "Gain lambda (1/s)")
      ->check(gain_per_s_check())
      ->capture_default_str();
  cmd->add_option("--up", args->up, "World up axis X,Y,Z (pose input)")->capture_default_str();
  cmd->add_option("--forward", args->forward, "World forward axis X,Y,Z (pose input)")
      ->capture_default_str();
  cmd->add_option("--input", args->input, "Input CSV")->required();
  cmd->add_option("--output", args->output, "Output CSV")->required();
  cmd->add_flag("--summary", args->summary, "Print a JSON summary of the replay on stdout");
  cmd->callback([args, &run] {
    run = [args]() -> int {
      replay::ReplayOptions options;
      options.params = {args->zeta_deg, args->fc_hz, args->gain_per_s};
      if (auto error = control::validate(options.params)) {
        std::fprintf(stderr, "ceac replay: invalid parameter: %s\n", error->c_str());
        return 2;
      }
      options.mode = *control::parse_mode(args->controller);
      options.axes.up = vector_arg("--up", args->up);
      options.axes.forward = vector_arg("--forward", args->forward);
      if (auto error = kinematics::validate(options.axes)) {
        std::fprintf(stderr, "ceac replay: invalid axes: %s\n", error->c_str());
        return 2;
      }
      // The output over the input would replace the recorded trunk with the law's table.
      std::error_code ec;
      if (std::filesystem::equivalent(args->output, args->input, ec))
        throw std::invalid_argument("--output " + args->output + " is the input " + args->input +
                                    ": it would be overwritten; give another file");
      const auto rows = replay::replay_file(args->input, options);
      replay::write_replay_csv(args->output, rows);
      if (args->summary) {
        double theta_min = 0, theta_max = 0, phi_min = rows[0].phi_deg, phi_max = rows[0].phi_deg;
        double active_s = 0;
        for (size_t i = 0; i < rows.size(); ++i) {
          theta_min = std::fmin(theta_min, rows[i].theta_deg);
          theta_max = std::fmax(theta_max, rows[i].theta_deg);
          phi_min = std::fmin(phi_min, rows[i].phi_deg);
          phi_max = std::fmax(phi_max, rows[i].phi_deg);
          if (i > 0 && rows[i - 1].active) active_s += rows[i].t_s - rows[i - 1].t_s;
        }
        const double duration = rows.back().t_s - rows.front().t_s;
        std::printf(
            "{\"controller\": \"%s\", \"samples\": %zu, \"duration_s\": %.3f, "
            "\"phi_range_deg\": [%.3f, %.3f], \"theta_range_deg\": [%.3f, %.3f], "
            "\"theta_final_deg\": %.3f, \"elbow_active_fraction\": %.4f, \"output\": \"%s\"}\n",
            args->controller.c_str(), rows.size(), duration, phi_min, phi_max, theta_min, theta_max,
            rows.back().theta_deg, duration > 0 ? active_s / duration : 0.0, args->output.c_str());
      }
      return 0;
    };
  });
}

}  // namespace ceac::cli
