// Two ceac-controller processes on one DDS domain (independent probe, 18 Dec: nobody noticed).
// Real executables (--sim), watched through the real monitor core: the one started later holds
// its motor stopped and reports FAULT, the older one keeps driving and reports DEGRADED, both
// count duplicate_controller; when the older one stops, the younger one resumes. Domain 230;
// once unsecured and once with every participant on the lab's DDS-Security identities.
#include <gtest/gtest.h>

#include <csignal>
#include <optional>

#include "dds/monitor.hpp"
#include "dds_support.hpp"
#include "security/lab_security.hpp"
#include "support.hpp"

namespace cdds = ceac::dds;
using namespace ceac::test;
using namespace std::chrono_literals;

namespace {

std::string domain() { return std::to_string(test_domain(230)); }

std::optional<cdds::ServiceHealth> controller_with_pid(const cdds::Monitor& m, pid_t pid) {
  for (const auto& s : m.services())
    if (s.service == "ceac-controller" && s.pid == static_cast<uint32_t>(pid)) return s;
  return std::nullopt;
}

uint64_t counter(const cdds::ServiceHealth& s, const std::string& name) {
  auto it = s.counters.find(name);
  return it == s.counters.end() ? 0 : it->second;
}

/// The whole scenario; `security_dir` empty = unsecured, else the lab every participant is on
/// (the monitor with its own identity, the controllers with theirs).
void two_controllers_on_one_domain(const TempDir& dir, const std::string& security_dir) {
  cdds::ParticipantOptions monitor_options = participant_options("monitor");
  monitor_options.security_dir = security_dir;
  monitor_options.security_role = security_dir.empty() ? "" : "monitor";
  cdds::Participant participant(monitor_options);
  cdds::MonitorOptions mo;
  mo.probe_clocks = false;
  cdds::Monitor monitor(participant, mo);
  std::vector<std::string> args{"--sim", "--domain", domain(), "--log-level", "info"};
  if (!security_dir.empty()) args.insert(args.end(), {"--security", security_dir});

  auto older = std::make_unique<Process>(bin("ceac-controller"), args, dir.file("older.log"));
  // Up for a few heartbeats (2 Hz) first: clearly the older one (PeerWatch's 1 s margin).
  ASSERT_TRUE(eventually(
      [&] {
        auto s = controller_with_pid(monitor, older->pid());
        return s && s->beats >= 5;
      },
      20s))
      << older->log();
  {
    auto s = controller_with_pid(monitor, older->pid());
    EXPECT_EQ(counter(*s, "duplicate_controller"), 0u);
    EXPECT_EQ(s->detail.find("duplicate"), std::string::npos) << s->detail;
  }

  Process younger(bin("ceac-controller"), args, dir.file("younger.log"));
  ASSERT_TRUE(eventually(
      [&] {
        auto y = controller_with_pid(monitor, younger.pid());
        auto o = controller_with_pid(monitor, older->pid());
        // The monitor's flag needs each instance's beat after the other's first one it heard:
        // up to one heartbeat period (0.5 s) after the statuses, when its reader matched the
        // younger's writer late.
        return y && o && y->status == "fault" && counter(*y, "duplicate_controller") == 1 &&
               o->status == "degraded" && counter(*o, "duplicate_controller") == 1 &&
               y->duplicate && o->duplicate;
      },
      20s))
      << monitor.to_table() << "\n"
      << younger.log() << "\n"
      << older->log();
  const auto y = *controller_with_pid(monitor, younger.pid());
  const auto old = *controller_with_pid(monitor, older->pid());
  EXPECT_NE(y.detail.find("holds its motor stopped"), std::string::npos) << y.detail;
  EXPECT_NE(old.detail.find("keeps driving"), std::string::npos) << old.detail;
  EXPECT_TRUE(y.duplicate);
  EXPECT_TRUE(old.duplicate);
  EXPECT_FALSE(monitor.failures().empty());

  // The older one stops (its last heartbeat says so): the younger one resumes.
  older->kill(SIGTERM);
  EXPECT_EQ(older->wait(10000ms), 0) << older->log();
  ASSERT_TRUE(eventually(
      [&] {
        auto s = controller_with_pid(monitor, younger.pid());
        return s && s->status != "fault" && s->detail.find("duplicate") == std::string::npos;
      },
      10s))
      << monitor.to_table() << "\n"
      << younger.log();
  EXPECT_EQ(counter(*controller_with_pid(monitor, younger.pid()), "duplicate_controller"), 1u);
  younger.kill(SIGTERM);
  EXPECT_EQ(younger.wait(10000ms), 0) << younger.log();
}

TEST(DuplicateController, TheYoungerHoldsItsMotorAndTheOlderReportsIt) {
  TempDir dir;
  two_controllers_on_one_domain(dir, "");
}

// The controller's grant lets it read heartbeats (security/lab_security.cpp) and the monitor's
// lets it read them: with the lab's governance (everything authenticated and encrypted) the
// controllers still see each other and the monitor still flags them.
TEST(DuplicateController, WithDdsSecurityTheYoungerHoldsItsMotorToo) {
  TempDir dir;
  ceac::security::InitOptions lab;
  lab.days = 2;
  lab.dir = dir.file("lab");
  ceac::security::init(lab);
  two_controllers_on_one_domain(dir, lab.dir);
}

}  // namespace
