// The RoboClaw backend against a fake RoboClaw on a pseudo-terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "fake_roboclaw.hpp"
#include "roboclaw/crc16.hpp"
#include "roboclaw/elbow_calibration.hpp"
#include "roboclaw/roboclaw_client.hpp"
#include "roboclaw/roboclaw_elbow.hpp"
#include "status_testing.hpp"
#include "support.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"

using ceac::test::IsOk;

using ceac::hw::ElbowReading;
using ceac::hw::RoboclawElbow;
using ceac::hw::RoboclawElbowConfig;
using ceac::test::FakeRoboclaw;
namespace rc = ceac::hw::roboclaw;

namespace {

// timeout_ms: 200 ms for the functional tests (a fake drive thread on a loaded 2-core machine can
// miss 30 ms); the tests whose subject is the time budget set 30 ms themselves.
RoboclawElbowConfig config_for(const FakeRoboclaw& fake, const std::string& mode = "position",
                               int timeout_ms = 200) {
  RoboclawElbowConfig c;
  c.device = fake.slave_path();
  // A test arm: 20 counts/deg, counts growing with flexion, ROM 5..135 deg.
  c.counts_per_deg = 20.0;
  c.encoder_sign = 1;
  c.max_qpps = 5000.0;
  c.limits = ceac::hw::ElbowLimits{};
  c.command_mode = mode;
  c.timeout_ms = timeout_ms;
  return c;
}

double ms_since(int64_t t0) { return (ceac::util::monotonic_ns() - t0) * 1e-6; }

// Drives the elbow at `v` for `duration_ms`, writing every 5 ms like a control loop.
void drive_for(RoboclawElbow& elbow, double v, int duration_ms) {
  const int64_t t0 = ceac::util::monotonic_ns();
  while (ms_since(t0) < duration_ms) {
    ASSERT_TRUE(IsOk(elbow.write(v)));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the loop's period (stimulus)
  }
}

}  // namespace

TEST(RoboclawCrc, KnownVectors) {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(rc::crc16(check, sizeof check), 0x31C3);  // CRC-16/XMODEM check value
  const uint8_t a[] = {'A'};
  EXPECT_EQ(rc::crc16(a, 1), 0x58E5);
  EXPECT_EQ(rc::crc16(nullptr, 0), 0x0000);
  // A real packet: address 0x80, command 35 (drive M1 speed), +1000 qpps.
  const uint8_t speed[] = {0x80, 35, 0x00, 0x00, 0x03, 0xE8};
  EXPECT_EQ(rc::crc16(speed, sizeof speed), 0x1B33);
  // Incremental = one shot.
  EXPECT_EQ(rc::crc16_update(rc::crc16(speed, 2), speed + 2, 4), 0x1B33);
}

// --- the fake drive against the manual (it is the reference the backend is tested on) -------

TEST(FakeRoboclawDrive, OwnCrcMatchesTheManualsAlgorithm) {
  const ceac::test::FakeCrc16 crc;
  EXPECT_EQ(crc({'1', '2', '3', '4', '5', '6', '7', '8', '9'}), 0x31C3);  // CRC-16/XMODEM check
  EXPECT_EQ(crc({}), 0x0000);
  // The manual's example loop (crc ^= byte << 8; 8 x shift, xor 0x1021), run here by hand on
  // [0x80, 35, +1000 qpps].
  unsigned ref = 0;
  for (uint8_t b : {0x80, 35, 0x00, 0x00, 0x03, 0xE8}) {
    ref ^= static_cast<unsigned>(b) << 8;
    for (int i = 0; i < 8; ++i) ref = (ref & 0x8000) ? ((ref << 1) ^ 0x1021) & 0xFFFF : (ref << 1);
  }
  EXPECT_EQ(crc({0x80, 35, 0x00, 0x00, 0x03, 0xE8}), ref);
  // The driver's CRC agrees with the fake's on the same bytes.
  const uint8_t speed[] = {0x80, 35, 0x00, 0x00, 0x03, 0xE8};
  EXPECT_EQ(rc::crc16(speed, sizeof speed), ref);
}

namespace {
// Raw packet I/O on the fake, without the driver's framing code.
struct RawLine {
  explicit RawLine(const FakeRoboclaw& fake) { port.open(fake.slave_path(), 115200); }
  void send(const std::vector<uint8_t>& bytes) {
    ASSERT_TRUE(
        port.write_all(bytes.data(), bytes.size(), ceac::util::monotonic_ns() + 50'000'000));
  }
  std::vector<uint8_t> receive(size_t n, int ms = 100) {
    std::vector<uint8_t> out(n);
    out.resize(port.read_exact(out.data(), n, ceac::util::monotonic_ns() + ms * 1'000'000LL));
    return out;
  }
  std::vector<uint8_t> with_crc(std::vector<uint8_t> bytes) const {
    const uint16_t c = crc(bytes);
    bytes.push_back(static_cast<uint8_t>(c >> 8));
    bytes.push_back(static_cast<uint8_t>(c & 0xFF));
    return bytes;
  }
  rc::SerialPort port;
  ceac::test::FakeCrc16 crc;
};
}  // namespace

TEST(FakeRoboclawDrive, SignedSpeedReplyOnFirmware4) {
  FakeRoboclaw fake;
  RawLine line(fake);
  line.send(line.with_crc({0x80, 35, 0xFF, 0xFF, 0xFC, 0x18}));  // -1000 qpps
  ASSERT_EQ(line.receive(1), std::vector<uint8_t>{0xFF});
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the arm moves (stimulus)
  line.send({0x80, 18});
  const auto r = line.receive(7);
  ASSERT_EQ(r.size(), 7u);
  EXPECT_EQ(std::vector<uint8_t>(r.begin(), r.begin() + 5),
            (std::vector<uint8_t>{0xFF, 0xFF, 0xFC, 0x18, 0x01}));  // signed -1000, backwards
  EXPECT_EQ((r[5] << 8) | r[6], line.crc({0x80, 18, 0xFF, 0xFF, 0xFC, 0x18, 0x01}));
}

