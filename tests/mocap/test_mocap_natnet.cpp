// ceac-mocap (the real executable) against a fake Motive 3.x on 127.0.0.1 (fake_motive.hpp) in
// unicast: it must connect on the command port, keep the link alive, learn the 4.1 bitstream from
// the server's reply, find the pen by name in the model definitions and publish the pen tip in the
// task frame on DDS, with the handshake counted in its heartbeat.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <mutex>
#include <stdexcept>

#include "dds/endpoint.hpp"
#include "fake_motive.hpp"
#include "mocap_bus.hpp"
#include "support.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using namespace std::chrono_literals;

namespace {
using Bus = ceac::test::MocapBus;
}  // namespace

TEST(MocapNatNet, UnicastMotive3ConnectsFindsThePenByNameAndPublishes) {
  ceac::test::FakeMotive::Options so;
  so.version = {4, 1};  // Motive 3.1's default bitstream
  so.bodies = {{"Board", 4}, {"Pen", 7}};
  so.frame_bodies = {{4, 9.f, 9.f, 9.f}, {7, 0.1f, 0.2f, 0.3f}};
  ceac::test::FakeMotive motive(so);
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(145);
  ceac::test::write_file(dir.file("mocap.yaml"),
                         "natnet:\n  bind: 127.0.0.1\n  port: 0\n  server_address: 127.0.0.1\n"
                         "  command_port: " +
                             std::to_string(motive.command_port()) +
                             "\n  keepalive_period_s: 0.1\n  pen_rigid_body_name: Pen\n"
                             "transform:\n  translation_m: [1.0, 2.0, 0.0]\n"
                             "heartbeat_period_s: 0.1\n");
  Bus bus(domain, "test-mocap-natnet");
  ceac::test::Process mocap(ceac::test::bin("ceac-mocap"),
                            {"--config", dir.file("mocap.yaml"), "--domain", std::to_string(domain),
                             "--log-level", "debug"},
                            dir.file("mocap.log"));
  // Motive drops a unicast client silent for 300 ms: frames for 2 s need the keep-alives.
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.valid() >= 20; }, 15s)) << mocap.log();
  const size_t at = bus.valid();
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.valid() >= at + 100; }, 5s)) << mocap.log();
  {
    std::lock_guard<std::mutex> lock(bus.mutex);
    const auto& f = bus.frames.back();
    ASSERT_TRUE(f.pen_valid());
    EXPECT_NEAR(f.pen_m()[0], 1.1, 1e-6);  // the body named Pen (id 7), + (1, 2, 0)
    EXPECT_NEAR(f.pen_m()[1], 2.2, 1e-6);
    EXPECT_NEAR(f.pen_m()[2], 0.3, 1e-6);
  }
  ASSERT_TRUE(
      ceac::test::eventually([&] { return bus.counter("natnet_keepalives_sent") >= 10; }, 5s))
      << mocap.log();
  EXPECT_EQ(bus.counter("natnet_server_infos"), 1u);
  EXPECT_GE(bus.counter("natnet_model_defs"), 1u);
  EXPECT_EQ(bus.counter("bad_packets"), 0u);
  EXPECT_EQ(motive.connects, 1);
  EXPECT_GE(motive.keepalives, 10);
  mocap.kill(SIGTERM);
  EXPECT_EQ(mocap.wait(), 0) << mocap.log();
}

TEST(MocapNatNet, ListenOnlyDefaultsReadMotive3Frames) {
  // The shipped defaults (no server address, version auto) and Motive 3.x's frames: 4.1 and 4.2
  // (section byte counts, assets, precision timestamp) as well as 3.1, none refused.
  ceac::test::TempDir dir;
  const int domain = ceac::test::test_domain(145);
  const int port = [] {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
      throw std::runtime_error("cannot bind a UDP port on 127.0.0.1");
    socklen_t len = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(fd);
    return static_cast<int>(ntohs(a.sin_port));
  }();
  ceac::test::write_file(dir.file("mocap.yaml"),
                         "natnet:\n  pen_rigid_body_id: 2\nheartbeat_period_s: 0.1\n");
  Bus bus(domain, "test-mocap-natnet");
  ceac::test::Process mocap(ceac::test::bin("ceac-mocap"),
                            {"--config", dir.file("mocap.yaml"), "--domain", std::to_string(domain),
                             "--bind", "127.0.0.1", "--port", std::to_string(port)},
                            dir.file("mocap.log"));
  ASSERT_TRUE(ceac::test::eventually([&] { return bus.frame_reader.matched() > 0; }, 15s))
      << mocap.log();
  // The heartbeat says its writers are up; a best-effort frame may still be lost while
  // discovery completes, so each version is resent (new frame number) until one comes out.
  ASSERT_TRUE(
      ceac::test::eventually([&] { return bus.counter("datagrams") == 0 && bus.heard(); }, 15s))
      << mocap.log();
  ceac::test::UdpSender udp(port);
  int32_t n = 0;
  for (const ceac::test::Bitstream v :
       {ceac::test::Bitstream{4, 1}, ceac::test::Bitstream{4, 2}, ceac::test::Bitstream{3, 1}}) {
    ceac::test::NatNetFrameExtras x;
    x.full = true;  // every section, an asset included
    const size_t before = bus.valid();
    bool published = false;
    for (int attempt = 0; attempt < 20 && !published; ++attempt) {
      const auto frame =
          ceac::test::natnet_frame(++n, {{4, 9.f, 9.f, 9.f}, {2, 0.1f, 0.2f, 0.3f}}, v, x);
      udp.send(std::string(frame.begin(), frame.end()));
      published = ceac::test::eventually([&] { return bus.valid() > before; }, 250ms);
    }
    EXPECT_TRUE(published) << "NatNet " << v.major << "." << v.minor << " frame not published\n"
                           << mocap.log();
  }
  ASSERT_TRUE(ceac::test::eventually(
      [&] { return bus.counter("frames_in") == static_cast<uint64_t>(n); }, 3s))
      << mocap.log();
  EXPECT_EQ(bus.counter("bad_packets"), 0u);
  mocap.kill(SIGTERM);
  EXPECT_EQ(mocap.wait(), 0) << mocap.log();
}
