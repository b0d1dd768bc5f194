// The NatNet parser against datagrams built from OptiTrack's published layout
// (tests/mocap/natnet_packets.hpp): every bitstream Motive 3.x streams (3.0 .. 4.3), errors that
// name the version, server info / bitstream replies, model definitions, the request bytes, and
// truncations and mutations of every layout refused without reading outside the datagram (this
// executable is built with AddressSanitizer and copies each datagram into a buffer of its exact
// size, so an over-read aborts the test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "mocap/natnet.hpp"
#include "mocap/natnet_packets.hpp"
#include "status_testing.hpp"

using namespace ceac::hw::mocap;
using ceac::test::Bitstream;
using ceac::test::IsOk;
using ceac::test::NatNetBody;
using ceac::test::NatNetFrameExtras;

namespace {
const std::vector<Bitstream> kAll = {{3, 0}, {3, 1}, {4, 0}, {4, 1}, {4, 2}, {4, 3}};
const float kHalf = static_cast<float>(std::sqrt(0.5));

NatNetVersion as_version(const Bitstream& b) { return {b.major, b.minor}; }
std::string name(const Bitstream& b) {
  return std::to_string(b.major) + "." + std::to_string(b.minor);
}

std::vector<uint8_t> full_frame(const Bitstream& v, int32_t frame = 4242, bool pen = true) {
  NatNetFrameExtras x;
  x.full = true;
  x.timestamp_s = 12.5;
  x.mid_exposure = 111;
  x.data_received = 222;
  x.transmit = 333;
  x.precision_s = 1700000000u;
  x.precision_fraction = 0x80000000u;
  x.params = 0x03;  // recording, models changed
  return ceac::test::natnet_frame(
      frame, {{7, 9.f, 9.f, 9.f}, {1, 0.1f, 0.2f, 0.3f, 0.f, 0.f, kHalf, kHalf, pen}}, v, x);
}

// The parser sees exactly `n` bytes on the heap: one past is an ASan report.
NatNetParse parse_exact(const std::vector<uint8_t>& bytes, size_t n, NatNetVersion v) {
  std::unique_ptr<uint8_t[]> copy(new uint8_t[n == 0 ? 1 : n]);
  if (n > 0) std::memcpy(copy.get(), bytes.data(), n);
  return parse_natnet_packet(copy.get(), n, v);
}
}  // namespace

TEST(NatNetVersions, EveryBitstreamMotive3StreamsDecodes) {
  for (const auto& b : kAll) {
    const auto packet = full_frame(b);
    const NatNetParse r = parse_natnet_packet(packet.data(), packet.size(), as_version(b));
    ASSERT_TRUE(r.frame) << name(b) << ": " << r.error;
    EXPECT_EQ(r.frame->frame_number, 4242u);
    ASSERT_EQ(r.frame->rigid_bodies.size(), 2u) << name(b);  // bones and asset bodies skipped
    const NatNetRigidBody* pen = r.frame->find(1);
    ASSERT_NE(pen, nullptr);
    EXPECT_FLOAT_EQ(pen->position.x(), 0.1f) << name(b);
    EXPECT_FLOAT_EQ(pen->position.z(), 0.3f);
    EXPECT_NEAR(pen->orientation.w(), std::sqrt(0.5), 1e-6);
    EXPECT_NEAR(pen->orientation.z(), std::sqrt(0.5), 1e-6);
    EXPECT_TRUE(pen->tracked);
    EXPECT_DOUBLE_EQ(r.frame->timestamp_s, 12.5);
    EXPECT_EQ(r.frame->mid_exposure_ticks, 111u);
    EXPECT_EQ(r.frame->transmit_ticks, 333u);
    EXPECT_TRUE(r.frame->recording);
    EXPECT_TRUE(r.frame->models_changed);
    if (b.sized()) {
      EXPECT_EQ(r.frame->asset_count, 1u);
      EXPECT_EQ(r.frame->precision_timestamp_s, 1700000000u);
      EXPECT_EQ(r.frame->precision_timestamp_fraction, 0x80000000u);
    } else {
      EXPECT_EQ(r.frame->precision_timestamp_s, 0u);
    }
  }
}