TEST(FakeRoboclawDrive, PartialPacketIsDroppedAfter10msOfSilence) {
  FakeRoboclaw fake;
  RawLine line(fake);
  const auto packet = line.with_crc({0x80, 35, 0x00, 0x00, 0x03, 0xE8});
  line.send(std::vector<uint8_t>(packet.begin(), packet.begin() + 3));
  std::this_thread::sleep_for(std::chrono::milliseconds(25));  // > 10 ms: discarded
  line.send(std::vector<uint8_t>(packet.begin() + 3, packet.end()));
  EXPECT_TRUE(line.receive(1, 40).empty());
  EXPECT_EQ(fake.commanded_qpps(), 0);
  EXPECT_GE(fake.discarded_partial_packets(), 1);
  // The same bytes with a short gap are one packet (if this thread really resumed within
  // 10 ms: on a loaded machine a 2 ms sleep can last longer, and the drive is right to drop).
  for (int tries = 0; tries < 5; ++tries) {
    line.send(std::vector<uint8_t>(packet.begin(), packet.begin() + 3));
    const int64_t t0 = ceac::util::monotonic_ns();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const bool short_gap = ceac::util::monotonic_ns() - t0 < 8'000'000;
    line.send(std::vector<uint8_t>(packet.begin() + 3, packet.end()));
    const auto ack = line.receive(1, 40);
    if (!short_gap) continue;
    EXPECT_EQ(ack, std::vector<uint8_t>{0xFF});
    EXPECT_EQ(fake.commanded_qpps(), 1000);
    break;
  }
}

TEST(FakeRoboclawDrive, SerialTimeoutStopsTheMotor) {
  FakeRoboclaw fake;
  RawLine line(fake);
  line.send(line.with_crc({0x80, 14, 2}));  // 200 ms
  ASSERT_EQ(line.receive(1), std::vector<uint8_t>{0xFF});
  line.send(line.with_crc({0x80, 35, 0x00, 0x00, 0x03, 0xE8}));
  ASSERT_EQ(line.receive(1), std::vector<uint8_t>{0xFF});
  EXPECT_EQ(fake.commanded_qpps(), 1000);
  EXPECT_TRUE(
      ceac::test::eventually([&] { return fake.commanded_qpps() == 0; }, std::chrono::seconds(2)));
  EXPECT_EQ(fake.serial_timeout_stops(), 1);
  const int32_t at = fake.encoder();
  EXPECT_NEAR(at, 200, 60);  // 1000 counts/s for ~200 ms
}

TEST(FakeRoboclawDrive, ArmStallsAtItsEndStops) {
  FakeRoboclaw fake;
  fake.set_arm({-500, 300, 100000});
  RawLine line(fake);
  line.send(line.with_crc({0x80, 32, 0x7F, 0xFF}));  // full forward duty
  ASSERT_EQ(line.receive(1), std::vector<uint8_t>{0xFF});
  EXPECT_TRUE(
      ceac::test::eventually([&] { return fake.encoder() == 300; }, std::chrono::seconds(2)));
  line.send({0x80, 18});
  const auto r = line.receive(7);
  ASSERT_EQ(r.size(), 7u);
  EXPECT_EQ(std::vector<uint8_t>(r.begin(), r.begin() + 4), (std::vector<uint8_t>{0, 0, 0, 0}));
}

TEST(FakeRoboclawDrive, OlderFirmwareHasTwoStatusBytesAndNoSerialTimeout) {
  FakeRoboclaw fake(0x80, FakeRoboclaw::Firmware::kLegacy);
  fake.set_status(0x0004);  // E-Stop in the older map
  RawLine line(fake);
  line.send({0x80, 90});
  const auto r = line.receive(4);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0], 0x00);
  EXPECT_EQ(r[1], 0x04);
  EXPECT_EQ((r[2] << 8) | r[3], line.crc({0x80, 90, 0x00, 0x04}));
  line.send(line.with_crc({0x80, 14, 5}));
  EXPECT_TRUE(line.receive(1, 40).empty());  // unknown command: no ack
  EXPECT_EQ(fake.serial_timeout_tenths(), -1);
}

// --- the backend ---------------------------------------------------------------------------

TEST(Roboclaw, ConfigureReadsFirmwareAndEncoder) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);  // 90 deg at 20 counts/deg
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  EXPECT_EQ(elbow.firmware_version(), "USB Roboclaw 2x7a v4.2.8");
  ElbowReading r;
  ASSERT_TRUE(IsOk(elbow.read(r)));
  EXPECT_DOUBLE_EQ(r.flexion_deg, 90.0);
  EXPECT_DOUBLE_EQ(r.extension_velocity_deg_s, 0.0);
  EXPECT_FALSE(r.fault);
}

TEST(Roboclaw, EncoderMappingOffsetAndSign) {
  FakeRoboclaw fake;
  auto c = config_for(fake);
  c.offset_counts = 1000;
  c.encoder_sign = -1;
  fake.set_encoder(1000 - 20 * 45);  // counts fall with flexion: 45 deg
  RoboclawElbow elbow(c);
  ASSERT_TRUE(IsOk(elbow.configure()));
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));
  EXPECT_NEAR(r.flexion_deg, 45.0, 1e-9);
  EXPECT_EQ(elbow.deg_to_counts(45.0), 100);
  EXPECT_NEAR(elbow.counts_to_deg(elbow.deg_to_counts(12.5)), 12.5, 1e-9);
}

TEST(Roboclaw, ActivateStopsAndArmsTheDriveSerialTimeout) {
  FakeRoboclaw fake;
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  EXPECT_EQ(fake.serial_timeout_tenths(), 5);
  EXPECT_EQ(fake.commanded_qpps(), 0);
}

TEST(Roboclaw, SpeedCommandRoundTrip) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  RoboclawElbow elbow(config_for(fake, "speed"));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  // -10 deg/s extension = flexing at 10 deg/s = +200 counts/s with sign +1.
  ASSERT_TRUE(IsOk(elbow.write(-10.0)));
  EXPECT_EQ(fake.commanded_qpps(), 200);
  EXPECT_EQ(fake.commands().back(), rc::kDriveM1SpeedAccel);
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));
  EXPECT_DOUBLE_EQ(r.extension_velocity_deg_s, -10.0);
  ASSERT_TRUE(elbow.write(25.0));
  EXPECT_EQ(fake.commanded_qpps(), -500);
  ASSERT_TRUE(elbow.read(r));
  EXPECT_DOUBLE_EQ(r.extension_velocity_deg_s, 25.0);
  // Clamped to the velocity limit (50 deg/s) and to max_qpps.
  ASSERT_TRUE(elbow.write(500.0));
  EXPECT_EQ(fake.commanded_qpps(), -1000);
}

