// The NatNet frame-of-data parser on packets built byte by byte from the published NatNet 3.x
// layout, and the UDP source on 127.0.0.1 (bad packets counted and dropped).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <vector>

#include "mocap/csv_replay.hpp"
#include "mocap/natnet.hpp"
#include "mocap/natnet_packets.hpp"
#include "mocap/natnet_source.hpp"
#include "support.hpp"

using namespace ceac::hw::mocap;

namespace {
// The byte builder shared with the ceac-mocap service test; this file's frame fills every
// section of the 3.x frame of data, to exercise the whole parser.
using Bytes = ceac::test::NatNetBytes;

void rigid_body(Bytes& p, int32_t id, float x, float y, float z, float qx, float qy, float qz,
                float qw, bool tracked) {
  p.put<int32_t>(id).put(x).put(y).put(z).put(qx).put(qy).put(qz).put(qw);
  p.put<float>(0.0004f);                  // mean marker error
  p.put<int16_t>(tracked ? 0x01 : 0x00);  // params
}

/// A full NAT_FRAMEOFDATA packet as Motive 2.x / 3.x sends it (NatNet 3.x bitstream).
std::vector<uint8_t> frame_packet(int32_t frame, bool pen_tracked = true) {
  Bytes p;
  p.put<int32_t>(frame);
  p.put<int32_t>(1).str("pen").put<int32_t>(2);  // one marker set "pen" with 2 markers
  for (int i = 0; i < 6; ++i) p.put<float>(0.1f * i);
  p.put<int32_t>(1).put(1.f).put(2.f).put(3.f);  // one unlabeled marker
  p.put<int32_t>(2);                             // two rigid bodies
  rigid_body(p, 7, 9.f, 9.f, 9.f, 0, 0, 0, 1, true);
  // Pen (id 1): at (0.1, 0.2, 0.3), rotated 90 deg about z.
  rigid_body(p, 1, 0.1f, 0.2f, 0.3f, 0.f, 0.f, std::sqrt(0.5f), std::sqrt(0.5f), pen_tracked);
  p.put<int32_t>(1).put<int32_t>(3).put<int32_t>(1);  // one skeleton, id 3, one bone
  rigid_body(p, 1, 5.f, 5.f, 5.f, 0, 0, 0, 1, true);  // same id as the pen: must not be taken
  p.put<int32_t>(1);                                  // one labeled marker
  p.put<int32_t>(0x00010002).put(1.f).put(1.f).put(1.f).put(0.01f).put<int16_t>(0).put(0.0001f);
  p.put<int32_t>(1).put<int32_t>(1).put<int32_t>(1).put<int32_t>(2).put(1.f).put(2.f);  // plate
  p.put<int32_t>(0);                             // no devices
  p.put<uint32_t>(0x01020304).put<uint32_t>(0);  // timecode, sub-frame
  p.put<double>(12.5);                           // timestamp (s)
  p.put<uint64_t>(111).put<uint64_t>(222).put<uint64_t>(333);
  p.put<int16_t>(0x01);  // recording
  p.put<int32_t>(0);     // end of data
  Bytes packet;
  packet.put<uint16_t>(kNatNetFrameOfData).put<uint16_t>(static_cast<uint16_t>(p.b.size()));
  packet.b.insert(packet.b.end(), p.b.begin(), p.b.end());
  return packet.b;
}
}  // namespace

