// Issue 16, findings 6-9: the tracker's input integrity, through the real ceac-tracker,
// ceac-controller and `ceac calibrate` processes on loopback.
#include <cmath>
#include <csignal>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "loop_fixture.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {

/// Datagrams to the tracker from a chosen loopback address (127.0.0.x).
class SenderFrom {
 public:
  SenderFrom(const char* from_ip, int port) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    inet_pton(AF_INET, from_ip, &a.sin_addr);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0)
      throw std::runtime_error(std::string("cannot bind a UDP socket to ") + from_ip);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~SenderFrom() { close(fd_); }
  void send(const std::string& d) const {
    sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof(to_));
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

}  // namespace

class TrackerIntegrity : public LoopTest {
 protected:
  /// The sender's clock: its rows are stamped with real time (s), as a tracker PC's are, so that
  /// their age against arrival is what it is.
  double clock_s() const {
    return 100.0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  /// Upright rows on the sender's clock (5 ms apart) until `want` angles have arrived.
  template <typename Send>
  bool flowing(Send send, const Collector<cdds::TrunkAngleTopic>& angles, size_t want, int& sent) {
    return eventually(
        [&] {
          send(row(sent++, clock_s(), 0.0));
          std::this_thread::sleep_for(5ms);
          return angles.size() >= want;
        },
        10s);
  }
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();

  std::string cal_file() const { return dir_.file("state/tracker-vive-back.calibration"); }
  /// A tracker that keeps its calibration in cal_file() and waits for `ceac calibrate`.
  std::unique_ptr<Process> start_kept_tracker() {
    return start_tracker({"--source", "udp", "--port", std::to_string(udp_port()),
                          "--calibration-file", cal_file(), "--max-age", "0.05"});
  }
  std::string calibrate_cmd(double timeout_s = 5.0) const {
    return bin("ceac") + " calibrate --domain " + domain_arg() + " --timeout " +
           std::to_string(timeout_s);
  }
  /// Runs `ceac calibrate` while rows of `phi_deg` keep streaming (the participant stands
  /// there): the tracker calibrates on the next pose after the request.
  CommandResult calibrate_while_streaming(const UdpSender& udp, uint64_t& index, double phi_deg) {
    std::atomic<bool> done{false};
    std::thread stream([&] {
      while (!done) {
        udp.send(row(index++, clock_s(), phi_deg));
        std::this_thread::sleep_for(11ms);  // the stimulus: a 90 Hz tracker stream
      }
    });
    CommandResult r = run(calibrate_cmd());
    done = true;
    stream.join();
    return r;
  }
};

// Finding 6: a restarted tracker re-calibrated on the participant's lean with the same
// calibration_id (1), so standing upright then read -17 deg and the elbow flexed on its own.
TEST_F(TrackerIntegrity, ARestartKeepsTheCalibrationAndNeverTakesASilentNewZero) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  auto tracker = start_kept_tracker();
  UdpSender udp(udp_port());
  uint64_t index = 0;
  // Nothing stored: poses flow, but no valid angle until told to calibrate.
  ASSERT_TRUE(eventually(
      [&] {
        udp.send(row(index++, clock_s(), 0.0));
        std::this_thread::sleep_for(5ms);
        return angles.size() >= 20;
      },
      10s))
      << logs();
  for (const auto& a : angles.all()) {
    EXPECT_FALSE(a.valid()) << "calibrated silently on a pose";
    EXPECT_EQ(a.calibration_id(), 0u);
  }
  // `ceac calibrate` while standing upright: exit 0, and the new id is what the tracker uses.
  const auto cal = calibrate_while_streaming(udp, index, 0.0);
  ASSERT_EQ(cal.exit_code, 0) << cal.output << logs();
  ASSERT_TRUE(eventually([&] { return angles.all().back().valid(); }, 5s)) << logs();
  const uint32_t id = angles.all().back().calibration_id();
  EXPECT_NE(id, 0u);
  EXPECT_NE(cal.output.find(std::to_string(id)), std::string::npos) << cal.output;
  ASSERT_TRUE(std::filesystem::exists(cal_file()));