TEST(Roboclaw, ElbowMovesInTheCommandedDirection) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  ElbowReading r;
  drive_for(elbow, +40.0, 150);  // extend
  ASSERT_TRUE(elbow.read(r));
  EXPECT_LT(r.flexion_deg, 90.0 - 3.0);
  EXPECT_TRUE(fake.position_move());
  EXPECT_EQ(fake.target(), elbow.deg_to_counts(5.0));  // heading for the extension ROM limit
  const double after_extend = r.flexion_deg;
  drive_for(elbow, -40.0, 150);  // flex
  ASSERT_TRUE(elbow.read(r));
  EXPECT_GT(r.flexion_deg, after_extend + 3.0);
  EXPECT_EQ(fake.target(), elbow.deg_to_counts(135.0));
}

TEST(Roboclaw, DriveStopsAtTheRomLimitOnItsOwn) {
  FakeRoboclaw fake;
  fake.set_encoder(20 * 7);  // 7 deg, 2 deg from the 5 deg limit
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  // One command, then silence from the Pi: the drive's move ends at the limit.
  ASSERT_TRUE(elbow.write(50.0));
  ElbowReading r;
  // Arrives at the limit (2 deg at 50 deg/s: 40 ms) and stops there; past it would never match.
  EXPECT_TRUE(ceac::test::eventually(
      [&] { return elbow.read(r) && r.flexion_deg == 5.0 && r.extension_velocity_deg_s == 0.0; },
      std::chrono::seconds(2)))
      << r.flexion_deg << " deg at " << r.extension_velocity_deg_s << " deg/s";
  // The subject of the test, not a synchronisation: still at the limit a while later.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(elbow.read(r));
  EXPECT_DOUBLE_EQ(r.flexion_deg, 5.0);
  EXPECT_DOUBLE_EQ(r.extension_velocity_deg_s, 0.0);
}

TEST(Roboclaw, SpeedModeRefusesToLeaveTheRom) {
  FakeRoboclaw fake;
  fake.set_encoder(20 * 4);  // 4 deg: beyond the 5 deg soft limit
  RoboclawElbow elbow(config_for(fake, "speed"));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));
  ASSERT_TRUE(elbow.write(20.0));  // extending further: refused, speed 0
  EXPECT_EQ(fake.commanded_qpps(), 0);
  ASSERT_TRUE(elbow.write(-20.0));  // back into range: allowed
  EXPECT_EQ(fake.commanded_qpps(), 400);
}

TEST(Roboclaw, DeactivateStopsTheMotor) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  RoboclawElbow elbow(config_for(fake, "speed"));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  ASSERT_TRUE(elbow.write(30.0));
  ASSERT_NE(fake.commanded_qpps(), 0);
  elbow.deactivate();
  EXPECT_EQ(fake.commanded_qpps(), 0);
  EXPECT_EQ(fake.commands().back(), rc::kDriveM1Speed);
  const int32_t stopped_at = fake.encoder();
  // The subject of the test, not a synchronisation: 30 ms later the encoder has not moved.
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  EXPECT_EQ(fake.encoder(), stopped_at);
  EXPECT_FALSE(elbow.write(30.0));  // inactive: refused, nothing sent
  EXPECT_EQ(fake.commanded_qpps(), 0);
  elbow.deactivate();  // twice is fine
}

TEST(Roboclaw, CorruptReplyIsRetried) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  // 60 ms: 24.5 ms per attempt, so that only the injected faults cause retries on a loaded
  // test machine.
  RoboclawElbow elbow(config_for(fake, "position", 60));
  ASSERT_TRUE(IsOk(elbow.configure()));
  fake.corrupt_next(1);
  ElbowReading r;
  ASSERT_TRUE(IsOk(elbow.read(r)));
  EXPECT_DOUBLE_EQ(r.flexion_deg, 90.0);
  EXPECT_EQ(elbow.stats().crc_errors, 1u);
  EXPECT_GE(elbow.stats().retries, 1u);
  // A lost acknowledge: the write is retried within its budget and succeeds.
  ASSERT_TRUE(IsOk(elbow.activate()));
  const auto retries = elbow.stats().retries;
  const auto timeouts = elbow.stats().timeouts;
  fake.corrupt_next(1);
  const int64_t t0 = ceac::util::monotonic_ns();
  ASSERT_TRUE(IsOk(elbow.write(-10.0)));
  EXPECT_LT(ms_since(t0), 60 + 20);
  EXPECT_EQ(elbow.stats().retries, retries + 1);
  EXPECT_EQ(elbow.stats().timeouts, timeouts + 1);
}

TEST(Roboclaw, PersistentCorruptionFailsCleanly) {
  FakeRoboclaw fake;
  RoboclawElbow elbow(config_for(fake, "position", 30));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.corrupt_next(1000);
  ElbowReading r;
  const int64_t t0 = ceac::util::monotonic_ns();
  const auto failed = elbow.read(r);
  EXPECT_FALSE(failed.ok());
  EXPECT_NE(failed.message().find("CRC"), std::string::npos) << failed.message();
  EXPECT_EQ(elbow.stats().crc_errors, 2u);  // max_attempts
  EXPECT_FALSE(elbow.write(10.0));          // lost acks too
  EXPECT_LT(ms_since(t0), 2 * 30 + 20);
}

TEST(Roboclaw, SilentDriveTimesOutWithinTheBudget) {
  FakeRoboclaw fake;
  RoboclawElbow elbow(config_for(fake, "position", 30));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.set_silent(true);
  ElbowReading r;
  int64_t t0 = ceac::util::monotonic_ns();
  const auto failed = elbow.read(r);
  EXPECT_FALSE(failed.ok());
  EXPECT_LT(ms_since(t0), 30 + 20);  // timeout_ms = 30, retries included (+ scheduling slack)
  EXPECT_GE(ms_since(t0), 25);
  EXPECT_NE(failed.message().find("no reply"), std::string::npos) << failed.message();
  t0 = ceac::util::monotonic_ns();
  EXPECT_FALSE(elbow.write(10.0));
  EXPECT_LT(ms_since(t0), 30 + 20);
  // The drive answers again: so does the backend.
  fake.set_silent(false);
  EXPECT_TRUE(IsOk(elbow.read(r)));
  EXPECT_TRUE(IsOk(elbow.write(10.0)));
}

