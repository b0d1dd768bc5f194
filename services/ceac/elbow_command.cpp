// ceac elbow calibrate | home: the E-TWO bench calibration on a RoboClaw and the homing after a
// drive power-up (docs/hardware.md). The procedure is hw/roboclaw/elbow_calibration.hpp.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "roboclaw/elbow_calibration.hpp"
#include "roboclaw/roboclaw_elbow.hpp"
#include "util/cli_checks.hpp"
#include "util/config.hpp"

namespace ceac::cli {

namespace {
struct ElbowArgs {
  std::string config;  // a controller configuration with elbow.roboclaw, or none
  std::string device;
  int baud = 0;
  int address = 0;
  std::string out;
  double duty_percent = NAN;
  double extension_stop_deg = -2.0;
  double flexion_stop_deg = NAN;
  double margin_deg = 2.0;
  double max_flexion_deg = NAN;
  double max_s = 30.0;
  bool yes = false;
};

hw::RoboclawElbowConfig base_config(const ElbowArgs& a) {
  hw::RoboclawElbowConfig c;
  if (!a.config.empty()) {
    const util::ConfigReader file = util::ConfigReader::from_file(a.config);
    if (file.has("elbow.roboclaw")) c = hw::roboclaw_config_from(file.child("elbow.roboclaw"));
  }
  if (!a.device.empty()) c.device = a.device;
  if (a.baud != 0) c.baud = a.baud;
  if (a.address != 0) c.address = a.address;
  if (std::isfinite(a.duty_percent)) c.home_duty_percent = a.duty_percent;
  return c;
}

void say(const std::string& line) { std::printf("%s\n", line.c_str()); }

std::string ask(const std::string& question) {
  std::printf("%s ", question.c_str());
  std::fflush(stdout);
  std::string answer;
  if (!std::getline(std::cin, answer)) throw std::runtime_error("no answer on standard input");
  return answer;
}

void add_common(CLI::App* cmd, ElbowArgs& a) {
  cmd->add_option("--config", a.config,
                  "Controller configuration whose elbow.roboclaw section gives device, baud, "
                  "address (default: the ISIR Hosmer defaults)");
  cmd->add_option("--device", a.device, "Serial device (overrides the configuration)");
  cmd->add_option("--baud", a.baud, "Packet serial baud (overrides the configuration)");
  cmd->add_option("--address", a.address, "Packet serial address, 128..135");
  cmd->add_option("--duty-percent", a.duty_percent,
                  "Open-loop duty towards the extension stop, + = the drive's forward "
                  "(default: home_duty_percent, 11.8 like SAM)")
      ->check(util::finite_in(-100.0, 100.0));
  cmd->add_option("--timeout-s", a.max_s, "Longest drive to one end stop (s)")
      ->check(util::finite_positive(600.0));
}
}  // namespace

void add_elbow_command(CLI::App& app, Run& run) {
  auto a = std::make_shared<ElbowArgs>();
  CLI::App* elbow = app.add_subcommand("elbow", "The E-TWO on its RoboClaw: bench calibration");
  elbow->require_subcommand(1);

  CLI::App* cal = elbow->add_subcommand(
      "calibrate",
      "Drive slowly to both end stops, measure counts/deg, sign and ROM, write the config");
  add_common(cal, *a);
  cal->add_option("--out", a->out, "YAML file to write (elbow.roboclaw section)")->required();
  cal->add_option("--extension-stop-deg", a->extension_stop_deg,
                  "Flexion angle at the extension end stop (SAM: -2, 2 deg past straight)")
      ->check(util::finite_in(-180.0, 180.0));
  cal->add_option("--flexion-stop-deg", a->flexion_stop_deg,
                  "Flexion angle at the flexion end stop (goniometer); asked if not given")
      ->check(util::finite_in(-180.0, 180.0));
  cal->add_option("--margin-deg", a->margin_deg, "Soft ROM this far inside each end stop")
      ->check(util::finite_in(0.0, 45.0));
  cal->add_option("--max-flexion-deg", a->max_flexion_deg,
                  "Cap of the ROM's flexion end (SAM: 100)")
      ->check(util::finite_in(-180.0, 180.0));
  cal->add_flag("--yes", a->yes, "Do not ask: the second stop is the flexion stop");
  cal->callback([a, &run] {
    run = [a]() -> int {
      if (a->yes && !std::isfinite(a->flexion_stop_deg))
        throw std::invalid_argument("--yes needs --flexion-stop-deg (nothing can be asked)");
      const auto base = base_config(*a);
      hw::roboclaw::SerialPort port;
      port.open(base.device, base.baud);
      hw::roboclaw::Client client(port, static_cast<uint8_t>(base.address), 3, base.baud);
      hw::roboclaw::BenchOptions o;
      o.stall.max_s = a->max_s;
      o.duty_percent = base.home_duty_percent;
      o.extension_stop_deg = a->extension_stop_deg;
      o.margin_deg = a->margin_deg;
      o.max_flexion_deg = a->max_flexion_deg;
      hw::roboclaw::Operator op;
      op.say = say;
      op.confirm_flexed = [a] {
        if (a->yes) return true;
        const auto answer = ask("The arm rests at the second end stop. Is it fully flexed? [Y/n]");
        return answer.empty() || answer[0] == 'y' || answer[0] == 'Y';
      };
      op.flexion_stop_deg = [a] {
        if (std::isfinite(a->flexion_stop_deg)) return a->flexion_stop_deg;
        if (a->yes) throw std::invalid_argument("--yes needs --flexion-stop-deg");
        return std::stod(ask("Flexion angle of the flexion end stop (deg, goniometer)?"));
      };
      say("The elbow will move to both end stops, slowly: keep hands and cables clear.");
      const auto r = hw::roboclaw::calibrate_on_bench(client, base, o, op);
      if (!r) throw std::runtime_error(r.status().message());
      std::ofstream(a->out) << r->yaml;
      if (!std::ifstream(a->out)) throw std::runtime_error("cannot write " + a->out);
      std::printf(
          "counts_per_deg %.1f (SAM's E-TWO: 23422), encoder_sign %d, offset_counts %d, ROM "
          "%.1f..%.1f deg\nwritten: %s\n",
          r->calibration.counts_per_deg, r->calibration.encoder_sign, r->config.offset_counts,
          r->calibration.min_flexion_deg, r->calibration.max_flexion_deg, a->out.c_str());
      return 0;
    };
  });

  CLI::App* home = elbow->add_subcommand(
      "home", "After a drive power-up: drive to the extension stop and set the count there");
  add_common(home, *a);
  home->callback([a, &run] {
    run = [a]() -> int {
      const auto c = base_config(*a);
      hw::roboclaw::SerialPort port;
      port.open(c.device, c.baud);
      hw::roboclaw::Client client(port, static_cast<uint8_t>(c.address), 3, c.baud);
      hw::roboclaw::StallDetection stall;
      stall.max_s = a->max_s;
      say("Homing: the elbow moves slowly to its extension end stop.");
      const auto count = hw::roboclaw::home(client, c, stall, say);
      if (!count) throw std::runtime_error(count.status().message());
      std::printf("count set to %d at the extension stop (%.1f deg)\n", *count,
                  c.home_stop_flexion_deg);
      return 0;
    };
  });
}

}  // namespace ceac::cli
