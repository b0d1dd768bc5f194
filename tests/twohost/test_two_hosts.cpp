// The prosthesis Pi and the lab laptop as two hosts (issue 17): two network namespaces joined by
// a veth pair that carries the shipped profiles' addresses (deploy/profiles: laptop
// 192.168.50.10, Pi 192.168.50.20).
//
//   Pi namespace:     ceac-tracker (UDP rows from the tracker PC), ceac-controller (simulated
//                     elbow, deploy/controller.yaml), and this test's observer, with pi.xml
//   laptop namespace: ceac-logger and ceac monitor with laptop.xml, and the tracker PC's UDP rows
//                     (90 Hz; on the lab's network the tracker PC is on the laptop's side)
//
// Faults, one after the other on the same processes (nothing is restarted): the link down for
// 5 s, 100 % loss for 5 s, 10 % loss for 8 s (nftables in both namespaces; the kernel here has no
// netem). After each of the first two: the controller stopped within its input deadline, resumed
// re-seeded once rows came back, and both sides rediscovered each other; the recording holds a
// gap record of the Pi's streams for the link-down outage. Skipped (with the reason)
// only where network namespaces cannot be made: not root, or a container without CAP_SYS_ADMIN.
#include <fcntl.h>
#include <sched.h>
#include <sqlite3.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "integration/loop_fixture.hpp"
#include "util/clock.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;
namespace msg = ceac::msg;

namespace {

constexpr const char* kLaptopIp = "192.168.50.10";
constexpr const char* kPiIp = "192.168.50.20";
constexpr double kRowRateHz = 90.0;
// deploy/controller.yaml: input.deadline_periods 5 at input.rate_hz 90, loop.period_s 0.005.
constexpr double kDeadlineS = 5.0 / 90.0;
constexpr double kLoopPeriodS = 0.005;
// Scheduling on a loaded 2-core CI machine (the same margin as test_loop_failsafe).
constexpr double kSchedulingSlackS = 0.045;

std::string sh_quote(const std::string& s) { return "'" + s + "'"; }

/// A pose row as the lab's reader writes it (as LoopTest::row): index,time,x,y,z,qw,qx,qy,qz
/// for a flexion of phi_deg about the x axis.
std::string pose_row(uint64_t index, double t, double phi_deg) {
  const double h = phi_deg * M_PI / 360.0;
  std::ostringstream s;
  s.precision(12);
  s << index << "," << t << ",0,1.4,0," << std::cos(h) << "," << -std::sin(h) << ",0,0";
  return s.str();
}

/// Two network namespaces and the veth link between them; removed at scope exit.
class TwoHostNetwork {
 public:
  /// Empty if made; else why not (the test is then skipped).
  std::string create() {
    if (geteuid() != 0) return "not root: network namespaces need CAP_SYS_ADMIN";
    const auto probe = run("unshare -n true");
    if (probe.exit_code != 0) return "unshare -n not permitted here: " + probe.output;
    const std::string id = std::to_string(getpid());
    pi_ = "ceac-pi-" + id;
    laptop_ = "ceac-lap-" + id;
    pi_if_ = "cpi" + id;  // interface names: at most 15 characters
    laptop_if_ = "clap" + id;
    auto add = run("ip netns add " + pi_);
    if (add.exit_code != 0) return "ip netns add not permitted here: " + add.output;
    created_pi_ = true;
    if (run("ip netns add " + laptop_).exit_code != 0) return "ip netns add failed twice";
    created_laptop_ = true;
    for (const std::string& c : {
             "ip link add " + laptop_if_ + " netns " + laptop_ + " type veth peer name " + pi_if_ +
                 " netns " + pi_,
             "ip -n " + pi_ + " addr add " + kPiIp + "/24 dev " + pi_if_,
             "ip -n " + laptop_ + " addr add " + kLaptopIp + "/24 dev " + laptop_if_,
             "ip -n " + pi_ + " link set lo up",
             "ip -n " + laptop_ + " link set lo up",
             "ip -n " + pi_ + " link set " + pi_if_ + " up",
             "ip -n " + laptop_ + " link set " + laptop_if_ + " up",
         }) {
      const auto r = run(c);
      if (r.exit_code != 0) return c + ": " + r.output;
    }
    // Fast DDS 2.9 takes the interfaces that are up when a participant starts and never rescans
    // them: a service started before the link has carrier stays on loopback (seen here: the
    // logger never reached the Pi). Both ends must be up first, as on the lab's hosts
    // (network-online.target in the units).
    if (!carrier(pi_, pi_if_) || !carrier(laptop_, laptop_if_))
      return "the veth link never came up";
    return {};
  }
  ~TwoHostNetwork() {
    if (created_laptop_) run("ip netns del " + laptop_);
    if (created_pi_) run("ip netns del " + pi_);
  }
  const std::string& pi() const { return pi_; }
  const std::string& laptop() const { return laptop_; }