TEST(NatNetParser, DecodesAFullFrameOfData) {
  const auto packet = frame_packet(4242);
  const NatNetParse r = parse_natnet_packet(packet.data(), packet.size());
  ASSERT_TRUE(r.frame) << r.error;
  EXPECT_EQ(r.frame->frame_number, 4242u);
  ASSERT_EQ(r.frame->rigid_bodies.size(), 2u);
  const NatNetRigidBody* pen = r.frame->find(1);
  ASSERT_NE(pen, nullptr);
  EXPECT_FLOAT_EQ(pen->position.x(), 0.1f);
  EXPECT_FLOAT_EQ(pen->position.z(), 0.3f);
  EXPECT_NEAR(pen->orientation.w(), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(pen->orientation.z(), std::sqrt(0.5), 1e-6);
  EXPECT_TRUE(pen->tracked);
  EXPECT_DOUBLE_EQ(r.frame->timestamp_s, 12.5);
  EXPECT_EQ(r.frame->transmit_ticks, 333u);
  EXPECT_TRUE(r.frame->recording);
}

TEST(NatNetParser, EveryTruncationIsRefusedWithoutCrashing) {
  const auto packet = frame_packet(1);
  for (size_t n = 0; n < packet.size(); ++n) {
    // Both a short datagram with an honest header and one whose header lies.
    std::vector<uint8_t> cut(packet.begin(), packet.begin() + n);
    if (n >= 4) {
      const uint16_t payload = static_cast<uint16_t>(n - 4);
      std::memcpy(cut.data() + 2, &payload, 2);
    }
    EXPECT_FALSE(parse_natnet_packet(cut.data(), cut.size()).frame) << "length " << n;
    std::vector<uint8_t> liar(packet.begin(), packet.begin() + n);
    EXPECT_FALSE(parse_natnet_packet(liar.data(), liar.size()).frame) << "length " << n;
  }
}

TEST(NatNetParser, AbsurdCountsAndOtherMessagesAreRejected) {
  auto packet = frame_packet(1);
  const int32_t huge = 0x7fffffff;
  std::memcpy(packet.data() + 8, &huge, 4);  // marker-set count
  const NatNetParse bad = parse_natnet_packet(packet.data(), packet.size());
  EXPECT_FALSE(bad.frame);
  EXPECT_NE(bad.error.find("marker set"), std::string::npos) << bad.error;
  const uint8_t ping[] = {1, 0, 0, 0};
  const NatNetParse other = parse_natnet_packet(ping, sizeof ping);
  EXPECT_TRUE(other.other_message);
  EXPECT_FALSE(other.frame);
}

TEST(NatNetSource, ReceivesOnLoopbackAppliesTheTipOffsetAndCountsBadPackets) {
  NatNetOptions options;
  options.bind_address = "127.0.0.1";
  options.port = 0;  // any free port
  options.pen_rigid_body_id = 1;
  options.pen_tip_offset_m = {0.1, 0.0, 0.0};  // tip 10 cm along the body x axis
  NatNetSource source(options);
  ASSERT_GT(source.bound_port(), 0);
  EXPECT_TRUE(source.last_bad_packet().ok());

  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(source.bound_port()));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  auto send = [&](const std::vector<uint8_t>& p) {
    ::sendto(tx, p.data(), p.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  };
  auto good = frame_packet(10);
  std::vector<uint8_t> garbage(good.begin(), good.begin() + 40);
  send(garbage);
  send({0xff, 0xff});
  send(good);
  const auto sample = source.next(2.0);
  ::close(tx);
  ASSERT_TRUE(sample);
  EXPECT_EQ(sample->frame, 10u);
  EXPECT_TRUE(sample->pen_valid);
  // 90 deg about z maps the body x offset onto +y.
  EXPECT_NEAR(sample->pen_m.x(), 0.1, 1e-6);
  EXPECT_NEAR(sample->pen_m.y(), 0.3, 1e-6);
  EXPECT_NEAR(sample->pen_m.z(), 0.3, 1e-6);
  EXPECT_EQ(source.counters().at("natnet_bad_packets"), 2u);
  EXPECT_FALSE(source.last_bad_packet().ok());
  EXPECT_FALSE(source.last_bad_packet().message().empty());
  EXPECT_EQ(source.counters().at("natnet_frames"), 1u);
  EXPECT_FALSE(source.next(0.05));  // nothing more: a timeout, not a hang
}

TEST(CsvReplay, ReplaysRowsWithOptionalColumns) {
  ceac::test::TempDir dir;
  ceac::test::write_file(dir.file("m.csv"),
                         "t_s,pen_x,pen_y,pen_z,pen_valid,elbow_deg\n0,0.1,0.2,0,1,90\n"
                         "0.0167,0.11,0.2,0.001,0,91\n");
  CsvReplaySource replay(dir.file("m.csv"), {false, false});
  const auto a = replay.next(0.1), b = replay.next(0.1);
  ASSERT_TRUE(a && b);
  EXPECT_DOUBLE_EQ(a->pen_m.x(), 0.1);
  EXPECT_DOUBLE_EQ(a->elbow_deg, 90.0);
  EXPECT_TRUE(std::isnan(a->trunk_deg));
  EXPECT_FALSE(b->pen_valid);
  EXPECT_NEAR((b->sample_time_ns - a->sample_time_ns) * 1e-9, 0.0167, 1e-6);
  EXPECT_FALSE(replay.next(0.1));
  EXPECT_TRUE(replay.finished());
  ceac::test::write_file(dir.file("bad.csv"), "t_s,pen_x,pen_y,pen_z\n0,0,0,x\n");
  EXPECT_THROW(CsvReplaySource(dir.file("bad.csv")), std::exception);
}

// A looped file whose rows all have one t_s has no timing: every lap would be published at
// once, forever (a flood of the DDS domain). Refused at start-up, naming the file.
TEST(CsvReplay, LoopRefusesAFileThatSpansNoTime) {
  ceac::test::TempDir dir;
  const std::string file = dir.file("still.csv");
  ceac::test::write_file(file, "t_s,pen_x,pen_y,pen_z\n2.5,0,0,0\n2.5,0,0,0\n2.5,0,0,0\n");
  try {
    CsvReplaySource replay(file, {false, true});
    ADD_FAILURE() << "a zero-span file was accepted for --loop";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
  ceac::test::write_file(dir.file("one.csv"), "t_s,pen_x,pen_y,pen_z\n0,0,0,0\n");
  EXPECT_THROW(CsvReplaySource(dir.file("one.csv"), {false, true}), std::exception);
  // Without --loop the same file plays once (three frames): still accepted.
  CsvReplaySource once(file, {false, false});
  EXPECT_EQ(once.size(), 3u);
}

// Looped, time goes on across laps at the file's own spacing (the next lap starts one mean row
// period after the last row): ceac-mocap's pacer schedules by these times, so at --speed 2 a lap
// rebased on the wall clock came out half as a burst, and the times went backwards at the wrap.
TEST(CsvReplay, LoopKeepsTheTimeGoingAcrossLaps) {
  ceac::test::TempDir dir;
  ceac::test::write_file(dir.file("m.csv"),
                         "t_s,pen_x,pen_y,pen_z\n5.0,0,0,0\n5.1,0,0,0\n5.2,0,0,0\n");
  CsvReplaySource replay(dir.file("m.csv"), {false, true});
  std::vector<int64_t> times;
  for (int i = 0; i < 7; ++i) {
    const auto s = replay.next(0.0);
    ASSERT_TRUE(s) << i;
    EXPECT_EQ(s->frame, static_cast<uint64_t>(i));
    times.push_back(s->sample_time_ns);
  }
  for (size_t i = 1; i < times.size(); ++i)
    EXPECT_NEAR((times[i] - times[i - 1]) * 1e-9, 0.1, 1e-6) << "row " << i;
  EXPECT_FALSE(replay.finished());
}