  // Restart while the participant leans 17 deg: the stored zero, the same id, phi = 17.
  tracker->kill(SIGTERM);
  ASSERT_EQ(tracker->wait(), 0) << logs();
  angles.clear();
  tracker = start_kept_tracker();
  ASSERT_TRUE(eventually(
      [&] {
        udp.send(row(index++, clock_s(), 17.0));
        std::this_thread::sleep_for(5ms);
        return angles.size() >= 20;
      },
      10s))
      << logs();
  for (const auto& a : angles.all()) {
    ASSERT_TRUE(a.valid()) << logs();
    EXPECT_EQ(a.calibration_id(), id) << "a restart took a new calibration";
    EXPECT_NEAR(a.phi_deg(), 17.0, 0.01) << "the restart re-zeroed on the lean";
  }

  // The stored calibration lost: after a restart, invalid until calibrated again, never zeroed.
  tracker->kill(SIGTERM);
  ASSERT_EQ(tracker->wait(), 0) << logs();
  std::filesystem::remove(cal_file());
  angles.clear();
  tracker = start_kept_tracker();
  ASSERT_TRUE(eventually(
      [&] {
        udp.send(row(index++, clock_s(), 17.0));
        std::this_thread::sleep_for(5ms);
        return angles.size() >= 20;
      },
      10s))
      << logs();
  for (const auto& a : angles.all()) EXPECT_FALSE(a.valid()) << "a silent new zero";
  // Calibrating again gives an id never used before.
  const auto again = calibrate_while_streaming(udp, index, 0.0);
  ASSERT_EQ(again.exit_code, 0) << again.output << logs();
  ASSERT_TRUE(eventually([&] { return angles.all().back().valid(); }, 5s)) << logs();
  EXPECT_NE(angles.all().back().calibration_id(), id);
  EXPECT_NE(angles.all().back().calibration_id(), 0u);
}

TEST_F(TrackerIntegrity, CeacCalibrateFailsWhenNoTrackerAnswers) {
  const auto start = std::chrono::steady_clock::now();
  const auto r = run(calibrate_cmd(1.0));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_LT(std::chrono::steady_clock::now() - start, 8s);
  // A tracker that hears no poses cannot confirm either.
  auto tracker = start_kept_tracker();
  const auto r2 = run(calibrate_cmd(2.0));
  EXPECT_NE(r2.exit_code, 0) << r2.output;
}

// Finding 7: after a 1 s stall of the tracker (SIGSTOP/SIGCONT) the queued rows were published
// at once with fresh stamps and drove the elbow at 16-19 deg/s.
TEST_F(TrackerIntegrity, RowsQueuedDuringAStallAreNeverPublishedAsValid) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  auto controller = start_controller();
  auto tracker =
      start_tracker({"--source", "udp", "--port", std::to_string(udp_port()), "--calibration-file",
                     "none", "--calibrate-on-first-pose", "--max-age", "0.05"});
  ASSERT_TRUE(eventually([&] { return angles.matched() > 0 && commands.size() > 10; }, 10s))
      << logs();
  UdpSender udp(udp_port());
  auto send = [&](const std::string& d) { udp.send(d); };
  int sent = 0;
  ASSERT_TRUE(flowing(send, angles, 20, sent)) << logs();
  for (int k = 0; k < 30; ++k, ++sent) {  // a steady 100 Hz stream before the stall
    udp.send(row(sent, clock_s(), 0.0));
    std::this_thread::sleep_for(10ms);
  }
  // Stopped for 1 s while the participant leans to 20 deg: the rows queue in its socket.
  tracker->kill(SIGSTOP);
  const int stall_from = sent;
  for (int k = 0; k < 100; ++k, ++sent) {
    udp.send(row(sent, clock_s(), 0.2 * k));
    std::this_thread::sleep_for(10ms);  // the stimulus: 100 Hz while stalled
  }
  const int stall_to = sent;
  commands.clear();
  tracker->kill(SIGCONT);
  // Then the participant holds the lean.
  for (int k = 0; k < 50; ++k, ++sent) {
    udp.send(row(sent, clock_s(), 20.0));
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& c : commands.all())
          if (c.input_sequence_number() == static_cast<uint64_t>(sent - 1)) return true;
        return false;
      },
      5s))
      << logs();
  size_t stale_published = 0;
  for (const auto& a : angles.all())
    if (a.valid() && a.sequence_number() >= static_cast<uint64_t>(stall_from) &&
        a.sequence_number() < static_cast<uint64_t>(stall_to - 5))
      ++stale_published;
  EXPECT_EQ(stale_published, 0u) << "rows queued during the stall were published as valid";
  for (const auto& c : commands.all())
    EXPECT_EQ(c.extension_velocity_deg_s(), 0.0) << "the elbow moved after the stall";
}