TEST(NatNetVersions, AFrameReadAsTheWrongVersionNamesBothVersions) {
  // Motive 3.1 streams 4.1 by default; the 3.x reader used to say only "bad marker count".
  const auto v41 = full_frame({4, 1});
  const NatNetParse as31 = parse_natnet_packet(v41.data(), v41.size(), NatNetVersion{3, 1});
  ASSERT_FALSE(as31.frame);
  EXPECT_NE(as31.error.find("NatNet 3.1"), std::string::npos) << as31.error;
  EXPECT_NE(as31.error.find("reads as a NatNet 4.1+"), std::string::npos) << as31.error;
  const auto v30 = full_frame({3, 0});
  const NatNetParse as42 = parse_natnet_packet(v30.data(), v30.size(), NatNetVersion{4, 2});
  ASSERT_FALSE(as42.frame);
  EXPECT_NE(as42.error.find("NatNet 4.2"), std::string::npos) << as42.error;
  EXPECT_NE(as42.error.find("reads as a NatNet 3.x/4.0"), std::string::npos) << as42.error;
}

TEST(NatNetVersions, SectionByteCountsMustMatchTheirEntries) {
  // Rigid-body section of the minimal 4.1 frame: frame (4), marker sets (8 + 20), other
  // markers (8), then the rigid-body count and its byte count at payload offset 40.
  const auto good = ceac::test::natnet_frame(3, {{1, 0.1f, 0.2f, 0.3f}}, Bitstream{4, 1});
  int32_t count = 0, bytes = 0;
  std::memcpy(&count, good.data() + 4 + 40, 4);
  std::memcpy(&bytes, good.data() + 4 + 44, 4);
  ASSERT_EQ(count, 1);
  ASSERT_EQ(bytes, 38);
  ASSERT_TRUE(parse_natnet_packet(good.data(), good.size(), NatNetVersion{4, 1}).frame);
  for (int32_t lie : {36, 40, -1, 100000}) {
    auto bad = good;
    std::memcpy(bad.data() + 4 + 44, &lie, 4);
    const NatNetParse r = parse_natnet_packet(bad.data(), bad.size(), NatNetVersion{4, 1});
    EXPECT_FALSE(r.frame) << lie;
    EXPECT_NE(r.error.find("rigid body"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("NatNet 4.1"), std::string::npos) << r.error;
  }
}

TEST(NatNetVersions, VersionsParseAndUnsupportedOnesAreNamed) {
  EXPECT_EQ(*parse_natnet_version("3"), (NatNetVersion{3, 0}));
  EXPECT_EQ(*parse_natnet_version("4.1"), (NatNetVersion{4, 1}));
  EXPECT_EQ(*parse_natnet_version("4.2.0.0"), (NatNetVersion{4, 2}));
  EXPECT_FALSE(parse_natnet_version("four"));
  EXPECT_FALSE(parse_natnet_version("4.1x"));
  for (const auto& b : kAll) EXPECT_TRUE(IsOk(check_natnet_version(as_version(b)))) << name(b);
  for (NatNetVersion v : {NatNetVersion{2, 9}, NatNetVersion{4, 4}, NatNetVersion{5, 0}}) {
    const auto s = check_natnet_version(v);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(v.str()), std::string::npos) << s.message();
    const auto frame = full_frame({4, 1});
    EXPECT_NE(parse_natnet_packet(frame.data(), frame.size(), v).error.find(v.str()),
              std::string::npos);
  }
}

TEST(NatNetVersions, EveryTruncationOfEveryLayoutIsRefused) {
  for (const auto& b : kAll) {
    const auto packet = full_frame(b);
    for (size_t n = 0; n < packet.size(); ++n) {
      std::vector<uint8_t> cut(packet.begin(), packet.begin() + static_cast<long>(n));
      EXPECT_FALSE(parse_exact(cut, n, as_version(b)).frame) << name(b) << " length " << n;
      if (n >= 4) {  // an honest header over a short body
        const uint16_t payload = static_cast<uint16_t>(n - 4);
        std::memcpy(cut.data() + 2, &payload, 2);
        EXPECT_FALSE(parse_exact(cut, n, as_version(b)).frame) << name(b) << " length " << n;
      }
    }
  }
}

TEST(NatNetVersions, MutationsOfEveryLayoutNeverReadOutsideTheDatagram) {
  // 40,000 mutated datagrams per layout: random bytes flipped, and every 4-byte field in turn
  // overwritten with counts that lie (negative, huge, one too many).
  std::mt19937 rng(21);
  size_t accepted = 0, refused = 0;
  for (const auto& b : kAll) {
    const auto packet = full_frame(b);
    const NatNetVersion v = as_version(b);
    for (int i = 0; i < 40000; ++i) {
      auto m = packet;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k) m[rng() % m.size()] = static_cast<uint8_t>(rng());
      (parse_exact(m, m.size(), v).frame ? accepted : refused)++;
    }
    for (size_t at = 4; at + 4 <= packet.size(); ++at)
      for (int32_t lie : {-1, 0x7fffffff, 0x10000, 1, 3}) {
        auto m = packet;
        std::memcpy(m.data() + at, &lie, 4);
        (parse_exact(m, m.size(), v).frame ? accepted : refused)++;
      }
  }
  EXPECT_GT(refused, 0u);
  EXPECT_GT(accepted, 0u);  // flips inside float payloads still parse
}

