// ceac launch FILE: starts the services of a deployment from one YAML file, prefixes their logs,
// and stops them all cleanly on Ctrl-C / SIGTERM (or after --duration). See docs/deployment.md.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "util/cli_checks.hpp"
#include "util/config.hpp"
#include "util/process_group.hpp"
#include "util/signals.hpp"

namespace ceac::cli {

namespace {
struct LaunchArgs {
  std::string file;
  int domain = -1;
  std::string security_dir;
  double duration_s = 0.0;
  bool dry_run = false;
};

/// Programs of the platform are taken from the directory of this `ceac` binary (build/bin).
std::string resolve(const std::string& program) {
  if (program.find('/') != std::string::npos) return program;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto candidate = self.parent_path() / program;
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return program;  // on PATH
}

/// Whether `program` (a path, or a name looked up on PATH) is an executable file.
bool runnable(const std::string& program) {
  auto executable = [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
  };
  if (program.find('/') != std::string::npos) return executable(program);
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  for (size_t start = 0; start <= dirs.size();) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    if (executable(std::filesystem::path(dir.empty() ? "." : dir) / program)) return true;
    start = end + 1;
  }
  return false;
}

// The error about one entry of the file: "<path>: processes[i]<what>".
util::ConfigError entry_error(const std::string& path, const std::string& key,
                              const std::string& what) {
  return util::ConfigError(path + ": " + key + what);
}

/// `env:` of the file or of a process: a mapping NAME: value (scalars). A wrong shape used to
/// be a bare "yaml-cpp: bad conversion" (no file, no key) or, for a scalar, silently nothing.
void read_env(const YAML::Node& node, const std::string& path, const std::string& key,
              std::map<std::string, std::string>& env) {
  if (!node) return;
  if (!node.IsMap())
    throw util::ConfigError(path + ": key '" + key + "' must be a mapping NAME: value");
  for (const auto& kv : node) {
    const std::string name = kv.first.Scalar();
    if (!kv.second.IsScalar())
      throw util::ConfigError(path + ": key '" + key + "." + name +
                              "': the value of an environment variable must be a scalar");
    env[name] = kv.second.Scalar();
  }
}

std::vector<util::ProcessSpec> load_launch_file(const std::string& path, int domain,
                                                const std::string& security_dir,
                                                double* stop_timeout_s) {
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"description", "env", "processes", "stop_timeout_s"});
  // Bounded: Ctrl-C waits this long before it kills (1e12 s was taken: for ever).
  *stop_timeout_s = r.get<double>("stop_timeout_s", 5.0, util::in_range(0.1, 600));
  std::map<std::string, std::string> env;
  read_env(r.node("env"), path, "env", env);
  if (domain >= 0) env["CEAC_DDS_DOMAIN"] = std::to_string(domain);
  // Absolute: a process may change directory; each takes its own role's identity from it.
  if (!security_dir.empty())
    env["CEAC_SECURITY_DIR"] = std::filesystem::absolute(security_dir).string();
  const YAML::Node list = r.node("processes");
  if (!list || !list.IsSequence() || list.size() == 0)
    throw util::ConfigError(path + ": key 'processes' must be a non-empty list");
  std::vector<util::ProcessSpec> specs;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string key = "processes[" + std::to_string(i) + "]";
    util::ConfigReader p(list[i], path, key);
    p.reject_unknown(
        "", {"name", "command", "env", "required", "start_delay_s", "restart", "restart_backoff_s",
             "restart_backoff_max_s", "max_restarts", "restart_window_s"});
    util::ProcessSpec s;
    s.name = p.get<std::string>("name", "");
    if (s.name.empty()) throw entry_error(path, key, ": missing 'name'");
    // The log prefixes and the stop order go by name: two of one name cannot be told apart.
    for (const auto& other : specs)
      if (other.name == s.name)
        throw entry_error(path, key, ".name: '" + s.name + "' is taken by another process");
    try {
      s.command = list[i]["command"].as<std::vector<std::string>>();
    } catch (const YAML::Exception&) {
      throw entry_error(path, key, ".command: must be a list of strings");
    }
    if (s.command.empty()) throw entry_error(path, key, ".command: empty");
    s.command[0] = resolve(s.command[0]);
    // At load, for --dry-run too: a misspelt program printed fine and then exited 127.
    if (!runnable(s.command[0]))
      throw entry_error(
          path, key,
          ".command: '" + s.command[0] + "' is not a program (neither beside ceac nor on PATH)");
    s.env = env;
    read_env(list[i]["env"], path, key + ".env", s.env);
    if (domain >= 0) {
      // launch --domain is for every process: one that names its own (a flag wins over the
      // environment) would run on another domain, unseen by the rest.
      for (const auto& word : s.command)
        if (word == "--domain" || word.rfind("--domain=", 0) == 0)
          throw entry_error(path, key,
                            ".command: sets its own --domain, but launch --domain " +
                                std::to_string(domain) + " is for every process; remove one");
      s.env["CEAC_DDS_DOMAIN"] = std::to_string(domain);
    }
    s.required = p.get<bool>("required", true);
    s.start_delay_s = p.get<double>("start_delay_s", 0.0, util::in_range(0, 600));
    const std::string restart = p.get<std::string>("restart", "never");
    if (restart == "never")
      s.restart = util::RestartPolicy::kNever;
    else if (restart == "on-failure")
      s.restart = util::RestartPolicy::kOnFailure;
    else if (restart == "always")
      s.restart = util::RestartPolicy::kAlways;
    else
      throw entry_error(path, key, ".restart: '" + restart + "' is not never, on-failure, always");
    s.restart_backoff_s = p.get<double>("restart_backoff_s", 1.0, util::in_range(0.01, 3600));
    s.restart_backoff_max_s =
        p.get<double>("restart_backoff_max_s", 30.0, util::in_range(0.01, 3600));
    if (s.restart_backoff_max_s < s.restart_backoff_s)
      throw entry_error(path, key,
                        ".restart_backoff_max_s: must not be below restart_backoff_s (the first "
                        "back-off would already exceed the cap)");
    // Bounded before the cast: a double past INT_MAX cast to int is undefined behaviour. A
    // count: 2.5 was cut to 2 without a word.
    const double max_restarts = p.get<double>("max_restarts", 5.0, util::in_range(0, 1e6));
    if (max_restarts != std::floor(max_restarts))
      throw entry_error(path, key, ".max_restarts: must be a whole number");
    s.max_restarts = static_cast<int>(max_restarts);
    s.restart_window_s = p.get<double>("restart_window_s", 60.0, util::positive());
    specs.push_back(std::move(s));
  }
  return specs;
}
}  // namespace

