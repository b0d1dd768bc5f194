// The clock probe and the operator's view of the link, on real Fast DDS participants: a fake
// "Pi" (one participant: its services' heartbeats, a ControllerState stream stamped on its own
// shifted clock, a ClockResponder on that clock) seen by the Monitor of `ceac monitor`; and the
// real ceac-clock executables (--test-clock-offset-ms) publishing ClockOffset.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "dds/clock_probe.hpp"
#include "dds/endpoint.hpp"
#include "dds/monitor.hpp"
#include "dds_support.hpp"
#include "support.hpp"
#include "util/clock.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;
namespace cdds = ceac::dds;
namespace msg = ceac::msg;

namespace {
constexpr int64_t kMs = 1'000'000;
constexpr int64_t kHour = 3600LL * 1000 * kMs;

cdds::MonitorOptions fast_monitor() {
  cdds::MonitorOptions o;
  o.self_host = "laptop-test";
  o.probe_period_s = 0.2;
  o.missing_after_s = 0.6;
  o.probe_silent_after_s = 0.8;
  return o;
}

/// A host on a clock `offset_ns` off: its services beat at 10 Hz, its controller publishes its
/// state at 100 Hz stamped (DDS source timestamp) on that clock.
class FakeHost {
 public:
  FakeHost(std::string host, int64_t offset_ns, bool with_responder)
      : host_(std::move(host)),
        clock_(offset_ns),
        participant_(participant_options("fake-" + host_)),
        beats_(participant_),
        state_(participant_) {
    if (with_responder) start_responder();
    services_["ceac-controller"] = {true, 0, {}, "control running", msg::SERVICE_OK};
    services_["ceac-tracker"] = {true, 0, {}, "flowing", msg::SERVICE_OK};
    thread_ = std::thread([this] { run(); });
  }
  ~FakeHost() {
    stop_ = true;
    thread_.join();
  }
  void start_responder() {
    std::lock_guard<std::mutex> lock(mutex_);
    responder_ = std::make_unique<cdds::ClockResponder>(participant_, host_, clock_);
  }
  void stop_responder() {
    std::lock_guard<std::mutex> lock(mutex_);
    responder_.reset();
  }
  /// A service keeps beating (its sequence numbers advance while silenced either way).
  void set_beating(const std::string& service, bool on) {
    std::lock_guard<std::mutex> lock(mutex_);
    services_[service].beating = on;
  }
  void set_all_beating(bool on) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [name, s] : services_) s.beating = on;
    publishing_state_ = on;
  }
  void set_controller(uint64_t stops, msg::ServiceStatus status, const std::string& detail) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& c = services_["ceac-controller"];
    c.counters["stops"] = stops;
    c.status = status;
    c.detail = detail;
  }

 private:
  struct Service {
    bool beating = true;
    uint64_t sequence = 0;
    std::map<std::string, uint64_t> counters;
    std::string detail;
    msg::ServiceStatus status = msg::SERVICE_OK;
  };
  void run() {
    int tick = 0;
    while (!stop_) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (tick % 10 == 0) {
          for (auto& [name, s] : services_) {
            ++s.sequence;
            if (!s.beating) continue;
            msg::Heartbeat h;
            h.service(name);
            h.host(host_);
            h.pid(4242);
            h.sequence_number(s.sequence);
            h.wall_time_ns(clock_.now_ns());
            h.status(s.status);
            h.detail(s.detail);
            for (const auto& [k, v] : s.counters) {
              msg::Counter c;
              c.name(k);
              c.value(v);
              h.counters().push_back(c);
            }
            beats_.write(h);
          }
        }
        if (publishing_state_) {
          msg::ControllerState st;
          st.sequence_number(static_cast<uint64_t>(tick));
          const int64_t t = clock_.now_ns();
          eprosima::fastrtps::Time_t stamp(static_cast<int32_t>(t / 1'000'000'000),
                                           static_cast<uint32_t>(t % 1'000'000'000));
          state_.native()->write_w_timestamp(
              &st, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown, stamp);
        }
      }
      ++tick;
      std::this_thread::sleep_for(10ms);
    }
  }

  std::string host_;
  ceac::clock::WallClock clock_;
  cdds::Participant participant_;
  cdds::Writer<cdds::HeartbeatTopic> beats_;
  cdds::Writer<cdds::ControllerStateTopic> state_;
  std::mutex mutex_;
  std::unique_ptr<cdds::ClockResponder> responder_;
  std::map<std::string, Service> services_;
  bool publishing_state_ = true;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::optional<cdds::HostView> host(const cdds::Monitor& m, const std::string& name) {
  for (const auto& h : m.hosts())
    if (h.host == name) return h;
  return std::nullopt;
}
std::optional<cdds::TopicStats> topic(const cdds::Monitor& m, const std::string& name) {
  for (const auto& t : m.topics())
    if (t.topic == name) return t;
  return std::nullopt;
}
std::optional<cdds::ServiceHealth> service(const cdds::Monitor& m, const std::string& name) {
  for (const auto& s : m.services())
    if (s.service == name) return s;
  return std::nullopt;
}
bool warned(const cdds::Monitor& m, const std::string& text) {
  for (const auto& w : m.warnings())
    if (w.find(text) != std::string::npos) return true;
  return false;
}
}  // namespace

