// The NatNet client against a fake Motive on 127.0.0.1 (fake_motive.hpp) that streams in unicast
// only to a client that sent NAT_CONNECT and keeps sending keep-alives: the handshake, the
// keep-alives, the version from the server's reply, a requested version, and the pen rigid body
// chosen by name through the model definitions.
#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "bridge.hpp"
#include "fake_motive.hpp"
#include "mocap/natnet_client.hpp"
#include "mocap_config.hpp"
#include "status_testing.hpp"
#include "support.hpp"
#include "util/config.hpp"

using ceac::hw::mocap::NatNetClient;
using ceac::hw::mocap::NatNetClientOptions;
using ceac::hw::mocap::NatNetVersion;
using ceac::test::FakeMotive;
using ceac::test::IsOk;
using Clock = std::chrono::steady_clock;

namespace {
NatNetClientOptions options_for(const FakeMotive& server) {
  NatNetClientOptions o;
  o.server_address = "127.0.0.1";
  o.command_port = server.command_port();
  o.bind_address = "127.0.0.1";
  o.data_port = 0;
  o.keepalive_period_s = 0.1;
  o.retry_period_s = 0.2;
  return o;
}

/// Frames of data received within [from_s, to_s) after the call, parsed by a bridge.
struct Received {
  int datagrams = 0, frames = 0, pen_valid = 0;
};
Received receive_for(NatNetClient& client, ceac::mocap::Bridge* bridge, double from_s,
                     double to_s) {
  Received r;
  std::vector<uint8_t> buf(65536);
  const auto start = Clock::now();
  uint64_t defs_seen = 0;
  while (true) {
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    if (t >= to_s) break;
    const long n = client.receive(buf.data(), buf.size(), 0.02);
    if (bridge) {
      bridge->set_natnet_version(client.version());
      if (client.model_defs_generation() != defs_seen) {
        defs_seen = client.model_defs_generation();
        bridge->set_model_defs(*client.model_defs());
      }
    }
    if (n < 0 || t < from_s) continue;
    ++r.datagrams;
    if (bridge) {
      const auto s = bridge->ingest_datagram(buf.data(), static_cast<size_t>(n), 0);
      if (s) ++r.frames;
      if (s && s->pen_valid) ++r.pen_valid;
    }
  }
  return r;
}
}  // namespace

TEST(NatNetClient, UnicastStreamsOnlyToAClientThatConnectsAndKeepsItAlive) {
  FakeMotive server({});
  {
    // As before: only listening, no NAT_CONNECT. A unicast Motive sends such a client nothing.
    NatNetClientOptions passive = options_for(server);
    passive.server_address.clear();
    NatNetClient client(passive);
    EXPECT_FALSE(client.handshake());
    EXPECT_EQ(receive_for(client, nullptr, 0.0, 0.5).datagrams, 0);
    EXPECT_EQ(server.connects, 0);
    EXPECT_EQ(server.frames_sent, 0);
  }
  NatNetClient client(options_for(server));
  ceac::mocap::BridgeOptions bo;
  bo.natnet_version = std::nullopt;  // auto
  bo.pen_rigid_body_id = 2;
  ceac::mocap::Bridge bridge(bo);
  // 1.5 s is five times the server's 300 ms drop-out: frames keep coming only thanks to the
  // keep-alives (100 Hz for 1.3 s after the first 0.2 s: ~130 when idle, 82 measured under a
  // loaded ctest -j2; without keep-alives at most ~10 before the drop-out).
  const Received r = receive_for(client, &bridge, 0.2, 1.5);
  EXPECT_EQ(server.connects, 1);
  EXPECT_GE(server.keepalives, 10);
  EXPECT_GE(r.frames, 40);
  EXPECT_EQ(r.frames, r.datagrams);  // replies were consumed by the client, not the bridge
  EXPECT_EQ(r.pen_valid, r.frames);
  EXPECT_EQ(bridge.counters().bad_packets, 0u);
  ASSERT_TRUE(client.server_info());
  EXPECT_EQ(client.server_info()->application, "Motive");
  ASSERT_TRUE(client.version());
  EXPECT_EQ(*client.version(), (NatNetVersion{4, 1}));  // from the server's replies
  EXPECT_GE(server.bitstream_requests, 1);
  EXPECT_EQ(client.counters().at("natnet_server_infos"), 1u);
}

TEST(NatNetClient, WithoutKeepAlivesAUnicastStreamStops) {
  FakeMotive server({});
  NatNetClientOptions o = options_for(server);
  o.keepalive_period_s = 5.0;  // far slower than the server's 300 ms drop-out
  NatNetClient client(o);
  ceac::mocap::Bridge bridge({});
  EXPECT_GT(receive_for(client, nullptr, 0.0, 0.25).datagrams, 2);  // streaming after connect
  EXPECT_EQ(receive_for(client, nullptr, 0.4, 0.9).datagrams, 0);   // dropped
}

TEST(NatNetClient, AfterMotiveRestartsTheClientConnectsAgain) {
  FakeMotive server({});
  NatNetClientOptions o = options_for(server);
  o.reconnect_after_s = 0.4;
  NatNetClient client(o);
  EXPECT_GT(receive_for(client, nullptr, 0.0, 0.4).datagrams, 5);
  server.forget_client();  // Motive restarted: it streams to nobody
  // Silence for 0.4 s, then NAT_CONNECT again (retry 0.2 s): frames within ~0.7 s.
  EXPECT_GT(receive_for(client, nullptr, 0.9, 1.4).datagrams, 10);
  EXPECT_EQ(server.connects, 2);
  EXPECT_EQ(client.counters().at("natnet_reconnects"), 1u);
}

