// 10,000 random and malformed datagrams: the tracker keeps running, counts them by kind,
// publishes nothing invalid, and the elbow does not move.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <random>

#include "loop_fixture.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

TEST_F(LoopTest, GarbageDatagramsAreCountedAndNeverMoveTheElbow) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::ElbowStateTopic> elbow(participant);
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  auto controller = start_controller();
  auto tracker = start_tracker({"--source", "udp", "--port", std::to_string(udp_port())});
  ASSERT_TRUE(eventually([&] { return angles.matched() > 0 && elbow.size() > 10; }, 10s)) << logs();

  UdpSender udp(udp_port());
  // Good upright samples first (calibration; the time base for "backwards"), until they flow
  // end to end (discovery is not instantaneous on both sides).
  int good = 0;
  ASSERT_TRUE(send_upright_until_flowing(udp, angles, 100.0, 0.01, 10, good)) << logs();
  // Every good row handled by the tracker, and the angle of the last one arrived here: then no
  // earlier one is still in flight. (Not "every published angle arrived": discovery is
  // asymmetric, and the tracker's writer may match this best-effort reader after its first
  // samples, which are then never sent here.)
  std::map<std::string, uint64_t> counted;
  ASSERT_TRUE(eventually(
      [&] {
        counted = latest_counters(beats, "ceac-tracker");
        const auto all = angles.all();
        return counted["received"] >= static_cast<uint64_t>(good) && !all.empty() &&
               all.back().sequence_number() == static_cast<uint64_t>(good - 1);
      },
      10s))
      << "received " << counted["received"] << " of " << good << "\n"
      << logs();
  const size_t good_published = angles.size();
  const uint64_t tracker_published = counted["published"];
  const double flexion_before = elbow.all().back().flexion_deg();

  std::mt19937 rng(42);
  std::uniform_int_distribution<int> byte(0, 255), kind(0, 7), len(0, 1500);
  int sent = 0, jumps = 0;
  double t = 100.0 + good * 0.01;
  for (int i = 0; i < 10000; ++i) {
    std::string d;
    t += 0.001;
    switch (kind(rng)) {
      case 0:  // random bytes
        for (int k = len(rng); k > 0; --k) d.push_back(static_cast<char>(byte(rng)));
        break;
      case 1:  // wrong field count
        d = "1,2,3,4";
        break;
      case 2:  // NaN / Inf
        d = row(1000 + i, t, 5.0);
        d.replace(d.rfind(','), std::string::npos, ",nan");
        break;
      case 3:
        d = std::to_string(1000 + i) + "," + std::to_string(t) + ",inf,1,0,1,0,0,0";
        break;
      case 4:  // degenerate quaternion
        d = std::to_string(1000 + i) + "," + std::to_string(t) + ",0,1.4,0,0,0,0,0";
        break;
      case 5:  // time going backwards
        d = row(1000 + i, 1.0, 20.0);
        break;
      case 6:  // jumps, each far from the one before (a consistent one would be a relocalisation)
        d = row(1000 + i, t, 0.0, (++jumps % 2) ? 3.0 : -3.0);
        break;
      default:  // text garbage
        d = "index,time,x,y,z,qw,qx,qy,qz\n\n,,,,,,,,\nhello world";
        break;
    }
    udp.send(d);
    ++sent;
    // A rate limit (not a synchronisation): stay below the socket buffer.
    if (i % 50 == 0) std::this_thread::sleep_for(1ms);
  }
  // Every datagram counted under some rejection kind (the heartbeat's counters, every 0.2 s).
  ASSERT_TRUE(eventually(
      [&] {
        counted = latest_counters(beats, "ceac-tracker");
        return counted["received"] >= static_cast<uint64_t>(sent + good);
      },
      10s))
      << "received " << counted["received"] << " of " << sent + good << "\n"
      << logs();
  ASSERT_TRUE(tracker->running()) << logs();
  EXPECT_GE(rejected_total(counted), static_cast<uint64_t>(sent)) << "rejections not counted";
  // Nothing new published: neither by the tracker's count nor on the topic.
  EXPECT_EQ(counted["published"], tracker_published);
  const auto published = angles.all();
  for (const auto& a : published) {
    EXPECT_TRUE(std::isfinite(a.phi_deg()));
    EXPECT_NEAR(a.phi_deg(), 0.0, 1e-6) << "a rejected pose was published";
  }
  EXPECT_EQ(published.size(), good_published);

  // The elbow did not move.
  for (const auto& c : commands.all()) EXPECT_EQ(c.extension_velocity_deg_s(), 0.0);
  EXPECT_NEAR(elbow.all().back().flexion_deg(), flexion_before, 1.0);
  EXPECT_TRUE(controller->running());
}