// A Pi 40 ms ahead: without the probe its latency would be about -40 ms (dropped before); the
// monitor measures the offset, says so, and corrects the latency.
TEST(ClockMonitor, HostAheadIsMeasuredWarnedAndItsLatencyCorrected) {
  FakeHost pi("pi-test", 40 * kMs, true);
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  ASSERT_TRUE(eventually(
      [&] {
        auto h = host(monitor, "pi-test");
        auto t = topic(monitor, cdds::ControllerStateTopic::name);
        return h && h->probed && t && t->latency_corrected > 50;
      },
      10s));
  const auto h = *host(monitor, "pi-test");
  EXPECT_NEAR(static_cast<double>(h.offset_ns) * 1e-6, 40.0, 3.0);
  EXPECT_GT(h.round_trip_ns, 0);
  EXPECT_TRUE(h.clock_warning);
  EXPECT_NE(h.clock_note.find("ms ahead"), std::string::npos) << h.clock_note;
  const auto t = *topic(monitor, cdds::ControllerStateTopic::name);
  EXPECT_EQ(t.latency_unknown_clock, 0u);
  EXPECT_GT(t.latency_p50_us, -3000.0);  // within the offset's uncertainty, not -40 ms
  EXPECT_LT(t.latency_p50_us, 20000.0);
  EXPECT_TRUE(warned(monitor, "pi-test"));
  const auto j = monitor.to_json();
  EXPECT_EQ(j["self_host"], "laptop-test");
  EXPECT_FALSE(j["hosts"].empty());
}

// An hour behind is an offset, not 3,600,000 ms of latency.
TEST(ClockMonitor, HourBehindIsAnOffsetNotLatency) {
  FakeHost pi("pi-test", -kHour, true);
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  ASSERT_TRUE(eventually(
      [&] {
        auto h = host(monitor, "pi-test");
        auto t = topic(monitor, cdds::ControllerStateTopic::name);
        return h && h->probed && t && t->latency_corrected > 50;
      },
      10s));
  const auto h = *host(monitor, "pi-test");
  EXPECT_NEAR(static_cast<double>(h.offset_ns) * 1e-6, -3600000.0, 3.0);
  EXPECT_NE(h.clock_note.find("1 h 0 min"), std::string::npos) << h.clock_note;
  EXPECT_NE(h.clock_note.find("behind"), std::string::npos) << h.clock_note;
  const auto t = *topic(monitor, cdds::ControllerStateTopic::name);
  EXPECT_LT(t.latency_p50_us, 20000.0);
  EXPECT_GT(t.latency_p50_us, -3000.0);
}

// No ceac-clock on the host: its samples are counted and warned about, not mixed into latency.
TEST(ClockMonitor, UnmeasuredClockIsCountedNotMixedIn) {
  FakeHost pi("pi-test", 40 * kMs, false);
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  ASSERT_TRUE(eventually(
      [&] {
        auto t = topic(monitor, cdds::ControllerStateTopic::name);
        return service(monitor, "ceac-controller") && t && t->latency_unknown_clock > 50;
      },
      10s));
  const auto t = *topic(monitor, cdds::ControllerStateTopic::name);
  EXPECT_EQ(t.latency_samples, 0u);
  EXPECT_LT(t.latency_unknown_clock_p50_us, 0.0);  // the raw figure: the -40 ms offset
  const auto h = *host(monitor, "pi-test");
  EXPECT_FALSE(h.clock_known);
  EXPECT_TRUE(h.clock_warning);
  EXPECT_TRUE(warned(monitor, std::string("topic ") + cdds::ControllerStateTopic::name));
}

