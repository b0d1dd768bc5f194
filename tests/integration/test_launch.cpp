// ceac launch: starts a deployment's processes from one file, prefixes their logs, stops them all.
#include <gtest/gtest.h>

#include <regex>

#include "support.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {
std::string launch_file(const TempDir& dir) {
  const std::string path = dir.file("launch.yaml");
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
  auto r = run(bin("ceac") + " launch " + launch_file(dir) + " --domain " +
               std::to_string(test_domain()) + " --duration 3");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[controller] "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[tracker] "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("control running"), std::string::npos) << r.output;  // they talked
  EXPECT_NE(r.output.find("all stopped cleanly"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("motor disabled"), std::string::npos) << r.output;
  for (int pid : started_pids(r.output))
    EXPECT_NE(kill(pid, 0), 0) << "pid " << pid << " still alive";
}

TEST(Launch, SigtermStopsEveryChild) {
  TempDir dir;
  Process launch(bin("ceac"),
                 {"launch", launch_file(dir), "--domain", std::to_string(test_domain())},
                 dir.file("launch.log"));
  ASSERT_TRUE(eventually([&] { return started_pids(launch.log()).size() == 2; }, 10s))
      << launch.log();
  std::this_thread::sleep_for(1s);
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

TEST(Launch, ShippedLaunchFilesAreValid) {
  for (const char* f : {"deploy/sim.yaml"}) {
    auto r = run("cd " + source("") + " && " + bin("ceac") + " launch --dry-run " + f);
    EXPECT_EQ(r.exit_code, 0) << f << ": " << r.output;
  }
}