// Finding 7, the link's variant: the sender's kernel flushes 1 s of queued datagrams at once.
TEST_F(TrackerIntegrity, DatagramsFlushedAtOnceAfterALinkOutageDoNotMoveTheElbow) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  auto controller = start_controller();
  auto tracker =
      start_tracker({"--source", "udp", "--port", std::to_string(udp_port()), "--calibration-file",
                     "none", "--calibrate-on-first-pose", "--max-age", "0.05"});
  ASSERT_TRUE(eventually([&] { return angles.matched() > 0 && commands.size() > 10; }, 10s))
      << logs();
  UdpSender udp(udp_port());
  auto send = [&](const std::string& d) { udp.send(d); };
  int sent = 0;
  ASSERT_TRUE(flowing(send, angles, 20, sent)) << logs();
  for (int k = 0; k < 30; ++k, ++sent) {
    udp.send(row(sent, clock_s(), 0.0));
    std::this_thread::sleep_for(10ms);
  }
  // The link is down for 1 s while the participant leans: the sender stamps its rows (10 ms
  // apart on its clock), and they all arrive at once when the link is back.
  const int outage_from = sent;
  std::vector<std::string> queued;
  const double outage_start = clock_s();
  for (int k = 0; k < 100; ++k, ++sent)
    queued.push_back(row(sent, outage_start + 0.01 * k, 0.2 * k));
  std::this_thread::sleep_for(1s);  // the outage (the stimulus)
  commands.clear();
  for (const auto& r : queued) udp.send(r);
  for (int k = 0; k < 50; ++k, ++sent) {
    udp.send(row(sent, clock_s(), 20.0));
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& c : commands.all())
          if (c.input_sequence_number() == static_cast<uint64_t>(sent - 1)) return true;
        return false;
      },
      5s))
      << logs();
  size_t stale_published = 0;
  for (const auto& a : angles.all())
    if (a.valid() && a.sequence_number() >= static_cast<uint64_t>(outage_from) &&
        a.sequence_number() < static_cast<uint64_t>(outage_from) + 90)
      ++stale_published;
  EXPECT_EQ(stale_published, 0u);
  for (const auto& c : commands.all())
    EXPECT_EQ(c.extension_velocity_deg_s(), 0.0) << "the flushed rows moved the elbow";
  std::map<std::string, uint64_t> counters;
  EXPECT_TRUE(eventually(
      [&] {
        counters = latest_counters(beats, "ceac-tracker");
        return counters["rejected_stale"] >= 80;
      },
      5s))
      << counters["rejected_stale"];
}

// Finding 8: three old rows in consistent order passed as a new time base; 20,000 replays during
// a lean changed the elbow path.
TEST_F(TrackerIntegrity, ReplaysDuringALeanNeverBecomeTheTimeBase) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  auto tracker =
      start_tracker({"--source", "udp", "--port", std::to_string(udp_port()), "--calibration-file",
                     "none", "--calibrate-on-first-pose", "--max-age", "0.05"});
  UdpSender udp(udp_port());
  auto send = [&](const std::string& d) { udp.send(d); };
  int sent = 0;
  const double t0 = clock_s();
  ASSERT_TRUE(flowing(send, angles, 10, sent)) << logs();
  int replays = 0;
  for (int k = 0; k < 150; ++k, ++sent) {  // a lean to 15 deg, with three replays per row
    udp.send(row(sent, clock_s(), 0.1 * k));
    for (int j = 0; j < 3; ++j, ++replays)
      udp.send(row(1000000 + replays, t0 + 0.001 * j + 0.01 * (k % 5), 0.0));
    std::this_thread::sleep_for(11ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = angles.all();
        return !all.empty() && all.back().sequence_number() == static_cast<uint64_t>(sent - 1);
      },
      5s))
      << logs();
  double last_t = -1;
  for (const auto& a : angles.all()) {
    EXPECT_LT(a.sequence_number(), 1000000u) << "a replayed row was published";
    EXPECT_GT(a.device_time_s(), last_t) << "the time base went back";
    last_t = a.device_time_s();
  }
  EXPECT_NEAR(angles.all().back().phi_deg(), 14.9, 0.01);
  std::map<std::string, uint64_t> counters;
  EXPECT_TRUE(eventually(
      [&] {
        counters = latest_counters(beats, "ceac-tracker");
        return counters["rejected_time_backwards"] >= static_cast<uint64_t>(replays);
      },
      5s))
      << counters["rejected_time_backwards"] << " of " << replays;
}