TEST(NatNetClient, AConfiguredVersionIsRequestedAndRead) {
  FakeMotive::Options so;
  so.version = {4, 2};  // the server could stream 4.2 ...
  FakeMotive server(so);
  NatNetClientOptions o = options_for(server);
  o.version = NatNetVersion{3, 1};  // ... the lab asked for 3.1
  NatNetClient client(o);
  ceac::mocap::BridgeOptions bo;
  bo.natnet_version = NatNetVersion{3, 1};
  bo.pen_rigid_body_id = 2;
  ceac::mocap::Bridge bridge(bo);
  const Received r = receive_for(client, &bridge, 0.1, 0.6);
  EXPECT_EQ(server.requested_major, 3);
  EXPECT_EQ(server.requested_minor, 1);
  EXPECT_EQ(server.bitstream_requests, 0);  // a configured version is not second-guessed
  EXPECT_GE(r.frames, 20);
  EXPECT_EQ(r.pen_valid, r.frames);
}

TEST(NatNetClient, ThePenIsChosenByNameThroughTheModelDefinitions) {
  for (const ceac::test::Bitstream v :
       {ceac::test::Bitstream{3, 1}, ceac::test::Bitstream{4, 1}, ceac::test::Bitstream{4, 2}}) {
    FakeMotive::Options so;
    so.version = v;
    so.bodies = {{"Board", 4}, {"Pen", 7}};
    so.frame_bodies = {{4, 1.f, 1.f, 1.f}, {7, 0.1f, 0.2f, 0.3f}};
    FakeMotive server(so);
    NatNetClientOptions o = options_for(server);
    o.want_model_defs = true;
    NatNetClient client(o);
    ceac::mocap::BridgeOptions bo;
    bo.natnet_version = std::nullopt;
    bo.pen_rigid_body_id = 4;  // the id is ignored once a name is given
    bo.pen_rigid_body_name = "Pen";
    ceac::mocap::Bridge bridge(bo);
    const Received r = receive_for(client, &bridge, 0.0, 0.8);
    ASSERT_TRUE(client.model_defs())
        << v.major << "." << v.minor << " " << client.last_problem().message();
    const auto c = client.counters();
    // Ok exactly while every definition was read and every send went out.
    EXPECT_EQ(client.last_problem().ok(),
              c.at("natnet_bad_model_defs") == 0 && c.at("natnet_send_failures") == 0)
        << client.last_problem().message();
    EXPECT_GE(server.modeldef_requests, 1);
    ASSERT_TRUE(bridge.pen_id());
    EXPECT_EQ(*bridge.pen_id(), 7);
    EXPECT_GE(r.pen_valid, 20);
    // Frames before the definitions arrived are counted as unresolved, never as another body.
    EXPECT_EQ(bridge.counters().pen_missing, bridge.counters().pen_unresolved);
  }
}

TEST(NatNetClient, AnUnreadableModelDefinitionIsCountedAndSaysWhy) {
  // The server answers the model-definition request in the 4.2 layout (rotation offsets) while
  // 4.1 is configured: the client must refuse it, count it, say why, and go on asking.
  FakeMotive::Options so;
  so.version = {4, 1};
  so.modeldef_layout = ceac::test::Bitstream{4, 2};
  FakeMotive server(so);
  NatNetClientOptions o = options_for(server);
  o.want_model_defs = true;
  o.version = NatNetVersion{4, 1};
  NatNetClient client(o);
  EXPECT_TRUE(IsOk(client.last_problem()));
  std::vector<uint8_t> buf(65536);
  const auto until = Clock::now() + std::chrono::seconds(3);
  while (Clock::now() < until && client.counters().at("natnet_bad_model_defs") < 2)
    (void)client.receive(buf.data(), buf.size(), 0.02);
  EXPECT_GE(client.counters().at("natnet_bad_model_defs"), 2u);  // asked again after the first
  EXPECT_FALSE(client.model_defs());
  ASSERT_FALSE(client.last_problem().ok());
  EXPECT_NE(client.last_problem().message().find("NatNet 4.1 model definitions"), std::string::npos)
      << client.last_problem().message();
}

TEST(MocapConfigNatNet, VersionServerAndNameKeys) {
  ceac::test::TempDir dir;
  auto load = [&](const std::string& natnet) {
    ceac::test::write_file(dir.file("m.yaml"), "natnet:\n" + natnet);
    return ceac::mocap::load_mocap_config(dir.file("m.yaml"));
  };
  EXPECT_FALSE(load("  port: 1511\n").natnet_version);  // default: auto
  EXPECT_EQ(*load("  version: 4.1\n").natnet_version, (NatNetVersion{4, 1}));
  EXPECT_EQ(*load("  version: 3\n").natnet_version, (NatNetVersion{3, 0}));  // old configs
  const auto c = load(
      "  server_address: 10.0.0.2\n  command_port: 1600\n  keepalive_period_s: 0.5\n"
      "  pen_rigid_body_name: Pen\n");
  EXPECT_EQ(c.server_address, "10.0.0.2");
  EXPECT_EQ(c.command_port, 1600);
  EXPECT_DOUBLE_EQ(c.keepalive_period_s, 0.5);
  EXPECT_EQ(c.pen_rigid_body_name, "Pen");
  for (const char* bad : {"  version: 2.9\n", "  version: 4.4\n", "  version: latest\n",
                          "  pen_rigid_body_name: Pen\n", "  command_port: 0\n"}) {
    try {
      load(bad);
      ADD_FAILURE() << bad;
    } catch (const ceac::util::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("natnet."), std::string::npos) << e.what();
    }
  }
}
