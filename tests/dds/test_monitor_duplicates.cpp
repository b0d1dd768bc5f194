// Two controllers on one domain (independent probe, 18 Dec): Heartbeat is keyed by service
// name, and `ceac monitor` merged both instances into one row that flickered between their
// hosts. One row per (service, host, pid); a service name alive twice is flagged in the table,
// the warnings and the JSON's failures. A restart (same host, new pid after the old one went)
// stays one row with a "restarted" return. Real participants, DDS domain 229.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/monitor.hpp"
#include "dds_support.hpp"
#include "support.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using namespace std::chrono_literals;
using ceac::test::eventually;
using ceac::test::participant_options;

namespace {

/// A process's heartbeat as another host / pid would send it, at 10 Hz while beating.
class FakeInstance {
 public:
  FakeInstance(std::string service, std::string host, uint32_t pid)
      : participant_(participant_options("fake-" + host + "-" + std::to_string(pid))),
        writer_(participant_),
        service_(std::move(service)),
        host_(std::move(host)),
        pid_(pid) {
    thread_ = std::thread([this] {
      uint64_t seq = 0;
      while (!stop_) {
        if (beating_) {
          msg::Heartbeat h;
          h.service(service_);
          h.host(host_);
          h.pid(pid_);
          h.sequence_number(++seq);
          h.uptime_ns(static_cast<int64_t>(seq) * 100'000'000);
          h.status(status_.load());
          h.detail("control running");
          writer_.write(h);
        }
        std::this_thread::sleep_for(100ms);
      }
    });
  }
  ~FakeInstance() {
    stop_ = true;
    thread_.join();
  }
  void set_beating(bool on) { beating_ = on; }
  void set_status(msg::ServiceStatus s) { status_ = s; }