TEST(Roboclaw, DriveFaultIsReported) {
  FakeRoboclaw fake;
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  fake.set_status(rc::status::kEStop);
  auto err = elbow.activate();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("E-Stop"), std::string::npos) << err.message();
  fake.set_status(rc::status::kM1OverCurrentWarning);  // a warning does not block
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.set_status(rc::status::kM1DriverFault);
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));  // first read() polls the status
  EXPECT_TRUE(r.fault);
  EXPECT_NE(r.fault_detail.find("M1 Driver Fault"), std::string::npos) << r.fault_detail;
}

TEST(Roboclaw, FakeRejectsAPacketWithABadCrc) {
  FakeRoboclaw fake;
  rc::SerialPort port;
  port.open(fake.slave_path(), 115200);
  const int64_t deadline = ceac::util::monotonic_ns() + 50'000'000;
  uint8_t packet[] = {0x80, 35, 0, 0, 0x03, 0xE8, 0x1B, 0x34};  // CRC off by one
  ASSERT_TRUE(port.write_all(packet, sizeof packet, deadline));
  uint8_t ack = 0;
  EXPECT_EQ(port.read_exact(&ack, 1, deadline), 0u);  // no ack for a corrupt packet
  EXPECT_EQ(fake.bad_crc_packets(), 1);
  EXPECT_EQ(fake.commanded_qpps(), 0);
  packet[7] = 0x33;  // the right CRC
  ASSERT_TRUE(port.write_all(packet, sizeof packet, deadline + 50'000'000));
  ASSERT_EQ(port.read_exact(&ack, 1, deadline + 50'000'000), 1u);
  EXPECT_EQ(ack, rc::kAck);
  EXPECT_EQ(fake.commanded_qpps(), 1000);
}

TEST(Roboclaw, UnopenableDeviceGivesAClearError) {
  RoboclawElbowConfig c;
  c.device = "/dev/does-not-exist-ttyCEAC";
  RoboclawElbow elbow(c);
  auto err = elbow.configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("/dev/does-not-exist-ttyCEAC"), std::string::npos) << err.message();
  EXPECT_NE(err.message().find("No such file"), std::string::npos) << err.message();
  EXPECT_FALSE(elbow.activate().ok());
  ElbowReading r;
  EXPECT_FALSE(elbow.read(r));
  EXPECT_FALSE(elbow.write(1.0));
  elbow.deactivate();  // safe without a device
}

TEST(Roboclaw, NotATerminalGivesAClearError) {
  RoboclawElbowConfig c;
  c.device = "/dev/null";
  auto err = RoboclawElbow(c).configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("'/dev/null' is not a terminal"), std::string::npos)
      << err.message();
}

TEST(Roboclaw, NoAnswerAtConfigureNamesDeviceAndAddress) {
  FakeRoboclaw fake(0x81);  // answers another address only
  auto c = config_for(fake);
  RoboclawElbow elbow(c);
  const int64_t t0 = ceac::util::monotonic_ns();
  auto err = elbow.configure();
  EXPECT_LT(ms_since(t0), 300);
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("address 0x80"), std::string::npos) << err.message();
  EXPECT_NE(err.message().find(fake.slave_path()), std::string::npos) << err.message();
}

