// 10,000 random and malformed datagrams: the tracker keeps running, counts them by kind,
// publishes nothing invalid, and the elbow does not move.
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
  ASSERT_TRUE(eventually(
      [&] {
        udp.send(row(good, 100.0 + good * 0.01, 0.0));
        ++good;
        std::this_thread::sleep_for(5ms);
        return angles.size() >= 10;
      },
      10s))
      << logs();
  std::this_thread::sleep_for(100ms);
  const size_t good_published = angles.size();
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
    if (i % 50 == 0) std::this_thread::sleep_for(1ms);  // stay below the socket buffer
  }
  std::this_thread::sleep_for(1500ms);  // heartbeats catch up (every 0.2-0.5 s)
  ASSERT_TRUE(tracker->running()) << logs();

  // Every datagram counted under some rejection kind; nothing new published.
  uint64_t rejected = 0, received = 0;
  for (const auto& b : beats.all()) {
    if (b.service() != "ceac-tracker") continue;
    uint64_t r = 0, rec = 0;
    for (const auto& c : b.counters()) {
      if (c.name().rfind("rejected_", 0) == 0) r += c.value();
      if (c.name() == "received") rec = c.value();
    }
    rejected = std::max(rejected, r);
    received = std::max(received, rec);
  }
  EXPECT_GE(rejected, static_cast<uint64_t>(sent)) << "rejections not counted";
  EXPECT_GE(received, static_cast<uint64_t>(sent + good));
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