  /// The interface has carrier (LOWER_UP), within 5 s.
  static bool carrier(const std::string& ns, const std::string& ifname) {
    return eventually(
        [&] {
          return run("ip -n " + ns + " link show dev " + ifname).output.find("LOWER_UP") !=
                 std::string::npos;
        },
        std::chrono::milliseconds(5000));
  }
  /// Moves the calling thread (and the threads it starts from now on) into namespace `ns`.
  static bool enter(const std::string& ns) {
    const int fd = ::open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    const bool ok = setns(fd, CLONE_NEWNET) == 0;
    ::close(fd);
    return ok;
  }
  /// A UDP socket that lives in namespace `ns` (made on a thread that enters it; a socket keeps
  /// the namespace it was made in).
  static int udp_socket_in(const std::string& ns) {
    int fd = -1;
    std::thread([&] {
      if (enter(ns)) fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    }).join();
    return fd;
  }

  /// Sets the laptop's end of the link down (both ends lose carrier) or up.
  void link(bool up) const {
    must("ip -n " + laptop_ + " link set " + laptop_if_ + (up ? " up" : " down"));
  }
  /// Drops `percent` % of the packets arriving on each side's veth (100: all), in both
  /// directions; 0 removes the rule.
  void loss(int percent) const {
    // One nft run per side, replacing the previous rule atomically ("add" then "delete" of the
    // table works whether it exists or not); the Pi's side first, where the rows arrive.
    for (const auto& [ns, ifname] : {std::pair{pi_, pi_if_}, std::pair{laptop_, laptop_if_}}) {
      std::string script = "add table inet ceac_fault; delete table inet ceac_fault";
      if (percent > 0) {
        const std::string rule = percent >= 100
                                     ? "iifname " + ifname + " drop"
                                     : "iifname " + ifname + " numgen random mod 100 < " +
                                           std::to_string(percent) + " drop";
        script +=
            "; add table inet ceac_fault; add chain inet ceac_fault in { type filter hook "
            "input priority 0; policy accept; }; add rule inet ceac_fault in " +
            rule;
      }
      must("ip netns exec " + ns + " nft " + sh_quote(script));
    }
  }

