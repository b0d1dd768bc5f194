// ceac-mocap: the bridge logic (counters by kind, transform, config refusals) and the real
// executable fed NatNet datagrams and garbage over UDP on 127.0.0.1, or a CSV recording, with the
// MocapFrames and the heartbeat read back over DDS.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "bridge.hpp"
#include "dds/endpoint.hpp"
#include "mocap_bus.hpp"
#include "mocap_config.hpp"
#include "natnet_packets.hpp"
#include "support.hpp"
#include "util/config.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using ceac::test::natnet_frame;
using ceac::test::NatNetBody;
using namespace std::chrono_literals;

namespace {
const float kHalf = static_cast<float>(std::sqrt(0.5));
// Task frame = mocap frame rotated 90 deg about z, then shifted by (1, 2, 0) m.
const char* kTransformYaml =
    "transform:\n  translation_m: [1.0, 2.0, 0.0]\n  rotation_wxyz: [0.7071067811865476, 0, 0, "
    "0.7071067811865476]\n";

std::string bytes(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

int free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("cannot bind a UDP port on 127.0.0.1");
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

using Bus = ceac::test::MocapBus;
}  // namespace

TEST(MocapBridge, CountsBadDatagramsByKindAndAppliesTipOffsetAndTransform) {
  ceac::mocap::BridgeOptions o;
  o.pen_rigid_body_id = 3;
  o.pen_tip_offset_m = {0.1, 0, 0};
  o.mocap_to_task = ceac::mocap::rigid_from_translation_quaternion(
      {1, 2, 0}, {std::sqrt(0.5), 0, 0, std::sqrt(0.5)}, "test");
  ceac::mocap::Bridge bridge(o);
  // Pen body at (0.1, 0.2, 0.3) with identity orientation: tip (0.2, 0.2, 0.3) in mocap,
  // rotated 90 deg about z -> (-0.2, 0.2, 0.3), shifted -> (0.8, 2.2, 0.3).
  const auto good = natnet_frame(5, {{9, 7, 7, 7}, {3, 0.1f, 0.2f, 0.3f}});
  const auto s = bridge.ingest_datagram(good.data(), good.size(), 123);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->pen_valid);
  EXPECT_EQ(s->frame, 5u);
  EXPECT_EQ(s->sample_time_ns, 123);
  EXPECT_NEAR(s->pen_m.x(), 0.8, 1e-6);
  EXPECT_NEAR(s->pen_m.y(), 2.2, 1e-6);
  EXPECT_NEAR(s->pen_m.z(), 0.3, 1e-6);

  const uint8_t tiny[] = {7};
  EXPECT_FALSE(bridge.ingest_datagram(tiny, sizeof tiny, 0));
  auto liar = good;
  liar.resize(30);  // header still announces the full payload
  EXPECT_FALSE(bridge.ingest_datagram(liar.data(), liar.size(), 0));
  auto cut = liar;
  cut.resize(6);  // a frame number cut in half
  const uint16_t payload = static_cast<uint16_t>(cut.size() - 4);
  std::memcpy(cut.data() + 2, &payload, 2);  // honest header, truncated body
  EXPECT_FALSE(bridge.ingest_datagram(cut.data(), cut.size(), 0));
  auto huge = good;
  const int32_t n = 0x7fffffff;
  std::memcpy(huge.data() + 8, &n, 4);  // marker-set count
  EXPECT_FALSE(bridge.ingest_datagram(huge.data(), huge.size(), 0));
  const uint8_t ping[] = {1, 0, 0, 0};
  EXPECT_FALSE(bridge.ingest_datagram(ping, sizeof ping, 0));
  const auto untracked = natnet_frame(6, {{3, 0.1f, 0.2f, 0.3f, 0, 0, 0, 1, false}});
  const auto u = bridge.ingest_datagram(untracked.data(), untracked.size(), 0);
  ASSERT_TRUE(u);
  EXPECT_FALSE(u->pen_valid);
  EXPECT_TRUE(std::isnan(u->pen_m.x()));
  const auto absent = natnet_frame(7, {{9, 7, 7, 7}});
  ASSERT_TRUE(bridge.ingest_datagram(absent.data(), absent.size(), 0));