void add_launch_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<LaunchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "launch", "Start a deployment's services from one YAML file (deploy/sim.yaml)");
  cmd->add_option("file", args->file, "Launch file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--domain", args->domain, "DDS domain for every process (CEAC_DDS_DOMAIN)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--security", args->security_dir,
                  "DDS-Security directory for every process (CEAC_SECURITY_DIR; "
                  "docs/security.md)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--duration", args->duration_s,
                  "Stop everything after S seconds (0 = until Ctrl-C)")
      ->check(util::finite_non_negative());
  cmd->add_flag("--dry-run", args->dry_run, "Print what would be started");
  cmd->callback([args, &run] {
    run = [args]() -> int {
      double stop_timeout_s = 5.0;
      const auto specs =
          load_launch_file(args->file, args->domain, args->security_dir, &stop_timeout_s);
      if (args->dry_run) {
        for (const auto& s : specs) {
          std::cout << s.name << ":";
          if (auto it = s.env.find("CEAC_SECURITY_DIR"); it != s.env.end())
            std::cout << " CEAC_SECURITY_DIR=" << it->second;
          for (const auto& c : s.command) std::cout << " " << c;
          std::cout << "\n";
        }
        return 0;
      }
      util::install_stop_handlers();
      util::ProcessGroup group(std::cout);
      for (const auto& s : specs) group.start(s);
      const auto start = std::chrono::steady_clock::now();
      int code = 0;
      while (!util::stop_requested()) {
        const std::string died = group.poll(50);
        if (!died.empty()) {
          std::cout << "[launch] required process " << died << " stopped: stopping all"
                    << std::endl;
          code = 1;
          break;
        }
        if (args->duration_s > 0 &&
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
                args->duration_s)
          break;
      }
      std::cout << "[launch] stopping " << group.running() << " processes" << std::endl;
      const bool clean = group.stop_all(stop_timeout_s);
      std::cout << "[launch] all stopped" << (clean ? " cleanly" : " (some did not exit cleanly)")
                << std::endl;
      return code != 0 ? code : (clean ? 0 : 1);
    };
  });
}

}  // namespace ceac::cli