// Finding 9: an index of -4e18 or 2^64 was accepted as 0; any host reaching the port drove the
// elbow; 64 KiB datagrams of short rows held valid rows back.
TEST_F(TrackerIntegrity, IndicesSendersAndBigDatagramsAreRefusedAndCounted) {
  write_file(dir_.file("tracker.yaml"),
             "udp:\n  allowed_senders: [127.0.0.2]\ncalibration:\n  file: none\n"
             "  on_missing: first_pose\n");
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  auto controller = start_controller();
  auto tracker = start_tracker({"--config", dir_.file("tracker.yaml"), "--source", "udp", "--port",
                                std::to_string(udp_port())});
  ASSERT_TRUE(eventually([&] { return angles.matched() > 0 && commands.size() > 10; }, 10s))
      << logs();
  SenderFrom lab("127.0.0.2", udp_port()), intruder("127.0.0.1", udp_port());
  auto send = [&](const std::string& d) { lab.send(d); };
  int sent = 0;
  const double t0 = clock_s();
  ASSERT_TRUE(flowing(send, angles, 10, sent)) << logs();
  commands.clear();
  // Short rows packed into 64 KiB datagrams, from the allowed sender.
  std::string big;
  while (big.size() < 60000) big += "1,2,3\n";
  int intruded = 0, bad_index = 0, bigs = 0;
  for (int k = 0; k < 200; ++k, ++sent) {
    const double t = clock_s();
    lab.send(row(sent, t, 0.0));
    if (k % 2 == 0) {  // 20 deg rows at 45 Hz from another host, on the live time base
      intruder.send(row(sent, t + 0.001, 20.0));
      ++intruded;
    }
    if (k % 10 == 0) {
      lab.send("-4e18," + std::to_string(t + 0.002) + ",0,1.4,0,1,0,0,0");
      lab.send("18446744073709551616," + std::to_string(t + 0.003) + ",0,1.4,0,1,0,0,0");
      bad_index += 2;
    }
    if (k % 4 == 0) {
      lab.send(big);
      ++bigs;
    }
    std::this_thread::sleep_for(11ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = angles.all();
        return !all.empty() && all.back().sequence_number() == static_cast<uint64_t>(sent - 1);
      },
      5s))
      << logs();
  std::map<std::string, uint64_t> counters;
  EXPECT_TRUE(eventually(
      [&] {
        counters = latest_counters(beats, "ceac-tracker");
        return counters["rejected_sender"] >= static_cast<uint64_t>(intruded) &&
               counters["rejected_index"] >= static_cast<uint64_t>(bad_index) &&
               counters["rejected_datagram_rows"] >= static_cast<uint64_t>(bigs);
      },
      5s))
      << "sender " << counters["rejected_sender"] << " index " << counters["rejected_index"]
      << " rows " << counters["rejected_datagram_rows"];
  int64_t worst_ns = 0;
  for (const auto& a : angles.all()) {
    EXPECT_NEAR(a.phi_deg(), 0.0, 1e-6) << "the intruder's row was published";
    // A refused index used to be published as sequence 0 (only the first lab row has it).
    EXPECT_FALSE(a.sequence_number() == 0 && a.device_time_s() > t0 + 0.001)
        << "a row with a bad index was published as 0";
    worst_ns = std::max(worst_ns, a.publish_time_ns() - a.sample_time_ns());
  }
  // Valid rows are not held back behind the big datagrams (it was 360 ms).
  EXPECT_LT(worst_ns, 50'000'000) << "a valid row waited " << worst_ns / 1e6 << " ms";
  for (const auto& c : commands.all())
    EXPECT_EQ(c.extension_velocity_deg_s(), 0.0) << "the elbow moved";
}
