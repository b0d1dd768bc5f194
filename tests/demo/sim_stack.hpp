#pragma once
// The simulated rig as real processes, for the end-to-end tests of tests/demo: ceac-logger
// (recording into a session folder), then ceac-tracker --source udp, ceac-controller --sim,
// ceac-task --headless and ceac-sim on one DDS domain, and the latest heartbeat of each.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "support.hpp"

namespace ceac::test {

/// The latest heartbeat of each service.
class Heartbeats {
 public:
  explicit Heartbeats(dds::Participant& p)
      : reader_(p, [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex_);
          latest_[h.service()] = h;
        }) {}
  std::optional<msg::Heartbeat> latest(const std::string& service) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = latest_.find(service);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }
  static uint64_t counter(const msg::Heartbeat& h, const std::string& name) {
    for (const auto& c : h.counters())
      if (c.name() == name) return c.value();
    return UINT64_MAX;  // missing: never equal to a real count
  }
  /// A service's counter in its latest beat; UINT64_MAX if none yet.
  uint64_t counter(const std::string& service, const std::string& name) const {
    const auto h = latest(service);
    return h ? counter(*h, name) : UINT64_MAX;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, msg::Heartbeat> latest_;
  dds::Reader<dds::HeartbeatTopic> reader_;
};

/// A CSV file as rows of column -> cell ('#' lines skipped; a trailing empty cell kept).
inline std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::vector<std::map<std::string, std::string>> rows;
  std::istringstream in(read_file(path));
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream s(l);
    std::string c;
    while (std::getline(s, c, ',')) cells.push_back(c);
    if (!l.empty() && l.back() == ',') cells.emplace_back();
    return cells;
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = split(line);
      continue;
    }
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

/// A protocol of one small-path drawing trial per arm (CEAC with the paper's gains, the natural
/// arm's controller locked): `first_arm` first, at `speed`.
inline std::string two_trial_protocol(const std::string& name, const std::string& first_arm,
                                      const std::string& speed, int trial_timeout_s) {
  const std::string second = first_arm == "natural" ? "prosthesis" : "natural";
  return "name: " + name + "\nroot: " + source("") + "\narms: {order: fixed, first: [" + first_arm +
         ", " + second +
         "]}\n"
         "controller:\n"
         "  prosthesis: {mode: ceac, deadzone_deg: 2.0, cutoff_hz: 0.1, gain_per_s: 3.0}\n"
         "  natural: {mode: locked}\n"
         "drawing:\n"
         "  sizes:\n"
         "    - {size: small, path: experiment/paths/experimental_small.csv}\n"
         "  speeds: [" +
         speed + "]\n  repetitions: 1\ntrial_timeout_s: " + std::to_string(trial_timeout_s) + "\n";
}

/// A small headless display without video: the rendering must not starve the 2 cores.
inline constexpr const char* kSmallHeadlessTask =
    "display:\n  width_px: 320\n  height_px: 240\n  px_per_m: 500\n"
    "output:\n  video: false\n";

/// The rig's processes, their logs in `dir`. start_logger() first (every other writer starts
/// after it is recording), then start_services().
class SimStack {
 public:
  SimStack(const TempDir& dir, int domain) : dir_(dir), domain_(std::to_string(domain)) {
    port_ = std::to_string(23000 + domain * 10);  // as the simrt tests: unique per domain
  }
  const std::string& domain() const { return domain_; }

  void start_logger(const std::string& session_dir) {
    logger_ = std::make_unique<Process>(
        bin("ceac-logger"),
        std::vector<std::string>{"--session-dir", session_dir, "--domain", domain_},
        dir_.file("logger.log"));
  }
  /// `task_config`: ceac-task's config file. ceac-sim starts with --arm prosthesis: the session
  /// events must switch it to the trial's arm.
  void start_services(const std::string& task_config) {
    tracker_ =
        start("tracker", "ceac-tracker",
              {"--config", source("deploy/tracker.yaml"), "--source", "udp", "--port", port_,
               "--domain", domain_, "--calibration-file", "none", "--calibrate-on-first-pose"});
    start("controller", "ceac-controller",
          {"--config", source("deploy/controller.yaml"), "--sim", "--domain", domain_});
    start("task", "ceac-task",
          {"--config", task_config, "--headless", "--output", dir_.file("task"), "--domain",
           domain_});
    start("sim", "ceac-sim",
          {"--config", source("services/sim/sim.yaml"), "--arm", "prosthesis", "--tracker-port",
           port_, "--domain", domain_, "--seed", "1"});
  }
  /// Every service but the logger, SIGTERM; each must exit 0.
  void stop_services() {
    for (auto& p : services_) p->kill(SIGTERM);
    for (auto& p : services_) EXPECT_EQ(p->wait(std::chrono::seconds(10)), 0) << logs();
  }
  Process& logger() { return *logger_; }
  Process& tracker() { return *tracker_; }

  /// Every process's log, for a failure message.
  std::string logs() const {
    std::string s;
    for (const char* name : {"logger", "tracker", "controller", "task", "sim", "session"})
      s += std::string("--- ") + name + " ---\n" + read_file(dir_.file(std::string(name) + ".log"));
    return s;
  }

 private:
  Process* start(const std::string& log, const std::string& exe,
                 const std::vector<std::string>& args) {
    services_.push_back(std::make_unique<Process>(bin(exe), args, dir_.file(log + ".log")));
    return services_.back().get();
  }

  const TempDir& dir_;
  std::string domain_, port_;
  std::unique_ptr<Process> logger_;
  std::vector<std::unique_ptr<Process>> services_;
  Process* tracker_ = nullptr;
};

}  // namespace ceac::test
