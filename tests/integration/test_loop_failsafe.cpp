// SIGKILL of the tracker mid-motion: the controller commands omega = 0 within one deadline
// period, the monitor reports the missed deadline; a restarted tracker resumes control without a
// jump. Also: SIGTERM (and SIGHUP, SIGQUIT, ...) stops the motor before exit, also during
// start-up.
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fake_pwm_sysfs.hpp"
#include "loop_fixture.hpp"
#include "util/clock.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {
// Sine trunk motion, large enough to keep the elbow moving.
const std::vector<std::string> kMoving{"--sim", "--profile", "sine"};

// The controller has commanded the enabled elbow to move (> 1 deg/s).
bool elbow_driven(const Collector<cdds::ElbowCommandTopic>& commands) {
  for (const auto& c : commands.all())
    if (c.enabled() && std::fabs(c.extension_velocity_deg_s()) > 1.0) return true;
  return false;
}
}  // namespace

TEST_F(LoopTest, KilledTrackerStopsTheElbowWithinADeadlineAndRestartResumesWithoutAJump) {
  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  auto controller = start_controller({"--deadline", "0.05"});
  auto tracker = start_tracker(kMoving);
  // Wait for the elbow to be driven.
  ASSERT_TRUE(eventually([&] { return elbow_driven(commands); }, 20s)) << logs();
  // The monitor watches while the tracker dies.
  auto monitor = std::make_unique<Process>(
      bin("ceac"),
      std::vector<std::string>{"monitor", "--domain", domain_arg(), "--json", "--duration", "6"},
      dir_.file("monitor.json"));
  // The monitor's window (its subject): discovery and a few heartbeats of every service.
  std::this_thread::sleep_for(3000ms);
  // Kill while the elbow is moving.
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = commands.all();
        return !all.empty() && all.back().enabled() &&
               std::fabs(all.back().extension_velocity_deg_s()) > 1.0;
      },
      20s))
      << logs();
  const int64_t kill_ns = ceac::util::wall_ns();
  tracker->kill(SIGKILL);
  tracker->wait();
  // The controller's stop, and a little of what follows it (to check every command stays 0).
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = commands.all();
        for (size_t i = 0; i < all.size(); ++i)
          if (all[i].time_ns() > kill_ns && !all[i].enabled()) return all.size() > i + 20;
        return false;
      },
      5s))
      << logs();

  // From the controller's own stamps: the first stop after the kill, the last motion before it.
  const auto all = commands.all();
  int64_t last_moving_ns = 0, first_stop_ns = 0;
  for (const auto& c : all) {
    if (first_stop_ns == 0 && c.time_ns() > kill_ns && !c.enabled()) first_stop_ns = c.time_ns();
    if (first_stop_ns == 0 && c.enabled() && c.extension_velocity_deg_s() != 0.0)
      last_moving_ns = c.time_ns();
  }
  ASSERT_NE(first_stop_ns, 0) << "the elbow was never stopped\n" << logs();
  ASSERT_NE(last_moving_ns, 0);
  const double since_kill_s = (first_stop_ns - kill_ns) * 1e-9;
  const double gap_s = (first_stop_ns - last_moving_ns) * 1e-9;
  // One deadline (50 ms) plus one loop period (5 ms) plus scheduling on a loaded 2-core machine.
  EXPECT_LT(since_kill_s, 0.05 + 0.005 + 0.045)
      << "stop came " << since_kill_s << " s after the kill";
  EXPECT_LT(gap_s, 0.05 + 0.005 + 0.045) << "last motion " << gap_s << " s before the stop";
  // After the stop, every command is zero.
  for (const auto& c : all)
    if (c.time_ns() >= first_stop_ns) {
      EXPECT_EQ(c.extension_velocity_deg_s(), 0.0);
    }

  ASSERT_EQ(monitor->wait(10s), 0) << monitor->log();
  const std::string text = monitor->log();
  const auto json = nlohmann::json::parse(text.substr(text.find('{')));
  bool deadline_reported = false;
  for (const auto& t : json["topics"])
    if (t["topic"] == "ceac/trunk/angle" && t["deadline_missed"].get<int>() >= 1)
      deadline_reported = true;
  EXPECT_TRUE(deadline_reported) << text;
  bool tracker_missing = false;
  for (const auto& s : json["services"])
    if (s["service"] == "ceac-tracker" && s["status"] == "missing") tracker_missing = true;
  EXPECT_TRUE(tracker_missing) << text;
  for (const auto& s : json["services"])
    if (s["service"] == "ceac-controller") {
      EXPECT_EQ(s["status"], "degraded") << text;
    }

  // Restart: control resumes, the first commands grow from zero (re-seeded, no jump).
  commands.clear();
  auto restarted = start_tracker(kMoving);
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& c : commands.all())
          if (c.enabled()) return true;
        return false;
      },
      20s))
      << logs();
  // 50 enabled commands after the resume: enough to see a jump.
  ASSERT_TRUE(eventually(
      [&] {
        size_t enabled = 0;
        for (const auto& c : commands.all()) enabled += c.enabled();
        return enabled >= 50;
      },
      10s))
      << logs();
  double previous = 0.0;
  bool resumed = false;
  for (const auto& c : commands.all()) {
    if (!c.enabled()) continue;
    if (!resumed) {
      EXPECT_EQ(c.extension_velocity_deg_s(), 0.0) << "first command after resume must be 0";
      resumed = true;
    }
    // The law output is continuous: no step larger than a slow ramp gives in one iteration.
    EXPECT_LT(std::fabs(c.extension_velocity_deg_s() - previous), 5.0);
    previous = c.extension_velocity_deg_s();
  }
  EXPECT_TRUE(controller->running());
}