// A service that dies on a host that still answers is "missing"; the whole host going silent
// (services and probe) is "unreachable", details stale; on return the controller's stops during
// the outage are reported.
TEST(ClockMonitor, UnreachableHostIsNotADeadServiceAndStopsAreReportedOnReturn) {
  FakeHost pi("pi-test", 0, true);
  cdds::Participant participant(participant_options("monitor"));
  cdds::Monitor monitor(participant, fast_monitor());
  ASSERT_TRUE(eventually(
      [&] {
        auto h = host(monitor, "pi-test");
        return h && h->probed && h->services_alive == 2;
      },
      10s));

  pi.set_beating("ceac-tracker", false);
  ASSERT_TRUE(
      eventually([&] { return service(monitor, "ceac-tracker")->status == "missing"; }, 5s));
  EXPECT_TRUE(service(monitor, "ceac-tracker")->stale);
  EXPECT_EQ(service(monitor, "ceac-controller")->status, "ok");
  EXPECT_EQ(host(monitor, "pi-test")->state, "degraded");
  EXPECT_TRUE(warned(monitor, "service ceac-tracker on pi-test missing"));
  pi.set_beating("ceac-tracker", true);
  ASSERT_TRUE(eventually([&] { return service(monitor, "ceac-tracker")->status == "ok"; }, 5s));

  // The link goes: nothing from the host at all.
  pi.stop_responder();
  pi.set_all_beating(false);
  ASSERT_TRUE(eventually([&] { return host(monitor, "pi-test")->state == "unreachable"; }, 5s));
  auto controller = *service(monitor, "ceac-controller");
  EXPECT_EQ(controller.status, "unreachable");
  EXPECT_TRUE(controller.stale);
  EXPECT_EQ(controller.detail, "control running");  // the last heard, marked stale
  EXPECT_EQ(service(monitor, "ceac-tracker")->status, "unreachable");
  EXPECT_TRUE(warned(monitor, "host pi-test unreachable"));

  // Meanwhile the controller stopped three times; it is still stopped when the link returns.
  pi.set_controller(3, msg::SERVICE_DEGRADED, "input stale: no trunk sample within 55.6 ms");
  std::this_thread::sleep_for(500ms);  // the outage lasts; nothing to wait on
  pi.start_responder();
  pi.set_all_beating(true);
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& e : monitor.events())
          if (e.service == "ceac-controller") return true;
        return false;
      },
      5s));
  cdds::LinkEvent e;
  for (const auto& ev : monitor.events())
    if (ev.service == "ceac-controller") e = ev;
  EXPECT_EQ(e.kind, "outage");
  EXPECT_EQ(e.host, "pi-test");
  EXPECT_EQ(e.counter_deltas["stops"], 3u);
  EXPECT_GT(e.beats_lost, 5u);
  EXPECT_GT(e.silent_s, 0.6);
  EXPECT_EQ(e.status_before, "ok");
  EXPECT_EQ(e.last_stop_reason, "input stale: no trunk sample within 55.6 ms");
  EXPECT_EQ(host(monitor, "pi-test")->state, "ok");
  EXPECT_NE(monitor.to_table().find("stops+3"), std::string::npos);

  // A second outage in which the controller stopped and recovered: it is running on return, and
  // its running detail still says why it stopped.
  pi.stop_responder();
  pi.set_all_beating(false);
  ASSERT_TRUE(eventually([&] { return host(monitor, "pi-test")->state == "unreachable"; }, 5s));
  pi.set_controller(4, msg::SERVICE_OK,
                    "control running; last stop: elbow write failed: motor disabled");
  pi.start_responder();
  pi.set_all_beating(true);
  ASSERT_TRUE(eventually(
      [&] {
        size_t n = 0;
        for (const auto& ev : monitor.events()) n += ev.service == "ceac-controller";
        return n >= 2;
      },
      5s));
  for (const auto& ev : monitor.events())
    if (ev.service == "ceac-controller") e = ev;
  EXPECT_EQ(e.status_after, "ok");
  EXPECT_EQ(e.last_stop_reason, "elbow write failed: motor disabled");
}

// The real ceac-clock: a Pi instance on a clock shifted 40 ms, the laptop's --reference
// instance probes it and publishes ClockOffset (which the logger records like every topic).
TEST(ClockService, ReferencePublishesEachHostsOffset) {
  TempDir dir;
  const std::string domain = std::to_string(test_domain(190));
  Process pi(bin("ceac-clock"),
             {"--domain", domain, "--host-name", "pi-test", "--test-clock-offset-ms", "40",
              "--duration", "20"},
             dir.file("pi.log"));
  Process laptop(bin("ceac-clock"),
                 {"--domain", domain, "--host-name", "laptop-test", "--reference", "--period",
                  "0.2", "--duration", "20"},
                 dir.file("laptop.log"));
  std::mutex mutex;
  std::map<std::string, msg::ClockOffset> offsets;
  cdds::Participant participant(participant_options("watch"));
  cdds::Reader<cdds::ClockOffsetTopic> reader(
      participant, [&](const msg::ClockOffset& o, const cdds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        offsets[o.host()] = o;
      });
  ASSERT_TRUE(eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return offsets.count("pi-test") && offsets["pi-test"].samples() >= 4 &&
               offsets.count("laptop-test");
      },
      15s))
      << pi.log() << laptop.log();
  std::lock_guard<std::mutex> lock(mutex);
  const msg::ClockOffset o = offsets["pi-test"];
  EXPECT_EQ(o.reference_host(), "laptop-test");
  EXPECT_NEAR(static_cast<double>(o.offset_ns()) * 1e-6, 40.0, 3.0);
  EXPECT_GT(o.round_trip_ns(), 0);
  EXPECT_NEAR(static_cast<double>(offsets["laptop-test"].offset_ns()) * 1e-6, 0.0, 3.0);
  pi.kill(SIGTERM);
  laptop.kill(SIGTERM);
  EXPECT_EQ(pi.wait(), 0);
  EXPECT_EQ(laptop.wait(), 0);
}