TEST(Roboclaw, ConfigFromYaml) {
  ceac::util::ConfigReader r(YAML::Load("device: /dev/ttyAMA0\nbaud: 460800\naddress: 129\n"
                                        "counts_per_deg: 12.5\nencoder_sign: -1\n"
                                        "limits: {min_flexion_deg: 10, max_flexion_deg: 120}\n"
                                        "command_mode: speed\n"),
                             "elbow.yaml");
  const auto c = ceac::hw::roboclaw_config_from(r);
  EXPECT_EQ(c.device, "/dev/ttyAMA0");
  EXPECT_EQ(c.baud, 460800);
  EXPECT_EQ(c.address, 0x81);
  EXPECT_DOUBLE_EQ(c.counts_per_deg, 12.5);
  EXPECT_EQ(c.encoder_sign, -1);
  EXPECT_DOUBLE_EQ(c.limits.min_flexion_deg, 10.0);
  EXPECT_EQ(c.command_mode, "speed");
  const auto bad = [](const std::string& yaml) {
    try {
      ceac::hw::roboclaw_config_from(ceac::util::ConfigReader(YAML::Load(yaml), "elbow.yaml"));
    } catch (const ceac::util::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(bad("baud: 12345").find("'baud'"), std::string::npos);
  EXPECT_NE(bad("encoder_sign: 2").find("must be 1 or -1"), std::string::npos);
  EXPECT_NE(bad("adress: 128").find("adress"), std::string::npos);
  EXPECT_NE(bad("command_mode: torque").find("must be one of"), std::string::npos);
  EXPECT_NE(bad("status_bytes: 3").find("must be 2 or 4"), std::string::npos);
  EXPECT_NE(bad("status_format: old").find("must be one of"), std::string::npos);
}

// --- status decoding by firmware (issue 21) ------------------------------------------------

namespace {
RoboclawElbowConfig from_yaml(const FakeRoboclaw& fake, const std::string& yaml) {
  auto c = ceac::hw::roboclaw_config_from(
      ceac::util::ConfigReader(YAML::Load(yaml.empty() ? "{}" : yaml), "elbow.yaml"));
  c.device = fake.slave_path();
  c.counts_per_deg = 20.0;
  c.encoder_sign = 1;
  c.max_qpps = 5000.0;
  c.timeout_ms = 200;
  return c;
}
}  // namespace

TEST(RoboclawStatus, OlderFirmwareIsDecodedWithTheOlderBitMap) {
  FakeRoboclaw fake(0x80, FakeRoboclaw::Firmware::kLegacy);
  // No serial timeout asked: the subject is the bit map alone.
  RoboclawElbow elbow(from_yaml(fake, "status_bytes: 2\ndrive_serial_timeout_s: 0"));
  ASSERT_TRUE(IsOk(elbow.configure()));
  // Older map: 0x0001 is an M1 over-current WARNING (the 4.x map would read it as E-Stop).
  fake.set_status(0x0001);
  ASSERT_TRUE(IsOk(elbow.activate()));
  ElbowReading r;
  ASSERT_TRUE(IsOk(elbow.read(r)));
  EXPECT_FALSE(r.fault) << r.fault_detail;
  // Battery low warning and "M1 Home" are not errors (4.x: M2 Position Error, bit 14).
  fake.set_status(0x0800 | 0x4000);
  elbow.deactivate();
  ASSERT_TRUE(IsOk(elbow.activate()));
  // A real E-Stop (0x0004) is named E-Stop (4.x map: "Temperature 2 Error").
  fake.set_status(0x0004);
  elbow.deactivate();
  const auto err = elbow.activate();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("E-Stop"), std::string::npos) << err.message();
  EXPECT_EQ(err.message().find("Temperature"), std::string::npos) << err.message();
  // An M1 driver fault during the loop.
  fake.set_status(0);
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.set_status(0x0100);
  bool faulted = false;
  for (int i = 0; i < 12 && !faulted; ++i) {  // the status is polled every status_every reads
    ASSERT_TRUE(IsOk(elbow.read(r)));
    faulted = r.fault;
  }
  EXPECT_TRUE(faulted);
  EXPECT_NE(r.fault_detail.find("M1 Driver Fault"), std::string::npos) << r.fault_detail;
}

TEST(RoboclawStatus, BitMapChosenByTheFirmwareVersion) {
  {
    FakeRoboclaw fake(0x80, FakeRoboclaw::Firmware::kLegacy);
    RoboclawElbow elbow(from_yaml(fake, ""));
    ASSERT_TRUE(IsOk(elbow.configure()));
    EXPECT_EQ(elbow.status_format(), rc::StatusFormat::kLegacy);
    fake.set_status(0x0004);
    const auto err = elbow.activate();
    ASSERT_FALSE(err.ok());
    EXPECT_NE(err.message().find("E-Stop"), std::string::npos) << err.message();
  }
  {
    FakeRoboclaw fake;
    RoboclawElbow elbow(from_yaml(fake, ""));
    ASSERT_TRUE(IsOk(elbow.configure()));
    EXPECT_EQ(elbow.status_format(), rc::StatusFormat::kV4);
    fake.set_status(rc::status::kM1OverCurrentWarning);
    EXPECT_TRUE(IsOk(elbow.activate()));
  }
  {
    FakeRoboclaw fake;
    fake.set_version("Mystery drive\n");
    RoboclawElbow elbow(from_yaml(fake, ""));
    const auto err = elbow.configure();
    ASSERT_FALSE(err.ok());
    EXPECT_NE(err.message().find("status_format"), std::string::npos) << err.message();
    RoboclawElbow forced(from_yaml(fake, "status_format: v4"));
    EXPECT_TRUE(IsOk(forced.configure()));
  }
}

TEST(RoboclawStatus, OlderFirmwareWithoutSerialTimeoutStillActivates) {
  FakeRoboclaw fake(0x80, FakeRoboclaw::Firmware::kLegacy);
  RoboclawElbow elbow(from_yaml(fake, "status_bytes: 2"));  // drive_serial_timeout_s: 0.5
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  EXPECT_EQ(fake.count(14), 0);
  EXPECT_EQ(fake.unknown_packets(), 0);
  EXPECT_NE(elbow.missing_protection().find("serial timeout"), std::string::npos)
      << elbow.missing_protection();
  EXPECT_NE(elbow.missing_protection().find("NOT stop"), std::string::npos);
  ASSERT_TRUE(IsOk(elbow.write(-10.0)));
  // Firmware 4.x: command 14 is sent and nothing is missing.
  FakeRoboclaw fake4;
  RoboclawElbow elbow4(from_yaml(fake4, ""));
  ASSERT_TRUE(IsOk(elbow4.configure()));
  ASSERT_TRUE(IsOk(elbow4.activate()));
  EXPECT_EQ(fake4.serial_timeout_tenths(), 5);
  EXPECT_TRUE(elbow4.missing_protection().empty());
}

TEST(RoboclawStatus, UnnamedBitsPrintedInHex) {
  EXPECT_EQ(rc::status::describe(0x4000, rc::StatusFormat::kV4), "status bits 0x00004000");
  EXPECT_EQ(rc::status::describe(0x000001 | 0x80000000u, rc::StatusFormat::kV4),
            "E-Stop, status bits 0x80000000");
  EXPECT_EQ(rc::status::describe(0x0104, rc::StatusFormat::kLegacy), "E-Stop, M1 Driver Fault");
  // Through the backend: an unnamed error bit of the 4.x map.
  FakeRoboclaw fake;
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  fake.set_status(0x4000);
  const auto err = elbow.activate();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("0x00004000"), std::string::npos) << err.message();
}

TEST(RoboclawStatus, FirmwareVersionParsed) {
  const auto v = rc::parse_firmware_version("USB Roboclaw 2x7a v4.2.8\n");
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->major, 4);
  EXPECT_EQ(v->minor, 2);
  EXPECT_EQ(v->patch, 8);
  const auto m = rc::parse_firmware_version("RoboClaw 10.2A v4.1.11");  // the manual's example
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->major, 4);
  EXPECT_EQ(m->patch, 11);
  EXPECT_EQ(rc::parse_firmware_version("RoboClaw 2x5A v3.1.6")->major, 3);
  EXPECT_FALSE(rc::parse_firmware_version("Mystery drive").has_value());
  EXPECT_FALSE(rc::parse_firmware_version("vendor v").has_value());
}

// --- retries and the drive's 10 ms packet timeout (issue 21) -------------------------------