 private:
  static void must(const std::string& command) {
    const auto r = run(command);
    if (r.exit_code != 0) throw std::runtime_error(command + ": " + r.output);
  }
  std::string pi_, laptop_, pi_if_, laptop_if_;
  bool created_pi_ = false, created_laptop_ = false;
};

/// The tracker PC: upright rows with a small sway at 90 Hz to the Pi, from the laptop's side.
class TrackerPc {
 public:
  TrackerPc(int fd, int port) : fd_(fd) {
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, kPiIp, &addr_.sin_addr);
    thread_ = std::thread([this] { loop(); });
  }
  ~TrackerPc() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }

 private:
  void loop() {
    const auto period = std::chrono::duration<double>(1.0 / kRowRateHz);
    auto next = std::chrono::steady_clock::now();
    for (uint64_t k = 0; !stop_; ++k) {
      const double t = static_cast<double>(k) / kRowRateHz;
      const std::string r = pose_row(k, t, 3.0 * std::sin(2 * M_PI * 0.5 * t));
      // Fails with ENETUNREACH while the link is down: the rows are lost, as on the lab's Wi-Fi.
      sendto(fd_, r.data(), r.size(), 0, reinterpret_cast<const sockaddr*>(&addr_), sizeof(addr_));
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  }
  int fd_;
  sockaddr_in addr_{};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Samples of `topic` in the recording received (logger's clock) in [from_ns, to_ns).
int64_t recorded(const std::string& db_path, const std::string& topic, int64_t from_ns,
                 int64_t to_ns) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return -1;
  }
  sqlite3_stmt* st = nullptr;
  int64_t n = -1;
  if (sqlite3_prepare_v2(db,
                         "SELECT count(*) FROM samples JOIN topics ON topics.id = samples.topic_id "
                         "WHERE topics.name = ?1 AND receipt_ns >= ?2 AND receipt_ns < ?3",
                         -1, &st, nullptr) == SQLITE_OK) {
    sqlite3_bind_text(st, 1, topic.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, from_ns);
    sqlite3_bind_int64(st, 3, to_ns);
    if (sqlite3_step(st) == SQLITE_ROW) n = sqlite3_column_int64(st, 0);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return n;
}

/// Heartbeat writers in the recording with at least `beats` samples each; 0 if any has fewer.
int64_t heartbeat_writers(const std::string& db_path, int64_t beats) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return 0;
  }
  sqlite3_stmt* st = nullptr;
  int64_t n = 0;
  if (sqlite3_prepare_v2(db,
                         "SELECT count(*), min(n) FROM (SELECT count(*) AS n FROM samples JOIN "
                         "topics ON topics.id = samples.topic_id WHERE topics.name = "
                         "'ceac/health/heartbeat' GROUP BY writer_guid)",
                         -1, &st, nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int64(st, 1) >= beats)
    n = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return n;
}

/// A row of the recording's table `gaps` (docs/recording.md "Gap records").
struct GapRow {
  std::string kind, topic, service;
  int64_t start_ns = 0, end_ns = 0, samples_lost = 0;
};

/// The gap records that overlap [from_ns, to_ns).
std::vector<GapRow> recorded_gaps(const std::string& db_path, int64_t from_ns, int64_t to_ns) {
  std::vector<GapRow> rows;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return rows;
  }
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db,
                         "SELECT kind, topic, service, start_ns, end_ns, samples_lost FROM gaps "
                         "WHERE start_ns < ?2 AND end_ns > ?1 ORDER BY start_ns",
                         -1, &st, nullptr) == SQLITE_OK) {
    sqlite3_bind_int64(st, 1, from_ns);
    sqlite3_bind_int64(st, 2, to_ns);
    auto text = [&](int i) {
      return std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, i)));
    };
    while (sqlite3_step(st) == SQLITE_ROW)
      rows.push_back({text(0), text(1), text(2), sqlite3_column_int64(st, 3),
                      sqlite3_column_int64(st, 4), sqlite3_column_int64(st, 5)});
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

/// What one fault did, from the controller's and the observer's own records.
struct FaultFigures {
  int64_t start_ns = 0, end_ns = 0;      // fault injected / removed (wall clock)
  double inject_s = 0;                   // how long the command injecting it took
  double stop_after_fault_s = NAN;       // first stopped state after the fault
  double stop_after_input_s = NAN;       // that stop after the last input the controller used
  double resume_after_end_s = NAN;       // first running state after the fault ended
  double laptop_back_after_end_s = NAN;  // first heartbeat of the logger across the link
  uint64_t reseeds_before = 0, reseeds_after = 0;
};

}  // namespace

class TwoHosts : public LoopTest {
 protected:
  void SetUp() override {
    const std::string why = net_.create();
    if (!why.empty()) GTEST_SKIP() << "two-host test skipped: " << why;
    // This process is the Pi's observer: its DDS participant and every child started directly
    // live on the Pi's side.
    ASSERT_TRUE(TwoHostNetwork::enter(net_.pi()));
  }