  const auto c = bridge.counters().as_map();
  EXPECT_EQ(c.at("datagrams"), 8u);
  EXPECT_EQ(c.at("frames_in"), 3u);
  EXPECT_EQ(c.at("bad_packets"), 4u);
  EXPECT_EQ(c.at("bad_packets_short_header"), 1u);
  EXPECT_EQ(c.at("bad_packets_length_mismatch"), 1u);
  EXPECT_EQ(c.at("bad_packets_truncated"), 1u);
  EXPECT_EQ(c.at("bad_packets_bad_count"), 1u);
  EXPECT_EQ(c.at("other_messages"), 1u);
  EXPECT_EQ(c.at("pen_missing"), 2u);
  EXPECT_EQ(c.at("pen_untracked"), 1u);
}

TEST(MocapConfig, RefusesNonRigidTransformsAndConflictingKeys) {
  using ceac::util::ConfigError;
  EXPECT_THROW(ceac::mocap::rigid_from_translation_quaternion({0, 0, 0}, {2, 0, 0, 0}, "t"),
               ConfigError);
  EXPECT_THROW(
      ceac::mocap::rigid_from_matrix({2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, "t"),
      ConfigError);  // a scale
  const auto T =
      ceac::mocap::rigid_from_matrix({0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 0, 0, 0, 0, 1}, "t");
  EXPECT_TRUE((T * Eigen::Vector3d(0.1, 0.2, 0.3)).isApprox(Eigen::Vector3d(0.8, 2.1, 0.3)));
  ceac::test::TempDir dir;
  ceac::test::write_file(
      dir.file("m.yaml"),
      std::string(kTransformYaml) + "  matrix: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n");
  EXPECT_THROW(ceac::mocap::load_mocap_config(dir.file("m.yaml")), ConfigError);
  ceac::test::write_file(dir.file("typo.yaml"), "natnet:\n  pen_rigid_bodyid: 2\n");
  EXPECT_THROW(ceac::mocap::load_mocap_config(dir.file("typo.yaml")), ConfigError);
  // The shipped file loads.
  EXPECT_NO_THROW(ceac::mocap::load_mocap_config(ceac::test::source("deploy/mocap.yaml")));
}

TEST(MocapService, NatNetOverUdpToDdsSurvivesGarbage) {
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(46);
  const int port = free_udp_port();
  ceac::test::write_file(
      dir.file("mocap.yaml"),
      std::string(kTransformYaml) + "natnet:\n  pen_rigid_body_id: 3\nheartbeat_period_s: 0.1\n");
  Bus bus(domain, "test-mocap");
  ceac::test::Process mocap(
      ceac::test::bin("ceac-mocap"),
      {"--config", dir.file("mocap.yaml"), "--domain", std::to_string(domain), "--source", "natnet",
       "--bind", "127.0.0.1", "--port", std::to_string(port), "--log-level", "debug"},
      dir.file("mocap.log"));
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.frame_reader.matched() > 0; }, 15s))
      << mocap.log();
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return bus.counter("datagrams") == 0 && bus.health.counters().received > 0; }, 5s));

  ceac::test::UdpSender udp(port);
  const auto good = natnet_frame(100, {{9, 7, 7, 7}, {3, 0.1f, 0.2f, 0.3f, 0, 0, 0, 1, true}});
  std::vector<uint8_t> liar(good.begin(), good.begin() + 40);
  std::vector<uint8_t> garbage(300);
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<uint8_t>(i * 37 + 11);
  garbage[0] = 7;  // a frame-of-data id with nonsense behind it
  garbage[1] = 0;
  garbage[2] = 40;
  garbage[3] = 1;  // announces 296 bytes: exactly what follows
  udp.send("\xff");
  udp.send(bytes(liar));
  udp.send(bytes(garbage));
  udp.send(std::string(4, '\0'));  // message id 0 (a connect request): ignored, not bad
  // Frames 100.. : pen tracked, then pen rotated (the tip offset is zero, so no effect), then lost.
  // Each one once the previous has come out (the frame topic keeps the last sample only).
  auto send_frame = [&](const std::vector<uint8_t>& frame) {
    const size_t before = bus.size();
    udp.send(bytes(frame));
    return ceac::test::eventually([&] { return bus.size() > before; }, 5s);
  };
  for (int i = 0; i < 10; ++i)
    ASSERT_TRUE(send_frame(
        natnet_frame(100 + i, {{9, 7, 7, 7}, {3, 0.1f, 0.2f, 0.3f, 0, 0, kHalf, kHalf}})))
        << "frame " << 100 + i << " was not published\n"
        << mocap.log();
  ASSERT_TRUE(send_frame(natnet_frame(110, {{3, 0.1f, 0.2f, 0.3f, 0, 0, 0, 1, false}})))
      << mocap.log();
  ASSERT_TRUE(send_frame(natnet_frame(111, {{9, 7, 7, 7}}))) << mocap.log();

  ASSERT_TRUE(ceac::test::eventually([&] { return bus.size() >= 12; }, 5s))
      << bus.size() << " frames\n"
      << mocap.log();
  {
    std::lock_guard<std::mutex> lock(bus.mutex);
    for (const auto& f : bus.frames) {
      EXPECT_EQ(f.source_id(), "optitrack");
      EXPECT_GE(f.publish_time_ns(), f.sample_time_ns());
      EXPECT_TRUE(std::isnan(f.elbow_deg()));
      if (f.frame() < 110) {
        EXPECT_TRUE(f.pen_valid()) << f.frame();
        // (0.1, 0.2, 0.3) rotated 90 deg about z -> (-0.2, 0.1, 0.3), + (1, 2, 0).
        EXPECT_NEAR(f.pen_m()[0], 0.8, 1e-6);
        EXPECT_NEAR(f.pen_m()[1], 2.1, 1e-6);
        EXPECT_NEAR(f.pen_m()[2], 0.3, 1e-6);
      } else {
        EXPECT_FALSE(f.pen_valid()) << f.frame();
      }
    }
    EXPECT_EQ(bus.frames.back().frame(), 111u);
  }
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.counter("frames_published") == 12; }, 3s))
      << mocap.log();
  EXPECT_EQ(bus.counter("frames_in"), 12u);
  EXPECT_EQ(bus.counter("bad_packets"), 3u);
  EXPECT_EQ(bus.counter("bad_packets_short_header"), 1u);
  EXPECT_EQ(bus.counter("bad_packets_length_mismatch"), 1u);
  EXPECT_EQ(bus.counter("bad_packets_truncated") + bus.counter("bad_packets_bad_count"), 1u);
  EXPECT_EQ(bus.counter("other_messages"), 1u);
  EXPECT_EQ(bus.counter("pen_missing"), 2u);
  EXPECT_TRUE(mocap.running()) << mocap.log();
  mocap.kill(SIGTERM);
  EXPECT_EQ(mocap.wait(), 0) << mocap.log();
}

