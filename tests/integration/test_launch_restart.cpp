// ceac launch's restart policy with real executables: kill -9 of one child restarts it under
// on-failure while the others keep running; a crash loop stops after max_restarts.
#include <gtest/gtest.h>
#include <signal.h>

#include <regex>

#include "support.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {
/// The pid of `name` in the launcher's n-th "started"/"restarted" line for it (0: none yet).
pid_t pid_of(const std::string& log, const std::string& name, size_t n = 0) {
  const std::regex line("\\[launch\\] (re)?started " + name + " \\(pid ([0-9]+)");
  size_t i = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it, ++i)
    if (i == n) return static_cast<pid_t>(std::stol((*it)[2]));
  return 0;
}
}  // namespace

TEST(LaunchRestart, KilledChildIsRestartedOnFailureOthersKeepRunning) {
  TempDir dir;
  const std::string domain = std::to_string(test_domain(191));
  write_file(dir.file("launch.yaml"),
             "processes:\n"
             "  - name: pi-clock\n"
             "    command: [ceac-clock, --host-name, pi-test]\n"
             "    restart: on-failure\n"
             "    restart_backoff_s: 0.2\n"
             "  - name: laptop-clock\n"
             "    command: [ceac-clock, --host-name, laptop-test]\n");
  Process launch(bin("ceac"), {"launch", dir.file("launch.yaml"), "--domain", domain},
                 dir.file("launch.log"));
  ASSERT_TRUE(eventually(
      [&] { return pid_of(launch.log(), "pi-clock") && pid_of(launch.log(), "laptop-clock"); },
      10s))
      << launch.log();
  const pid_t first = pid_of(launch.log(), "pi-clock");
  const pid_t other = pid_of(launch.log(), "laptop-clock");
  std::this_thread::sleep_for(500ms);  // both past start-up; nothing to wait on
  ASSERT_EQ(::kill(first, SIGKILL), 0);
  ASSERT_TRUE(eventually([&] { return pid_of(launch.log(), "pi-clock", 1) != 0; }, 10s))
      << launch.log();
  const pid_t second = pid_of(launch.log(), "pi-clock", 1);
  EXPECT_NE(second, first);
  EXPECT_EQ(::kill(second, 0), 0) << "the restarted child runs";
  EXPECT_EQ(::kill(other, 0), 0) << "the other child kept running";
  EXPECT_EQ(pid_of(launch.log(), "laptop-clock", 1), 0) << "the other was not restarted";
  EXPECT_TRUE(launch.running());
  // The restarted one past its start-up (stop handlers installed) before the launcher stops.
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = launch.log();
        const size_t first_line = log.find("answering as 'pi-test'");
        return first_line != std::string::npos &&
               log.find("answering as 'pi-test'", first_line + 1) != std::string::npos;
      },
      10s))
      << launch.log();
  launch.kill(SIGTERM);
  EXPECT_EQ(launch.wait(15000ms), 0) << "the restarted child stops cleanly\n" << launch.log();
  EXPECT_NE(launch.log().find("killed by signal 9"), std::string::npos);
}

TEST(LaunchRestart, CrashLoopStopsAfterMaxRestarts) {
  TempDir dir;
  write_file(dir.file("launch.yaml"),
             "processes:\n"
             "  - name: crash\n"
             "    command: [sh, -c, 'exit 3']\n"
             "    restart: on-failure\n"
             "    restart_backoff_s: 0.05\n"
             "    max_restarts: 2\n"
             "  - name: clock\n"
             "    command: [ceac-clock, --host-name, x-test]\n");
  Process launch(bin("ceac"),
                 {"launch", dir.file("launch.yaml"), "--domain", std::to_string(test_domain(191))},
                 dir.file("launch.log"));
  EXPECT_EQ(launch.wait(20000ms), 1) << launch.log();
  EXPECT_NE(pid_of(launch.log(), "crash", 2), 0) << launch.log();
  EXPECT_EQ(pid_of(launch.log(), "crash", 3), 0) << launch.log();
  EXPECT_NE(launch.log().find("required process crash stopped"), std::string::npos);
}

TEST(LaunchRestart, UnknownPolicyIsAConfigError) {
  TempDir dir;
  write_file(dir.file("launch.yaml"),
             "processes:\n"
             "  - name: a\n"
             "    command: [ceac-clock]\n"
             "    restart: sometimes\n");
  const auto r = run(bin("ceac") + " launch " + dir.file("launch.yaml") + " --dry-run");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("processes[0].restart"), std::string::npos) << r.output;
}