TEST(RoboclawTiming, RetryWaitsForTheDrivesPacketTimeout) {
  // The last byte of a request is lost: the drive holds a partial packet and discards it only
  // after 10 ms of silence. A retry sent earlier is appended to it and lost as well.
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  rc::SerialPort port;
  port.open(fake.slave_path(), 115200);
  rc::Client client(port, 0x80, 10);  // many attempts in 60 ms: each retry must still wait
  fake.lose_last_byte_of_next(1);
  const auto encoder = client.read_encoder_m1(ceac::util::monotonic_ns() + 60'000'000);
  ASSERT_TRUE(IsOk(encoder));
  EXPECT_EQ(encoder->count, 1800);
  EXPECT_GE(client.stats().retries, 1u);  // more only if a loaded machine delays a reply
  EXPECT_EQ(fake.discarded_partial_packets(), 1);
  EXPECT_EQ(fake.unknown_packets(), 0);  // no retry was glued onto the partial packet
  // A write the same way.
  fake.lose_last_byte_of_next(1);
  ASSERT_TRUE(IsOk(client.drive_m1_speed(300, ceac::util::monotonic_ns() + 60'000'000)));
  EXPECT_EQ(fake.commanded_qpps(), 300);
  EXPECT_EQ(fake.bad_crc_packets(), 0);
  EXPECT_EQ(fake.discarded_partial_packets(), 2);
}

TEST(RoboclawTiming, TwoAttemptsSurviveALostByte) {
  // The default two attempts; 60 ms instead of the default 30 so that a loaded test machine's
  // slow fake does not miss the second attempt's window (the default budget is checked by the
  // start-up test below, the retry's silence by the test above).
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  auto c = config_for(fake);
  c.timeout_ms = 60;
  c.max_attempts = RoboclawElbowConfig{}.max_attempts;
  RoboclawElbow elbow(c);
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.lose_last_byte_of_next(1);
  ElbowReading r;
  const int64_t t0 = ceac::util::monotonic_ns();
  ASSERT_TRUE(IsOk(elbow.read(r)));
  EXPECT_LT(ms_since(t0), c.timeout_ms + 20);
  EXPECT_DOUBLE_EQ(r.flexion_deg, 90.0);
  fake.lose_last_byte_of_next(1);
  ASSERT_TRUE(IsOk(elbow.write(-10.0)));
  EXPECT_EQ(fake.unknown_packets(), 0);
  EXPECT_EQ(fake.bad_crc_packets(), 0);
}

TEST(RoboclawTiming, SlowBaudRefusedAtStartUpWithTheNumbers) {
  FakeRoboclaw fake;
  auto c = config_for(fake);
  c.timeout_ms = RoboclawElbowConfig{}.timeout_ms;  // 30 ms, 2 attempts
  c.max_attempts = RoboclawElbowConfig{}.max_attempts;
  c.baud = 9600;
  auto err = RoboclawElbow(c).configure();
  ASSERT_FALSE(err.ok());
  // 26 bytes (encoder 9 + speed 9 + status 8) at 9600 baud = 27.1 ms; (30 - 11) / 2 = 9.5 ms.
  EXPECT_NE(err.message().find("9600 baud"), std::string::npos) << err.message();
  EXPECT_NE(err.message().find("27.1 ms"), std::string::npos) << err.message();
  EXPECT_NE(err.message().find("9.5 ms"), std::string::npos) << err.message();
  EXPECT_EQ(fake.packets(), 0);  // refused before talking to the drive
  c.baud = 2400;
  EXPECT_FALSE(RoboclawElbow(c).configure().ok());
  // 57600: each call fits an attempt, but read()+write() (48 bytes = 8.3 ms) not a 5 ms loop.
  c.baud = 57600;
  err = RoboclawElbow(c).configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("8.3 ms"), std::string::npos) << err.message();
  EXPECT_NE(err.message().find("loop_period_s 5.0 ms"), std::string::npos) << err.message();
  for (int baud : {115200, 230400, 460800}) {
    c.baud = baud;
    RoboclawElbow ok(c);
    EXPECT_TRUE(IsOk(ok.configure())) << baud;
  }
  // The old default budget (20 ms over 3 attempts) cannot leave 10 ms before each retry.
  c.timeout_ms = 20;
  c.max_attempts = 3;
  err = RoboclawElbow(c).configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("timeout_ms 20 cannot hold 3 attempts"), std::string::npos)
      << err.message();
}

TEST(RoboclawTiming, WireBudgetNumbers) {
  RoboclawElbowConfig c;
  c.baud = 230400;
  const auto b = ceac::hw::wire_budget(c);
  EXPECT_EQ(b.read_bytes, 26);
  EXPECT_EQ(b.write_bytes, 22);
  EXPECT_NEAR(b.cycle_ms, 48 * 10.0 / 230.4, 1e-9);
  EXPECT_NEAR(b.attempt_ms, (30 - 11) / 2.0, 1e-9);
  EXPECT_TRUE(IsOk(b.problem));
  c.device = "/dev/ttyACM0";  // USB: no baud-limited line
  c.baud = 9600;
  EXPECT_TRUE(IsOk(ceac::hw::wire_budget(c).problem));
}

// --- position mode: one command 65 per move (issue 21) -------------------------------------

TEST(RoboclawPositionMode, Command65OnlyWhenTheMoveChanges) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  RoboclawElbow elbow(config_for(fake));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(IsOk(elbow.write(+40.0)));
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 1);
  EXPECT_EQ(fake.target(), elbow.deg_to_counts(5.0));
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(elbow.write(-40.0));  // new target
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 2);
  EXPECT_EQ(fake.target(), elbow.deg_to_counts(135.0));
  ASSERT_TRUE(elbow.write(-20.0));  // half the speed: sent
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 3);
  EXPECT_EQ(fake.commanded_qpps(), 400);
  ASSERT_TRUE(elbow.write(-21.0));  // 5 %: within resend_speed_fraction 0.1
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 3);
  ASSERT_TRUE(elbow.write(0.0));  // stop, then the same move again is a new move
  ASSERT_TRUE(elbow.write(-20.0));
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 4);
  elbow.deactivate();  // and after a re-activation
  ASSERT_TRUE(IsOk(elbow.activate()));
  ASSERT_TRUE(elbow.write(-20.0));
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), 5);
}

