// ceac launch: starts a deployment's processes from one file, prefixes their logs, stops them all.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <regex>
#include <set>

#include "dds/endpoint.hpp"
#include "dds_support.hpp"
#include "support.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;
namespace cdds = ceac::dds;
namespace msg = ceac::msg;

namespace {
/// What the launched services say on DDS: their heartbeats, the controller's elbow commands.
class Watch {
 public:
  Watch()
      : participant_(participant_options("test-launch")),
        beats_(participant_,
               [this](const msg::Heartbeat& h, const cdds::fdds::SampleInfo&) {
                 std::lock_guard<std::mutex> lock(mutex_);
                 statuses_[h.service()].insert(h.status());
               }),
        commands_(participant_, [this](const msg::ElbowCommand& c, const cdds::fdds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex_);
          ever_enabled_ = ever_enabled_ || c.enabled();
          last_enabled_ = c.enabled();
          last_velocity_deg_s_ = c.extension_velocity_deg_s();
        }) {}
  /// `service` has published a heartbeat with `status`.
  bool seen(const std::string& service, msg::ServiceStatus status) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = statuses_.find(service);
    return it != statuses_.end() && it->second.count(status) > 0;
  }
  /// `service` is past its start-up (its stop handlers are installed before it leaves STARTING).
  bool started(const std::string& service) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = statuses_.find(service);
    if (it == statuses_.end()) return false;
    for (auto st : it->second)
      if (st != msg::SERVICE_STARTING) return true;
    return false;
  }
  bool motor_was_enabled_then_disabled() {
    std::lock_guard<std::mutex> lock(mutex_);
    return ever_enabled_ && !last_enabled_ && last_velocity_deg_s_ == 0.0;
  }

 private:
  cdds::Participant participant_;
  std::mutex mutex_;
  std::map<std::string, std::set<msg::ServiceStatus>> statuses_;
  bool ever_enabled_ = false, last_enabled_ = false;
  double last_velocity_deg_s_ = -1.0;
  cdds::Reader<cdds::HeartbeatTopic> beats_;
  cdds::Reader<cdds::ElbowCommandTopic> commands_;
};

std::string launch_file(const TempDir& dir) {
  std::string path = dir.file("launch.yaml");
  write_file(path,
             "description: test\n"
             "processes:\n"
             "  - name: controller\n"
             "    command: [ceac-controller, --sim]\n"
             "  - name: tracker\n"
             "    command: [ceac-tracker, --sim, --profile, sine]\n");
  return path;
}

std::vector<int> started_pids(const std::string& log) {
  std::vector<int> pids;
  std::regex re("\\(pid ([0-9]+)\\)");
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
    pids.push_back(std::stoi((*it)[1]));
  return pids;
}
}  // namespace

TEST(Launch, StartsPrefixesAndStopsCleanlyAfterDuration) {
  TempDir dir;
  Watch watch;
  Process launch(
      bin("ceac"),
      {"launch", launch_file(dir), "--domain", std::to_string(test_domain()), "--duration", "3"},
      dir.file("launch.log"));
  const int exit_code = launch.wait(20s);
  const std::string output = launch.log();
  EXPECT_EQ(exit_code, 0) << "not every process stopped cleanly\n" << output;
  // The prefixes are launch's own output format (what this test is about), not log wording.
  EXPECT_NE(output.find("[controller] "), std::string::npos) << output;
  EXPECT_NE(output.find("[tracker] "), std::string::npos) << output;
  // They talked: the controller ran the law on the tracker's input (OK = control running) ...
  EXPECT_TRUE(watch.seen("ceac-controller", msg::SERVICE_OK)) << output;
  // ... and both said goodbye; the controller's last command disabled the motor.
  EXPECT_TRUE(eventually([&] { return watch.seen("ceac-controller", msg::SERVICE_STOPPING); }, 2s));
  EXPECT_TRUE(eventually([&] { return watch.seen("ceac-tracker", msg::SERVICE_STOPPING); }, 2s));
  EXPECT_TRUE(eventually([&] { return watch.motor_was_enabled_then_disabled(); }, 2s)) << output;
  for (int pid : started_pids(output))
    EXPECT_NE(kill(pid, 0), 0) << "pid " << pid << " still alive";
}

TEST(Launch, SigtermStopsEveryChild) {
  TempDir dir;
  Watch watch;
  Process launch(bin("ceac"),
                 {"launch", launch_file(dir), "--domain", std::to_string(test_domain())},
                 dir.file("launch.log"));
  ASSERT_TRUE(eventually([&] { return started_pids(launch.log()).size() == 2; }, 10s))
      << launch.log();
  // Both children past start-up (their stop handlers installed): a SIGTERM is a clean stop.
  ASSERT_TRUE(eventually(
      [&] { return watch.started("ceac-controller") && watch.started("ceac-tracker"); }, 15s))
      << launch.log();
  launch.kill(SIGTERM);
  EXPECT_EQ(launch.wait(10s), 0) << launch.log();
  for (int pid : started_pids(launch.log()))
    EXPECT_NE(kill(pid, 0), 0) << "pid " << pid << " still alive";
}