 private:
  cdds::Participant participant_;
  cdds::Writer<cdds::HeartbeatTopic> writer_;
  std::string service_, host_;
  uint32_t pid_;
  std::atomic<bool> stop_{false}, beating_{true};
  std::atomic<msg::ServiceStatus> status_{msg::SERVICE_OK};
  std::thread thread_;
};

cdds::MonitorOptions fast_monitor() {
  cdds::MonitorOptions o;
  o.probe_clocks = false;
  o.missing_after_s = 0.6;
  return o;
}

size_t rows_of(const cdds::Monitor& m, const std::string& service) {
  size_t n = 0;
  for (const auto& s : m.services()) n += s.service == service;
  return n;
}

/// Two ceac-controller rows, and two rows flagged duplicate.
bool two_flagged_controller_rows(const cdds::Monitor& m) {
  size_t flagged = 0;
  for (const auto& s : m.services()) flagged += s.duplicate;
  return rows_of(m, "ceac-controller") == 2 && flagged == 2;
}

bool warned(const cdds::Monitor& m, const std::string& text) {
  for (const auto& w : m.warnings())
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(MonitorDuplicates, TwoControllersAreTwoRowsAndAFailure) {
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  FakeInstance pi("ceac-controller", "pi-a", 100);
  FakeInstance other("ceac-controller", "pi-b", 200);
  FakeInstance tracker("ceac-tracker", "pi-a", 101);
  // Flagged once each has beaten after the other's first beat (the overlap that tells two
  // processes from one restarted): within a heartbeat period of the second one's start.
  ASSERT_TRUE(eventually([&] { return two_flagged_controller_rows(monitor); }, 10s))
      << monitor.to_table();
  ASSERT_TRUE(eventually([&] { return rows_of(monitor, "ceac-tracker") == 1; }, 10s));
  for (const auto& s : monitor.services()) {
    EXPECT_EQ(s.duplicate, s.service == "ceac-controller") << s.service << " " << s.host;
    EXPECT_EQ(s.status, "ok");
  }
  EXPECT_TRUE(warned(monitor, "ceac-controller"));
  const auto j = monitor.to_json();
  ASSERT_EQ(j["failures"].size(), 1u) << j.dump(2);
  EXPECT_NE(j["failures"][0].get<std::string>().find("ceac-controller"), std::string::npos);
  EXPECT_EQ(j["failures"][0].get<std::string>().find("same host name"), std::string::npos);
  size_t flagged = 0;
  for (const auto& s : j["services"]) flagged += s["duplicate"].get<bool>();
  EXPECT_EQ(flagged, 2u);
  // The table shows both, with their pids, and says DUPLICATE.
  const std::string table = monitor.to_table();
  EXPECT_NE(table.find("pi-a"), std::string::npos) << table;
  EXPECT_NE(table.find("pi-b"), std::string::npos) << table;
  EXPECT_NE(table.find("DUPLICATE"), std::string::npos) << table;

  // One goes: it is missing (its own row), no longer a live duplicate.
  other.set_beating(false);
  ASSERT_TRUE(eventually([&] { return monitor.to_json()["failures"].empty(); }, 5s));
  EXPECT_EQ(rows_of(monitor, "ceac-controller"), 2u);
}

// An independent probe (19 Dec): `ceac monitor --json` said "ok": true, "failures": [] with the
// controller dead for 5.7 s; it was only a warning. A service gone, or one in fault, is a failure.
TEST(MonitorDuplicates, AServiceGoneOrInFaultIsAFailure) {
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  FakeInstance controller("ceac-controller", "pi-a", 100);
  FakeInstance tracker("ceac-tracker", "pi-a", 101);
  ASSERT_TRUE(eventually([&] { return monitor.services().size() == 2; }, 10s));
  EXPECT_TRUE(monitor.to_json()["ok"].get<bool>()) << monitor.to_json().dump(2);
  auto failed = [&](const std::string& text) {
    const auto j = monitor.to_json();
    if (j["ok"].get<bool>()) return false;
    for (const auto& f : j["failures"])
      if (f.get<std::string>().find(text) != std::string::npos) return true;
    return false;
  };
  controller.set_status(msg::SERVICE_FAULT);
  ASSERT_TRUE(
      eventually([&] { return failed("ceac-controller on pi-a pid 100 reports fault"); }, 5s))
      << monitor.to_json().dump(2);
  controller.set_status(msg::SERVICE_OK);
  ASSERT_TRUE(eventually([&] { return monitor.to_json()["ok"].get<bool>(); }, 5s));
  controller.set_beating(false);
  ASSERT_TRUE(eventually([&] { return failed("ceac-controller on pi-a missing"); }, 5s))
      << monitor.to_json().dump(2);
  EXPECT_EQ(monitor.to_json()["failures"].size(), 1u) << "the tracker is alive";
}

/// One instance stops beating and goes stale, then another starts on the same host with
/// `new_pid`: one row, its return a restart, no failure.
void restart_stays_one_row(uint32_t old_pid, uint32_t new_pid) {
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  {
    FakeInstance first("ceac-controller", "pi-a", old_pid);
    ASSERT_TRUE(eventually([&] { return rows_of(monitor, "ceac-controller") == 1; }, 10s));
    first.set_beating(false);
    ASSERT_TRUE(eventually(
        [&] {
          for (const auto& s : monitor.services())
            if (s.service == "ceac-controller") return s.stale;  // missing / unreachable
          return false;
        },
        5s))
        << monitor.to_table();
  }
  FakeInstance second("ceac-controller", "pi-a", new_pid);
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& s : monitor.services())
          if (s.service == "ceac-controller") return s.pid == new_pid && s.status == "ok";
        return false;
      },
      10s))
      << monitor.to_table();
  EXPECT_EQ(rows_of(monitor, "ceac-controller"), 1u) << monitor.to_table();
  ASSERT_FALSE(monitor.events().empty());
  EXPECT_EQ(monitor.events().back().kind, "restarted");
  EXPECT_TRUE(monitor.to_json()["failures"].empty());
  EXPECT_FALSE(warned(monitor, "missing"));
  EXPECT_FALSE(warned(monitor, "unreachable"));
}

TEST(MonitorDuplicates, ARestartOnTheSameHostStaysOneRow) { restart_stays_one_row(300, 301); }

// A container's service is pid 1 before and after its restart: still a restart, not a stall.
TEST(MonitorDuplicates, ARestartWithTheSamePidIsARestart) { restart_stays_one_row(1, 1); }

// Two Pis flashed from one image ("raspberrypi") whose controllers got one pid at boot, or two
// containers' pid 1: two participants, so two rows and a failure.
TEST(MonitorDuplicates, TwoControllersWithOneHostNameAndPidAreStillTwo) {
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  FakeInstance one("ceac-controller", "raspberrypi", 612);
  FakeInstance two("ceac-controller", "raspberrypi", 612);
  ASSERT_TRUE(eventually([&] { return two_flagged_controller_rows(monitor); }, 10s))
      << monitor.to_table();
  const auto failures = monitor.failures();
  ASSERT_EQ(failures.size(), 1u);
  // Both are "raspberrypi pid 612": the operator is told why the names do not say which.
  EXPECT_NE(failures[0].find("same host name and pid"), std::string::npos) << failures[0];
}

}  // namespace