TEST(RoboclawPositionMode, FailedCommand65IsSentAgain) {
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  RoboclawElbow elbow(config_for(fake, "position", 30));
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  fake.corrupt_next(100);  // every ack lost
  EXPECT_FALSE(elbow.write(+40.0));
  fake.corrupt_next(0);
  const int before = fake.count(rc::kDriveM1SpeedAccelDeccelPosition);
  ASSERT_TRUE(IsOk(elbow.write(+40.0)));
  EXPECT_EQ(fake.count(rc::kDriveM1SpeedAccelDeccelPosition), before + 1);
}

// --- defaults: the ISIR Hosmer E-TWO set-up (isir/SAM OsmerElbow) -------------------------

TEST(RoboclawDefaults, MatchTheIsirHosmerSetUp) {
  const RoboclawElbowConfig c;
  EXPECT_EQ(c.address, 0x80);
  EXPECT_EQ(c.baud, 230400);
  EXPECT_DOUBLE_EQ(c.counts_per_deg, 23422.0);
  EXPECT_DOUBLE_EQ(c.max_qpps, 1295000.0);
  EXPECT_EQ(c.encoder_sign, -1);
  EXPECT_EQ(c.offset_counts, 0);
  EXPECT_DOUBLE_EQ(c.limits.min_flexion_deg, 0.0);
  EXPECT_DOUBLE_EQ(c.limits.max_flexion_deg, 100.0);
  // The QPPS ceiling allows the interface's 50 deg/s (1295000 / 23422 = 55.3 deg/s); the old
  // 2000 counts/s would have been 0.085 deg/s.
  EXPECT_GT(c.max_qpps / c.counts_per_deg, c.limits.max_velocity_deg_s);
  EXPECT_TRUE(IsOk(ceac::hw::wire_budget(c).problem));
  RoboclawElbow elbow(c);
  // SAM's homing: the count is set to 2 x 23422 at its +2 deg end stop, 2 deg beyond straight.
  EXPECT_NEAR(elbow.counts_to_deg(46844), -2.0, 1e-9);
  EXPECT_EQ(elbow.deg_to_counts(100.0), -2342200);  // SAM's -100 deg
}

TEST(RoboclawDefaults, ShippedControllerConfigHasTheHosmerSection) {
  const YAML::Node root = YAML::LoadFile(ceac::test::source("deploy/controller.yaml"));
  ASSERT_TRUE(root["elbow"]["roboclaw"]);
  const auto c = ceac::hw::roboclaw_config_from(
      ceac::util::ConfigReader(root["elbow"]["roboclaw"], "deploy/controller.yaml"));
  const RoboclawElbowConfig d;
  EXPECT_EQ(c.baud, d.baud);
  EXPECT_EQ(c.address, d.address);
  EXPECT_DOUBLE_EQ(c.counts_per_deg, d.counts_per_deg);
  EXPECT_DOUBLE_EQ(c.max_qpps, d.max_qpps);
  EXPECT_EQ(c.encoder_sign, d.encoder_sign);
  EXPECT_DOUBLE_EQ(c.limits.min_flexion_deg, 0.0);
  EXPECT_DOUBLE_EQ(c.limits.max_flexion_deg, 100.0);
  EXPECT_TRUE(IsOk(ceac::hw::wire_budget(c).problem));
}

// --- the bench calibration (`ceac elbow calibrate`) against the fake's arm ------------------

namespace {
// An E-TWO-like arm for the fake: 23422 counts/deg, counts falling with flexion, the extension
// stop at flexion -2 deg and the flexion stop at 145 deg, powered up somewhere in between.
constexpr double kCpd = 23422.0;
FakeRoboclaw::Arm etwo_arm() {
  FakeRoboclaw::Arm arm;
  arm.stop_high_counts = 500000;                         // extension stop (forward)
  arm.stop_low_counts = 500000 - kCpd * (145.0 - -2.0);  // flexion stop
  arm.duty_full_qpps = 4e7;                              // 11.8 % duty: ~4.7 M counts/s
  return arm;
}
ceac::hw::roboclaw::StallDetection quick_stall() {
  ceac::hw::roboclaw::StallDetection s;
  s.sample_s = 0.01;
  s.settle_s = 0.15;
  s.window_s = 0.1;
  s.max_s = 10.0;
  return s;
}
}  // namespace

TEST(RoboclawCalibration, StopsCountsPerDegreeSignRomAndConfig) {
  namespace cal = ceac::hw::roboclaw;
  FakeRoboclaw fake;
  fake.set_arm(etwo_arm());
  rc::SerialPort port;
  port.open(fake.slave_path(), 230400);
  rc::Client client(port, 0x80, 3, 230400);
  RoboclawElbowConfig base;
  base.device = fake.slave_path();
  cal::BenchOptions options;
  options.stall = quick_stall();
  options.max_flexion_deg = 100.0;  // SAM's ROM
  std::vector<std::string> said;
  int asked = 0;
  cal::Operator op{[&](const std::string& s) { said.push_back(s); },
                   [&] {
                     ++asked;
                     return true;
                   },
                   [&] {
                     ++asked;
                     return 145.0;
                   }};
  const auto r = cal::calibrate_on_bench(client, base, options, op);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(r->stops.extension_counts, 500000);
  EXPECT_EQ(r->stops.flexion_counts, static_cast<int32_t>(500000 - kCpd * 147.0));
  EXPECT_NEAR(r->calibration.counts_per_deg, kCpd, 0.01);
  EXPECT_EQ(r->calibration.encoder_sign, -1);
  EXPECT_EQ(r->calibration.offset_counts, 0);
  EXPECT_DOUBLE_EQ(r->calibration.min_flexion_deg, 0.0);    // -2 + 2 deg margin
  EXPECT_DOUBLE_EQ(r->calibration.max_flexion_deg, 100.0);  // 145 - 2, capped at 100
  EXPECT_EQ(fake.commanded_qpps(), 0);                      // motor left stopped
  EXPECT_EQ(fake.encoder(), static_cast<int32_t>(std::lround(-kCpd * 145.0)));  // count set
  // The written file is a valid configuration of the arm: the backend reads 145 deg here.
  ceac::test::TempDir tmp;
  ceac::test::write_file(tmp.file("elbow.yaml"), r->yaml);
  const YAML::Node root = YAML::LoadFile(tmp.file("elbow.yaml"));
  EXPECT_EQ(root["elbow"]["backend"].as<std::string>(), "roboclaw");
  auto c = ceac::hw::roboclaw_config_from(
      ceac::util::ConfigReader(root["elbow"]["roboclaw"], tmp.file("elbow.yaml")));
  EXPECT_NEAR(c.counts_per_deg, kCpd, 0.01);
  EXPECT_EQ(c.encoder_sign, -1);
  EXPECT_DOUBLE_EQ(c.home_stop_flexion_deg, -2.0);
  EXPECT_GT(c.home_duty_percent, 0.0);
  port.close();
  c.timeout_ms = 200;
  RoboclawElbow elbow(c);
  ASSERT_TRUE(IsOk(elbow.configure()));
  ElbowReading reading;
  ASSERT_TRUE(IsOk(elbow.read(reading)));
  EXPECT_NEAR(reading.flexion_deg, 145.0, 0.01);

  // A power cycle loses the count; homing restores it: the extension stop reads -2 deg.
  elbow.deactivate();
  fake.power_cycle();
  rc::SerialPort port2;
  port2.open(fake.slave_path(), 230400);
  rc::Client client2(port2, 0x80, 3, 230400);
  const auto homed = cal::home(client2, c, quick_stall(), nullptr);
  ASSERT_TRUE(homed.ok()) << homed.status().message();
  EXPECT_EQ(*homed, static_cast<int32_t>(std::lround(2.0 * kCpd)));
  ASSERT_TRUE(IsOk(elbow.read(reading)));
  EXPECT_NEAR(reading.flexion_deg, -2.0, 0.01);
}