// --loop over a file that spans 0 s (every row one t_s), or at --speed 0 (as fast as possible),
// would publish without pause, forever: refused at start-up (exit 1), before DDS comes up.
TEST(MocapService, CsvLoopWithoutTimingIsRefused) {
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(46);
  ceac::test::write_file(dir.file("still.csv"), "t_s,pen_x,pen_y,pen_z\n1,0,0,0\n1,0,0,0\n");
  ceac::test::write_file(dir.file("pen.csv"), "t_s,pen_x,pen_y,pen_z\n0,0,0,0\n0.5,0,0,0\n");
  Bus bus(domain, "test-mocap");
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--csv", dir.file("still.csv"), "--loop"},
           {"--csv", dir.file("pen.csv"), "--loop", "--speed", "0"}}) {
    std::vector<std::string> full{"--domain", std::to_string(domain)};
    full.insert(full.end(), args.begin(), args.end());
    ceac::test::Process mocap(ceac::test::bin("ceac-mocap"), full, dir.file("mocap.log"));
    EXPECT_EQ(mocap.wait(10000ms), 1) << mocap.log();
  }
  EXPECT_EQ(bus.size(), 0u);
}

// Port 0 binds a port of the kernel's choosing: a unicast client tells Motive which, a multicast
// listener cannot, so Motive's frames would never arrive. It used to start and wait for ever.
TEST(MocapService, NatNetPortZeroWithoutAServerIsRefused) {
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(47);
  ceac::test::write_file(dir.file("mocap.yaml"), "natnet:\n  bind: 127.0.0.1\n  port: 0\n");
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--config", dir.file("mocap.yaml")},
           {"--source", "natnet", "--bind", "127.0.0.1", "--port", "0"}}) {
    std::vector<std::string> full{"--domain", std::to_string(domain)};
    full.insert(full.end(), args.begin(), args.end());
    ceac::test::Process mocap(ceac::test::bin("ceac-mocap"), full, dir.file("mocap.log"));
    EXPECT_EQ(mocap.wait(10000ms), 1) << mocap.log();
    EXPECT_NE(mocap.log().find("port 0"), std::string::npos) << mocap.log();
  }
}