// A stop signal while the elbow moves: exit 0 (not by the signal), and the last command is
// "stopped". SIGTERM (systemd's stop), SIGINT (Ctrl-C); and those that by default end the process
// at once, with a PWM output left at its last duty: SIGHUP (a closed SSH terminal), SIGQUIT
// (Ctrl-\\), a stray SIGUSR1 / SIGUSR2.
class LoopSignalTest : public LoopTest, public ::testing::WithParamInterface<int> {};

TEST_P(LoopSignalTest, StopsTheMotorBeforeExit) {
  const int sig = GetParam();
  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  auto controller = start_controller();
  auto tracker = start_tracker(kMoving);
  ASSERT_TRUE(eventually([&] { return elbow_driven(commands); }, 20s)) << logs();
  controller->kill(sig);
  EXPECT_EQ(controller->wait(5s), 0) << sigabbrev_np(sig) << "\n" << logs();
  // Its last command (written before exit) may still be on its way.
  EXPECT_TRUE(eventually(
      [&] {
        const auto all = commands.all();
        return !all.empty() && !all.back().enabled();
      },
      2s));
  const auto all = commands.all();
  ASSERT_FALSE(all.empty());
  EXPECT_FALSE(all.back().enabled());
  EXPECT_EQ(all.back().extension_velocity_deg_s(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Signals, LoopSignalTest,
                         ::testing::Values(SIGTERM, SIGHUP, SIGQUIT, SIGINT, SIGUSR1, SIGUSR2),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(sigabbrev_np(info.param));
                         });

namespace {
// /proc/<pid>/status says the process catches `sig`.
bool catches(pid_t pid, int sig) {
  std::istringstream status(read_file("/proc/" + std::to_string(pid) + "/status"));
  for (std::string line; std::getline(status, line);)
    if (line.rfind("SigCgt:", 0) == 0)
      return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1U;
  return false;
}
}  // namespace

// SIGTERM at every point of the start-up, from the controller's first touch of the hardware
// (the PWM period written, in configure()) on, later and later, and last once its loop runs:
// the signal is already caught when the hardware is first touched, the exit is never by the
// signal, and the PWM output (a sysfs tree as the kernel lays it out) is left at duty 0 and
// disabled, including after it was enabled. (The delays stage the signal; they wait for nothing.)
TEST_F(LoopTest, SigtermDuringStartUpStopsTheMotor) {
  FakePwmSysfs pwm(dir_.path());
  const std::string config = dir_.file("pwm_controller.yaml");
  write_file(config, pwm.elbow_yaml());

  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  // Delays after the first touch (ms); -1: once the loop has written a command.
  for (const int delay_ms : {0, 1, 3, 10, 30, 60, 100, 200, 400, -1}) {
    SCOPED_TRACE("delay " + std::to_string(delay_ms) + " ms");
    pwm.set("0", "0", false, false);  // a stopped motor, its period not yet set
    commands.clear();
    const std::string log = dir_.file("controller_" + std::to_string(delay_ms) + ".log");
    Process controller(bin("ceac-controller"), {"--domain", domain_arg(), "--config", config}, log);
    // Polled tightly: the signal goes in within ~0.1 ms of the period's write.
    const auto give_up = std::chrono::steady_clock::now() + 10s;
    while (pwm.attr("period").rfind("40000", 0) != 0 && std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(100us);
    ASSERT_EQ(pwm.attr("period").substr(0, 5), "40000") << read_file(log);
    EXPECT_TRUE(catches(controller.pid(), SIGTERM)) << "hardware touched before the handler";
    if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    if (delay_ms < 0) {
      ASSERT_TRUE(eventually([&] { return commands.size() > 0; }, 20s)) << read_file(log);
      ASSERT_TRUE(pwm.enabled()) << "the loop runs with the output enabled";
    }
    controller.kill(SIGTERM);
    ASSERT_EQ(controller.wait(5s), 0) << read_file(log);
    EXPECT_FALSE(pwm.enabled()) << read_file(log);
    EXPECT_EQ(pwm.attr("duty_cycle").substr(0, 1), "0");
  }
}

// The watchdog (a loop stalled inside a driver call) is tested in-process, on the node and on
// the real PWM backend with a read that hangs: ControllerNode.TheWatchdogStops... in
// tests/controller/ and Pwm.EmergencyStopDisablesTheOutputWhileAReadHangs in tests/hw/. The
// production controller has no hook to stall itself.