TEST(NatNetServer, ServerInfoAndBitstreamRepliesGiveTheVersion) {
  const auto info_bytes = ceac::test::natnet_server_info({4, 1}, "Motive");
  const auto info = parse_natnet_server_info(info_bytes.data(), info_bytes.size());
  ASSERT_TRUE(info);
  EXPECT_EQ(info->application, "Motive");
  EXPECT_EQ(info->version(), (NatNetVersion{4, 1}));
  EXPECT_EQ(info->app_version[0], 3);
  EXPECT_FALSE(parse_natnet_server_info(info_bytes.data(), 100));  // cut
  const auto frame = full_frame({3, 0});
  EXPECT_FALSE(parse_natnet_server_info(frame.data(), frame.size()));
  const auto reply = ceac::test::natnet_bitstream_response({4, 2});
  EXPECT_EQ(*parse_natnet_bitstream_response(reply.data(), reply.size()), (NatNetVersion{4, 2}));
  EXPECT_FALSE(parse_natnet_bitstream_response(info_bytes.data(), info_bytes.size()));
}

TEST(NatNetModelDefs, RigidBodiesAreFoundByNameInEveryLayout) {
  for (const auto& b : kAll) {
    const auto packet =
        ceac::test::natnet_modeldef(b, {{"Board", 4}, {"Pen", 2, {"a", "b", "c", "d"}}});
    const auto r = parse_natnet_modeldef(packet.data(), packet.size(), as_version(b));
    ASSERT_TRUE(IsOk(r)) << name(b);
    ASSERT_EQ(r->rigid_bodies.size(), 2u) << name(b);
    // The skeleton bone and the asset body named "Pen" are not the top-level rigid body.
    EXPECT_EQ(*r->find_id("Pen"), 2) << name(b);
    EXPECT_EQ(*r->find_id("Board"), 4);
    EXPECT_FALSE(r->find_id("pen"));  // exact names
    for (size_t n = 0; n < packet.size(); ++n) {
      std::vector<uint8_t> cut(packet.begin(), packet.begin() + static_cast<long>(n));
      if (n >= 4) {
        const uint16_t payload = static_cast<uint16_t>(n - 4);
        std::memcpy(cut.data() + 2, &payload, 2);
      }
      std::unique_ptr<uint8_t[]> exact(new uint8_t[n + 1]);
      if (n > 0) std::memcpy(exact.get(), cut.data(), n);
      EXPECT_FALSE(parse_natnet_modeldef(exact.get(), n, as_version(b))) << n;
    }
  }
  // A 4.2 description (rotation offsets) read as 4.1 does not silently yield names.
  const auto v42 = ceac::test::natnet_modeldef({4, 2}, {{"Pen", 2}});
  const auto wrong = parse_natnet_modeldef(v42.data(), v42.size(), NatNetVersion{4, 1});
  EXPECT_FALSE(wrong && wrong->find_id("Pen") == 2);
}

TEST(NatNetRequests, RequestsHaveTheOfficialClientLayout) {
  const auto connect = natnet_connect_request(NatNetVersion{4, 1});
  ASSERT_EQ(connect.size(), 4u + 264 + 5 + 4);  // header, sSender, sConnectionOptions, 4
  EXPECT_EQ(connect[0], 0);                     // NAT_CONNECT
  EXPECT_EQ(connect[2] | (connect[3] << 8), 273);
  EXPECT_EQ(connect[4 + 264], 0);  // subscribedDataOnly
  EXPECT_EQ(connect[4 + 265], 4);  // BitstreamVersion 4.1.0.0
  EXPECT_EQ(connect[4 + 266], 1);
  const auto current = natnet_connect_request(std::nullopt);
  EXPECT_EQ(current[4 + 265], 0);  // 0.0: Motive's current bitstream
  EXPECT_EQ(natnet_keepalive_request(), (std::vector<uint8_t>{10, 0, 0, 0}));
  EXPECT_EQ(natnet_modeldef_request(), (std::vector<uint8_t>{4, 0, 0, 0}));
  EXPECT_EQ(natnet_modeldef_request(true), (std::vector<uint8_t>{4, 0, 4, 0, 3, 0, 0, 0}));
  const auto bitstream = natnet_command_request("Bitstream");
  EXPECT_EQ(bitstream.size(), 4u + 10);
  EXPECT_EQ(bitstream[0], 2);  // NAT_REQUEST
  EXPECT_EQ(bitstream.back(), 0);
}