// --loop at --speed 2: every lap at the same pace, time going on across the wraps (a lap rebased
// on the wall clock came out half as a burst, its times behind the previous lap's).
TEST(MocapService, CsvLoopKeepsThePaceAcrossLaps) {
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(46);
  std::string csv = "t_s,pen_x,pen_y,pen_z\n";
  for (int i = 0; i < 10; ++i) csv += std::to_string(i * 0.02) + ",0,0,0\n";
  ceac::test::write_file(dir.file("pen.csv"), csv);
  Bus bus(domain, "test-mocap");
  ceac::test::Process mocap(
      ceac::test::bin("ceac-mocap"),
      {"--domain", std::to_string(domain), "--csv", dir.file("pen.csv"), "--loop", "--speed", "2"},
      dir.file("mocap.log"));
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.size() >= 35; }, 10s)) << mocap.log();
  mocap.kill(SIGTERM);
  EXPECT_EQ(mocap.wait(), 0) << mocap.log();
  std::lock_guard<std::mutex> lock(bus.mutex);
  // The first frames may go before the bus matched; from the first one heard on, every step
  // is 0.02 s / 2 of sample time (the wraps included).
  for (size_t i = 1; i < 35; ++i)
    EXPECT_NEAR((bus.frames[i].sample_time_ns() - bus.frames[i - 1].sample_time_ns()) * 1e-9, 0.01,
                0.002)
        << "frame " << bus.frames[i].frame();
}

TEST(MocapService, CsvReplayPublishesEveryRow) {
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(46);
  std::string csv = "t_s,pen_x,pen_y,pen_z,pen_valid,elbow_deg\n";
  const int rows = 30;
  for (int i = 0; i < rows; ++i)
    csv += std::to_string(i / 60.0) + "," + std::to_string(0.01 * i) + ",0.2,0.3," +
           (i == 7 ? "0" : "1") + "," + std::to_string(90 + i) + "\n";
  ceac::test::write_file(dir.file("pen.csv"), csv);
  ceac::test::write_file(dir.file("mocap.yaml"), kTransformYaml);
  Bus bus(domain, "test-mocap");
  const auto start = std::chrono::steady_clock::now();
  ceac::test::Process mocap(ceac::test::bin("ceac-mocap"),
                            {"--config", dir.file("mocap.yaml"), "--domain", std::to_string(domain),
                             "--csv", dir.file("pen.csv"), "--speed", "2"},
                            dir.file("mocap.log"));
  ASSERT_EQ(mocap.wait(20000ms), 0) << mocap.log();
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.size() >= rows; }, 2s));
  std::lock_guard<std::mutex> lock(bus.mutex);
  ASSERT_EQ(bus.frames.size(), static_cast<size_t>(rows));
  for (int i = 0; i < rows; ++i) {
    const auto& f = bus.frames[static_cast<size_t>(i)];
    EXPECT_EQ(f.frame(), static_cast<uint64_t>(i));
    EXPECT_EQ(f.source_id(), "replay");
    EXPECT_DOUBLE_EQ(f.elbow_deg(), 90.0 + i);
    if (i == 7) {
      EXPECT_FALSE(f.pen_valid());
      continue;
    }
    ASSERT_TRUE(f.pen_valid()) << i;
    EXPECT_NEAR(f.pen_m()[0], 1.0 - 0.2, 1e-9) << i;
    EXPECT_NEAR(f.pen_m()[1], 2.0 + 0.01 * i, 1e-9) << i;
  }
  // Paced at 2x: 29 intervals of 1/60 s take ~0.24 s; sample times follow the same pace.
  const double span_s =
      (bus.frames.back().sample_time_ns() - bus.frames.front().sample_time_ns()) * 1e-9;
  EXPECT_NEAR(span_s, 29.0 / 60.0 / 2.0, 0.01);
  EXPECT_GT(took_s, 0.2);
}