TEST(Launch, MalformedFilesAreRefusedNamingTheKey) {
  TempDir dir;
  write_file(dir.file("bad.yaml"), "processes:\n  - name: x\n    command: nope\n");
  auto r = run(bin("ceac") + " launch " + dir.file("bad.yaml"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("processes[0].command"), std::string::npos) << r.output;
  write_file(dir.file("typo.yaml"), "processs: []\n");
  r = run(bin("ceac") + " launch " + dir.file("typo.yaml"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown key 'processs'"), std::string::npos) << r.output;
}

// Found probing: each of these was accepted (or refused without file and key).
TEST(Launch, MalformedEntriesAreRefusedNamingTheirKey) {
  TempDir dir;
  auto refused = [&](const std::string& yaml, const std::string& what) {
    write_file(dir.file("l.yaml"), yaml);
    auto r = run(bin("ceac") + " launch --dry-run " + dir.file("l.yaml"));
    EXPECT_EQ(r.exit_code, 1) << yaml << r.output;
    EXPECT_NE(r.output.find(dir.file("l.yaml")), std::string::npos) << yaml << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << yaml << r.output;
  };
  const std::string a = "  - name: a\n    command: [sleep, '1']\n";
  // Two processes of one name: their log lines and stops could not be told apart (was run).
  refused("processes:\n" + a + a, "processes[1].name: 'a' is taken");
  // env of the wrong shape: "yaml-cpp: ... bad conversion" before, or (a scalar) ignored.
  refused("env: {A: [1, 2]}\nprocesses:\n" + a, "key 'env.A'");
  refused("env: 5\nprocesses:\n" + a, "key 'env' must be a mapping");
  refused("processes:\n" + a + "    env: {B: {c: 1}}\n", "key 'processes[0].env.B'");
  // Per-process keys carry their entry (was "key 'start_delay_s'").
  refused("processes:\n" + a + "    start_delay_s: -4\n", "key 'processes[0].start_delay_s'");
  refused("processes:\n" + a + "    bogus: 1\n", "unknown key 'processes[0].bogus'");
  // Past INT_MAX the cast to int was undefined behaviour.
  refused("processes:\n" + a + "    max_restarts: 1e30\n", "processes[0].max_restarts");
  // A tester (19 Dec): 2.5 restarts ran as 2; Ctrl-C would have waited 1e12 s before it killed;
  // a back-off cap below the first back-off was taken.
  refused("processes:\n" + a + "    max_restarts: 2.5\n", "max_restarts: must be a whole number");
  refused("stop_timeout_s: 1e12\nprocesses:\n" + a, "key 'stop_timeout_s'");
  refused("processes:\n" + a + "    start_delay_s: 1e9\n", "key 'processes[0].start_delay_s'");
  refused("processes:\n" + a + "    restart_backoff_s: 10\n    restart_backoff_max_s: 2\n",
          "processes[0].restart_backoff_max_s: must not be below restart_backoff_s");
  // A misspelt program: --dry-run printed it and exited 0, the real run then failed with 127.
  refused("processes:\n  - name: c\n    command: [ceac-controlr, --sim]\n",
          "processes[0].command: 'ceac-controlr' is not a program");
  // launch --domain is for every process: a child's own --domain (which a flag makes win over
  // the environment) or CEAC_DDS_DOMAIN in its env ran it elsewhere (independent probe, 18 Dec).
  write_file(dir.file("d.yaml"), "processes:\n  - name: c\n    command: [sleep, --domain, '0']\n");
  auto own = run(bin("ceac") + " launch --dry-run --domain 229 " + dir.file("d.yaml"));
  EXPECT_EQ(own.exit_code, 1) << own.output;
  EXPECT_NE(own.output.find("processes[0].command: sets its own --domain"), std::string::npos)
      << own.output;
  write_file(dir.file("e.yaml"),
             "processes:\n  - name: c\n    command: [sh, -c, 'echo D=$CEAC_DDS_DOMAIN']\n"
             "    env: {CEAC_DDS_DOMAIN: '0'}\n");
  auto env_domain = run(bin("ceac") + " launch --domain 229 " + dir.file("e.yaml"));
  EXPECT_NE(env_domain.output.find("[c] D=229"), std::string::npos) << env_domain.output;
  // A negative domain was read as "not given" and silently became 0.
  auto negative = run(bin("ceac") + " launch --dry-run --domain -1 " + dir.file("e.yaml"));
  EXPECT_NE(negative.exit_code, 0) << negative.output;
  // (timeout: before the check this controller ran on domain 0 until killed)
  auto service =
      run("timeout 10 " + bin("ceac-controller") + " --sim --domain -1 --log-level warn");
  EXPECT_NE(service.exit_code, 0) << service.output;
  EXPECT_NE(service.output.find("--domain"), std::string::npos) << service.output;
  write_file(dir.file("ok.yaml"), "env: {A: '1'}\nprocesses:\n" + a + "    env: {B: x}\n");
  auto r = run(bin("ceac") + " launch --dry-run " + dir.file("ok.yaml"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(Launch, ShippedLaunchFilesAreValid) {
  for (const char* f : {"deploy/sim.yaml"}) {
    auto r = run("cd " + source("") + " && " + bin("ceac") + " launch --dry-run " + f);
    EXPECT_EQ(r.exit_code, 0) << f << ": " << r.output;
  }
}