namespace {
ceac::msg::TrunkAngle trunk(const std::string& source, uint64_t seq, double t, double phi) {
  ceac::msg::TrunkAngle a;
  a.source_id(source);
  a.sequence_number(seq);
  a.device_time_s(t);
  a.phi_deg(phi);
  a.valid(true);
  return a;
}
}  // namespace

// Straight onto the controller's input topic: one sample with a huge but finite phi (it used to
// drag phi_ref thousands of degrees off and drive the elbow for seconds), then a second source
// leaning 30 deg (a replay on the live domain, another tracker): neither moves the elbow.
TEST_F(LoopTest, AGarbageAngleOrASecondSourceOnTheBusNeverMovesTheElbow) {
  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  cdds::Writer<cdds::TrunkAngleTopic> angles(participant);
  auto controller = start_controller();
  ASSERT_TRUE(eventually([&] { return angles.matched() > 0 && commands.size() > 10; }, 10s))
      << logs();
  uint64_t seq = 0;
  double t = 50.0;
  auto stand = [&](int n, bool with_intruder) {
    for (int i = 0; i < n; ++i) {
      angles.write(trunk("vive-back", ++seq, t += 0.011, 0.0));
      if (with_intruder) angles.write(trunk("intruder", seq, t, 30.0));
      std::this_thread::sleep_for(11ms);  // the stimulus: a 90 Hz tracker stream
    }
  };
  stand(50, false);  // calibrated upright, following "vive-back"
  commands.clear();
  angles.write(trunk("vive-back", ++seq, t += 0.011, 1e6));
  stand(100, false);
  stand(100, true);
  // The controller consumed the last sample, and its heartbeat counted the refused angle and the
  // intruder's samples (the counters, not the log's wording).
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& c : commands.all())
          if (c.input_sequence_number() == seq) return true;
        return false;
      },
      5s))
      << "no command from the last sample\n"
      << logs();
  std::map<std::string, uint64_t> counters;
  EXPECT_TRUE(eventually(
      [&] {
        counters = latest_counters(beats, "ceac-controller");
        return counters["input_refused"] >= 1 && counters["input_foreign_source"] >= 50;
      },
      5s))
      << "input_refused " << counters["input_refused"] << ", input_foreign_source "
      << counters["input_foreign_source"] << "\n"
      << logs();
  ASSERT_GT(commands.size(), 100u) << logs();
  for (const auto& c : commands.all())
    ASSERT_EQ(c.extension_velocity_deg_s(), 0.0) << "the elbow was driven\n" << logs();
}

// The controller's log goes to a pipe nobody reads (a suspended launcher): once the pipe is
// full, every log call used to block the loop, and then the watchdog in its own log call. The
// loop must keep running, whatever the log does.
TEST_F(LoopTest, AFullLogPipeNeverStallsTheLoop) {
  const std::string fifo = dir_.file("stalled.log");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  const int read_end = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);  // opened, never read
  ASSERT_GE(read_end, 0);
  cdds::Participant participant(options());
  Collector<cdds::ElbowCommandTopic> commands(participant);
  Collector<cdds::ControllerStateTopic> states(participant);
  cdds::Writer<cdds::ControllerParametersTopic> params(participant);
  Process controller(bin("ceac-controller"), {"--domain", domain_arg(), "--sim"}, fifo);
  ASSERT_TRUE(eventually([&] { return params.matched() > 0 && commands.size() > 10; }, 10s));
  // Refused requests are logged with their 4 KB mode: 100 of them overfill the 64 KB pipe.
  ceac::msg::ControllerParameters bad;
  bad.mode(std::string(4096, 'x'));
  bad.deadzone_deg(2.0);
  bad.cutoff_hz(0.1);
  bad.gain_per_s(3.0);
  for (int i = 1; i <= 100; ++i) {
    bad.request_id(i);
    params.write(bad);
    std::this_thread::sleep_for(2ms);  // a rate limit: the writer's history is not a queue
  }
  // Every request handled (so every refusal logged into the full pipe): a loop blocked in its log
  // never gets there.
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = states.all();
        return !all.empty() && all.back().parameters_request_id() == 100u;
      },
      10s))
      << "the loop did not handle the 100 requests (stalled behind its log?)";
  commands.clear();
  // The subject of the test, not a synchronisation: how many commands the loop sends in 1 s.
  std::this_thread::sleep_for(1s);
  // The loop runs at >= 200 Hz: its own commands (sequence > 0; the watchdog's have none).
  size_t from_the_loop = 0;
  for (const auto& c : commands.all())
    if (c.sequence_number() > 0) ++from_the_loop;
  EXPECT_GT(from_the_loop, 100u) << "the loop stalled behind its log";
  EXPECT_TRUE(controller.running());
  ::close(read_end);
}