TEST(RoboclawCalibration, SwappedDirectionsAndBadInput) {
  namespace cal = ceac::hw::roboclaw;
  FakeRoboclaw fake;
  auto arm = etwo_arm();
  fake.set_arm(arm);
  rc::SerialPort port;
  port.open(fake.slave_path(), 230400);
  rc::Client client(port, 0x80, 3, 230400);
  cal::BenchOptions options;
  options.stall = quick_stall();
  // This arm's forward FLEXES (the operator says the second stop is not the flexed one).
  cal::Operator op{nullptr, [] { return false; }, [] { return 145.0; }};
  const auto r = cal::calibrate_on_bench(client, RoboclawElbowConfig{}, options, op);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->calibration.encoder_sign, 1);
  EXPECT_NEAR(r->calibration.counts_per_deg, kCpd, 0.01);
  EXPECT_LT(r->config.home_duty_percent, 0.0);  // homing goes the other way
  EXPECT_DOUBLE_EQ(r->calibration.max_flexion_deg, 143.0);
  // An arm that does not move: refused, naming the encoder.
  cal::EndStops still{1000, 1010, -2.0, 145.0};
  const auto bad = cal::solve_calibration(still, 2.0, NAN);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("encoder"), std::string::npos);
  cal::EndStops close{1000, -500000, -2.0, 5.0};
  EXPECT_FALSE(cal::solve_calibration(close, 2.0, NAN).ok());
}

TEST(RoboclawCalibration, NoEndStopWithinTheTimeLimit) {
  namespace cal = ceac::hw::roboclaw;
  FakeRoboclaw fake;  // no stops
  fake.set_arm({-1e12, 1e12, 1e5});
  rc::SerialPort port;
  port.open(fake.slave_path(), 230400);
  rc::Client client(port, 0x80, 3, 230400);
  auto stall = quick_stall();
  stall.max_s = 0.4;
  const auto r = cal::drive_to_stop(client, cal::duty_from_percent(10.0), stall, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no end stop within"), std::string::npos);
  EXPECT_EQ(fake.commanded_qpps(), 0);  // stopped on the error too
}

TEST(RoboclawTiming, FailedCallSaysWhyEachAttemptFailed) {
  // Two attempts in 5 ms: the first gets no reply (its last byte is lost), the second has no
  // time to wait out the 11 ms of silence. The Status carries both reasons.
  FakeRoboclaw fake;
  rc::SerialPort port;
  port.open(fake.slave_path(), 115200);
  rc::Client client(port, 0x80, 2);
  fake.lose_last_byte_of_next(1);
  const auto failed = client.read_encoder_m1(ceac::util::monotonic_ns() + 5'000'000);
  ASSERT_FALSE(IsOk(failed));
  const std::string& why = failed.status().message();
  EXPECT_EQ(why.find("no reply to command 16"), 0u) << why;
  EXPECT_NE(why.find("; no time left to wait out the drive's packet timeout"), std::string::npos)
      << why;
  EXPECT_EQ(client.stats().timeouts, 1u);
  EXPECT_EQ(client.stats().retries, 1u);
}

TEST(RoboclawTiming, RequestAfterAFailedOneWaitsForThePacketTimeoutToo) {
  // One attempt only: the request whose last byte was lost fails; the NEXT request (here at
  // once) must not be glued onto the partial packet the drive still holds.
  FakeRoboclaw fake;
  fake.set_encoder(1800);
  rc::SerialPort port;
  port.open(fake.slave_path(), 115200);
  rc::Client client(port, 0x80, 1);
  fake.lose_last_byte_of_next(1);
  EXPECT_FALSE(IsOk(client.read_encoder_m1(ceac::util::monotonic_ns() + 5'000'000)));
  const auto encoder = client.read_encoder_m1(ceac::util::monotonic_ns() + 60'000'000);
  ASSERT_TRUE(IsOk(encoder));
  EXPECT_EQ(encoder->count, 1800);
  EXPECT_EQ(fake.unknown_packets(), 0);
  EXPECT_EQ(fake.discarded_partial_packets(), 1);
  // Without the time to wait it out, the call says so instead of sending (unless the machine
  // was so slow that the 11 ms have passed anyway: then it is sent, and not glued).
  fake.lose_last_byte_of_next(1);
  EXPECT_FALSE(IsOk(client.read_encoder_m1(ceac::util::monotonic_ns() + 5'000'000)));
  if (const auto again = client.read_encoder_m1(ceac::util::monotonic_ns() + 5'000'000); !again) {
    EXPECT_NE(again.status().message().find("packet timeout"), std::string::npos)
        << again.status().message();
  }
  EXPECT_EQ(fake.unknown_packets(), 0);
}