  /// The shipped profile of a side (start_tracker / start_controller add --domain themselves).
  std::vector<std::string> profile_args(bool pi) const {
    return {"--profiles", source(pi ? "deploy/profiles/pi.xml" : "deploy/profiles/laptop.xml"),
            "--participant-profile", pi ? "ceac_pi" : "ceac_laptop"};
  }
  /// A laptop-side process (ip netns exec replaces itself with the program: pid and signals are
  /// the program's).
  std::unique_ptr<Process> on_laptop(const std::string& exe, std::vector<std::string> args,
                                     const std::string& log) {
    std::vector<std::string> all{"netns", "exec", net_.laptop(), bin(exe)};
    all.insert(all.end(), args.begin(), args.end());
    const auto laptop = profile_args(false);
    all.insert(all.end(), laptop.begin(), laptop.end());
    all.insert(all.end(), {"--domain", domain_arg()});
    return std::make_unique<Process>("/usr/sbin/ip", all, dir_.file(log));
  }

  TwoHostNetwork net_;
};

TEST_F(TwoHosts, LinkFaultsStopTheElbowAndEverythingRecoversWithoutRestarts) {
  // --- the two hosts ---
  const std::string tracker_yaml = dir_.file("tracker.yaml");
  // The tracker PC is the laptop here: the only sender the Pi's tracker accepts. Its rows are
  // stamped on sleeps, not by a clock, so the row-age check is off (as in the loop tests), and
  // the tracker calibrates on the first pose into this test's own file.
  write_file(tracker_yaml,
             "source: udp\nudp:\n  bind: 0.0.0.0\n  port: " + std::to_string(udp_port()) +
                 "\n  allowed_senders: [" + std::string(kLaptopIp) + "/32]\n");
  auto pi_args = profile_args(true);
  auto tracker_args = pi_args;
  tracker_args.insert(tracker_args.end(), {"--config", tracker_yaml, "--calibration-file",
                                           dir_.file("tracker.calibration"),
                                           "--calibrate-on-first-pose", "--max-age", "0"});
  auto controller_args = pi_args;
  controller_args.insert(controller_args.end(), {"--config", source("deploy/controller.yaml")});
  auto controller = start_controller(controller_args);
  auto tracker = start_tracker(tracker_args);
  const std::string db = dir_.file("recording.db");
  auto logger = on_laptop("ceac-logger", {"--db", db}, "logger.log");

  cdds::ParticipantOptions o = options();
  o.profiles_file = source("deploy/profiles/pi.xml");
  o.profile = "ceac_pi";
  cdds::Participant participant(o);
  Collector<cdds::ControllerStateTopic> states(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  const int udp_fd = TwoHostNetwork::udp_socket_in(net_.laptop());
  ASSERT_GE(udp_fd, 0);
  TrackerPc tracker_pc(udp_fd, udp_port());
  auto all_logs = [&] {
    std::string seen = "--- heartbeats seen on the Pi's side ---\n";
    std::map<std::string, size_t> n;
    for (const auto& b : beats.all()) ++n[b.service()];
    for (const auto& [service, count] : n) seen += service + ": " + std::to_string(count) + "\n";
    return logs() + "--- logger ---\n" + logger->log() + seen;
  };

  auto running_since = [&](int64_t t_ns) {
    for (const auto& s : states.all())
      if (s.time_ns() > t_ns && s.status() == msg::CONTROLLER_RUNNING) return true;
    return false;
  };
  // The logger's heartbeats (laptop -> Pi) with `received` growing (Pi -> laptop): both
  // directions of the link carry DDS.
  auto logger_received = [&] { return latest_counters(beats, "ceac-logger")["received"]; };
  ASSERT_TRUE(eventually([&] { return running_since(0); }, 20s)) << all_logs();
  ASSERT_TRUE(eventually([&] { return logger_received() > 100; }, 20s))
      << "the laptop's logger never received the Pi's samples\n"
      << all_logs();
  // The logger watches a stream for gaps once it has seen its period (a few intervals): the 2 Hz
  // heartbeats of the Pi's services need about 2 s of recording before the first fault.
  ASSERT_TRUE(eventually([&] { return heartbeat_writers(db, 5) >= 3; }, 20s))
      << "the logger did not record the Pi's heartbeats\n"
      << all_logs();

  // --- one fault: inject, hold, remove; the figures from the controller's own stamps ---
  auto fault = [&](const std::string& name, const std::function<void()>& inject,
                   const std::function<void()>& remove) {
    FaultFigures f;
    f.reseeds_before = latest_counters(beats, "ceac-controller")["reseeds"];
    f.start_ns = ceac::util::wall_ns();
    inject();
    f.inject_s = (ceac::util::wall_ns() - f.start_ns) * 1e-9;
    std::this_thread::sleep_for(5s);  // the fault's duration, not a wait for a condition
    const size_t logger_beats_before = [&] {
      size_t n = 0;
      for (const auto& b : beats.all()) n += b.service() == "ceac-logger";
      return n;
    }();
    f.end_ns = ceac::util::wall_ns();
    remove();
    EXPECT_TRUE(eventually([&] { return running_since(f.end_ns); }, 10s))
        << name << ": the controller did not resume\n"
        << all_logs();
    // The logger's heartbeats come back over the link (a new one: the count grows); polled
    // every 5 ms, so the figure is within 5 ms.
    EXPECT_TRUE(eventually(
        [&] {
          size_t n = 0;
          for (const auto& b : beats.all()) n += b.service() == "ceac-logger";
          return n > logger_beats_before;
        },
        15s))
        << name << ": the laptop's heartbeats never came back\n"
        << all_logs();
    f.laptop_back_after_end_s = (ceac::util::wall_ns() - f.end_ns) * 1e-9;
    EXPECT_TRUE(eventually(
        [&] { return latest_counters(beats, "ceac-controller")["reseeds"] > f.reseeds_before; },
        5s))
        << name << ": the controller did not re-seed after the outage";
    f.reseeds_after = latest_counters(beats, "ceac-controller")["reseeds"];

    int64_t stop_ns = 0, last_input_ns = 0, resume_ns = 0;
    for (const auto& s : states.all()) {
      if (s.time_ns() <= f.start_ns) {
        if (s.status() == msg::CONTROLLER_RUNNING && s.input_sample_time_ns() != 0)
          last_input_ns = s.input_sample_time_ns();
        continue;
      }
      if (stop_ns == 0 && s.status() != msg::CONTROLLER_RUNNING) stop_ns = s.time_ns();
      if (stop_ns == 0 && s.status() == msg::CONTROLLER_RUNNING && s.input_sample_time_ns() != 0)
        last_input_ns = s.input_sample_time_ns();
      if (resume_ns == 0 && s.time_ns() > f.end_ns && s.status() == msg::CONTROLLER_RUNNING)
        resume_ns = s.time_ns();
    }
    EXPECT_NE(stop_ns, 0) << name << ": the controller never stopped";
    if (stop_ns != 0) {
      f.stop_after_fault_s = (stop_ns - f.start_ns) * 1e-9;
      f.stop_after_input_s = (stop_ns - last_input_ns) * 1e-9;
      EXPECT_LT(stop_ns, f.end_ns) << name << ": stopped only after the fault ended";
    }
    if (resume_ns != 0) f.resume_after_end_s = (resume_ns - f.end_ns) * 1e-9;
    // The stop came within one input deadline of the last input it used (plus a loop period and
    // scheduling), and that input was the last before the fault (or rows in flight).
    EXPECT_LT(f.stop_after_input_s, kDeadlineS + kLoopPeriodS + kSchedulingSlackS) << name;
    // From the fault: the same, once the command that injects it has returned.
    EXPECT_LT(f.stop_after_fault_s, f.inject_s + kDeadlineS + kLoopPeriodS + kSchedulingSlackS)
        << name;
    std::cout << "[two-host] " << name << ": stop " << f.stop_after_fault_s * 1e3
              << " ms after the fault (injected in " << f.inject_s * 1e3 << " ms; "
              << f.stop_after_input_s * 1e3 << " ms after the last input), resume "
              << f.resume_after_end_s * 1e3 << " ms after it ended, laptop heartbeat back within "
              << f.laptop_back_after_end_s << " s, reseeds " << f.reseeds_before << " -> "
              << f.reseeds_after << std::endl;
    return f;
  };

  const FaultFigures down = fault(
      "link down 5 s", [&] { net_.link(false); }, [&] { net_.link(true); });
  const bool have_nft = run("command -v nft").exit_code == 0;
  if (have_nft) {
    fault(
        "100 % loss 5 s", [&] { net_.loss(100); }, [&] { net_.loss(0); });
  } else {
    std::cout << "[two-host] nft missing (Debian package nftables): loss faults not run"
              << std::endl;
  }

  // 10 % loss both ways for 8 s: control continues (stops counted and reported, not asserted:
  // they depend on the draw), DDS stays matched.
  if (have_nft) {
    const uint64_t stops_before = latest_counters(beats, "ceac-controller")["stops"];
    const size_t logger_before = logger_received();
    const int64_t from_ns = ceac::util::wall_ns();
    net_.loss(10);
    std::this_thread::sleep_for(8s);
    net_.loss(0);
    EXPECT_TRUE(eventually([&] { return logger_received() > logger_before + 100; }, 10s));
    EXPECT_TRUE(running_since(from_ns + 8'000'000'000LL) ||
                eventually([&] { return running_since(ceac::util::wall_ns()); }, 5s));
    std::cout << "[two-host] 10 % loss 8 s: controller stops "
              << latest_counters(beats, "ceac-controller")["stops"] - stops_before << std::endl;
  }

  // --- the laptop's view after the faults: the Pi's services are back, none restarted ---
  auto monitor = on_laptop("ceac", {"monitor", "--json", "--duration", "3"}, "monitor.json");
  ASSERT_EQ(monitor->wait(15s), 0) << monitor->log();
  const std::string text = monitor->log();
  const auto json = nlohmann::json::parse(text.substr(text.find('{')));
  std::map<std::string, std::string> status;
  for (const auto& s : json["services"]) status[s["service"]] = s["status"];
  EXPECT_EQ(status["ceac-tracker"], "ok") << text;
  EXPECT_NE(status["ceac-controller"], "missing") << text;
  EXPECT_TRUE(controller->running());
  EXPECT_TRUE(tracker->running());
  EXPECT_TRUE(logger->running());

  // --- the recording: samples before and after each outage; what it holds for the outage ---
  logger->kill(SIGTERM);
  ASSERT_EQ(logger->wait(10s), 0) << logger->log();
  const std::string state_topic = "ceac/controller/state";
  EXPECT_GT(recorded(db, state_topic, 0, down.start_ns), 0);
  EXPECT_GT(recorded(db, state_topic, down.end_ns, INT64_MAX), 0)
      << "nothing recorded after the link came back";
  // The controller's states of the outage itself never crossed the link (best effort): the
  // recording has a hole there (0.2 s margin: samples in flight at the cut).
  EXPECT_EQ(recorded(db, state_topic, down.start_ns + 200'000'000, down.end_ns), 0);
  std::cout << "[two-host] recording: controller states during the link-down outage: "
            << recorded(db, state_topic, down.start_ns, down.end_ns)
            << ", after it: " << recorded(db, state_topic, down.end_ns, INT64_MAX) << std::endl;
  // ... and says so (issue 17): a gap record of the Pi's controller states and of its
  // heartbeats spanning the outage, named by the controller's heartbeats, with samples lost.
  const auto gaps = recorded_gaps(db, down.start_ns, down.end_ns);
  auto spans_outage = [&](const std::string& topic, const std::string& service) {
    for (const auto& g : gaps)
      if (g.kind == "silence" && g.topic == topic && g.service == service &&
          g.start_ns <= down.start_ns + 200'000'000 && g.end_ns >= down.end_ns &&
          g.samples_lost > 0)
        return true;
    return false;
  };
  std::string listed;
  for (const auto& g : gaps) {
    listed += "  " + g.kind + " " + g.topic + " " + g.service + " " +
              std::to_string((g.end_ns - g.start_ns) * 1e-9) + " s, " +
              std::to_string(g.samples_lost) + " lost\n";
  }
  EXPECT_TRUE(spans_outage(state_topic, "ceac-controller")) << "gaps of the outage:\n" << listed;
  EXPECT_TRUE(spans_outage("ceac/health/heartbeat", "ceac-controller")) << "gaps of the outage:\n"
                                                                        << listed;
  std::cout << "[two-host] recording: gap records of the link-down outage:\n" << listed;
}