TEST_F(LoopTest, AnOutOfRangeDeadlineIsRefusedByName) {
  for (const char* bad : {"100", "inf", "0"}) {
    // (timeout: a controller that accepted the value would run until stopped)
    const auto r = run("timeout 10 " + bin("ceac-controller") + " --sim --domain " + domain_arg() +
                       " --deadline " + bad);
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_NE(r.output.find("--deadline"), std::string::npos) << r.output;
  }
}

// The tracker's clock resets (or one row carries a wild time): the stream used to be rejected
// for good. A datagram sent twice used to be published twice (the controller re-seeded on dt=0).
TEST_F(LoopTest, TheTrackerSurvivesAClockResetAndPublishesADuplicateOnce) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  auto tracker = start_tracker({"--source", "udp", "--port", std::to_string(udp_port())});
  UdpSender udp(udp_port());
  int i = 0;
  ASSERT_TRUE(send_upright_until_flowing(udp, angles, 1000.0, 0.011, 5, i)) << logs();
  const std::string twice = row(i, 1000.0 + i * 0.011, 0.0);
  udp.send(twice);
  udp.send(twice);
  ++i;
  udp.send(row(i, 1e12, 0.0));  // a wild time stamp
  // Then the tracker PC restarts: its old time base goes quiet (a new base is taken only after
  // validation.rebase_silence_s, so that replays between live rows never become one), and its
  // clock starts again at 0.
  std::this_thread::sleep_for(150ms);
  for (int k = 0; k < 20; ++k) {
    udp.send(row(i + k, k * 0.011, 0.0));
    std::this_thread::sleep_for(5ms);  // the stimulus: a tracker stream, not a synchronisation
  }
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = angles.all();
        return !all.empty() && all.back().device_time_s() < 1.0;
      },
      5s))
      << "the stream did not recover after the clock reset\n"
      << logs();
  // The last row came out: the tracker handles rows in order, so what it published before is
  // here too.
  const double last_device_time_s = 19 * 0.011;
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& a : angles.all())
          if (std::fabs(a.device_time_s() - last_device_time_s) < 1e-9) return true;
        return false;
      },
      5s))
      << "the last row was not published\n"
      << logs();
  size_t copies = 0;
  for (const auto& a : angles.all()) {
    EXPECT_LT(a.device_time_s(), 1e11) << "the wild time stamp was published";
    if (std::fabs(a.device_time_s() - (1000.0 + (i - 1) * 0.011)) < 1e-9) ++copies;
  }
  EXPECT_EQ(copies, 1u);
}

TEST_F(LoopTest, ASecondTrackerOnTheSamePortRefusesToStart) {
  cdds::Participant participant(options());
  Collector<cdds::HeartbeatTopic> beats(participant);
  auto first = start_tracker({"--source", "udp", "--port", std::to_string(udp_port())});
  // The tracker opens its port before it starts its heartbeat: a beat means the port is taken.
  ASSERT_TRUE(eventually([&] { return beats.size() > 0; }, 10s)) << logs();
  const auto second = run("timeout 10 " + bin("ceac-tracker") + " --source udp --port " +
                          std::to_string(udp_port()) + " --domain " + domain_arg());
  EXPECT_NE(second.exit_code, 0);
  EXPECT_NE(second.output.find(std::to_string(udp_port())), std::string::npos) << second.output;
}
