#pragma once
// The subset of the Basicmicro RoboClaw packet serial protocol the elbow needs, motor 1 only.
//
// Framing (user manual, "Packet Serial"): the host sends [address, command, data..., CRC16]
// for writes and [address, command] for reads. Writes are acknowledged by one 0xFF byte; reads
// answer [data..., CRC16] where the CRC covers address + command + data. Multi-byte values are
// big-endian. A packet with a bad CRC is silently dropped by the drive (no ack), so a missing
// reply and a corrupt reply are both handled by retrying within the caller's deadline.
//
// "Packet timeout" (manual): the drive discards a packet whose bytes are more than 10 ms apart,
// and the host should leave 10 ms of silence before re-sending after a communication error.
// A retry therefore waits until the line has been quiet for resend_silence_ns (default 11 ms:
// the manual's 10 ms plus 1 ms for the drive's timer and the UART FIFO); otherwise its bytes
// land on the drive's half-received packet and both are lost.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "roboclaw/serial_port.hpp"
#include "util/status.hpp"

namespace ceac::hw::roboclaw {

/// Command numbers (user manual, packet serial command list).
enum Command : uint8_t {
  kSetSerialTimeout = 14,                 ///< [value: 1 byte, x100 ms; 0 = off] -> ack
  kReadEncoderM1 = 16,                    ///< -> [count: 4 signed, status: 1]
  kReadSpeedM1 = 18,                      ///< -> [speed qpps: 4, direction: 1 (1 = backwards)]
  kReadFirmwareVersion = 21,              ///< -> [text, '\n', 0]
  kSetEncoderM1 = 22,                     ///< [count: 4 signed] -> ack
  kDriveM1Duty = 32,                      ///< [duty: 2 signed, ±32767 = ±100 %] -> ack
  kDriveM1Speed = 35,                     ///< [speed qpps: 4 signed] -> ack
  kDriveM1SpeedAccel = 38,                ///< [accel: 4, speed: 4 signed] -> ack
  kDriveM1SpeedAccelDeccelPosition = 65,  ///< [accel, speed, deccel, position: 4 each, buffer: 1]
  kReadStatus = 90,  ///< -> [status: 4] (firmware 4.x); [status: 2] older bit map (3.x)
};

/// The drive discards a partial packet after this much silence (manual, "Packet Timeout").
constexpr int64_t kPacketTimeoutNs = 10'000'000;
/// Silence left before a retry: the packet timeout plus 1 ms of margin.
constexpr int64_t kResendSilenceNs = 11'000'000;

/// Which bit map (and width) the command 90 reply has.
enum class StatusFormat {
  kV4,      ///< firmware 4.x: 4 bytes, bits 0..15 errors, 16..31 warnings
  kLegacy,  ///< older firmware: 2 bytes, errors and warnings interleaved (below)
};

/// Status bits of command 90, firmware 4.x (current manual).
namespace status {
constexpr uint32_t kEStop = 0x000001;
constexpr uint32_t kTemperatureError = 0x000002;
constexpr uint32_t kMainVoltageHighError = 0x000008;
constexpr uint32_t kLogicVoltageLowError = 0x000020;
constexpr uint32_t kM1DriverFault = 0x000040;
constexpr uint32_t kM1SpeedError = 0x000100;
constexpr uint32_t kM1PositionError = 0x000400;
constexpr uint32_t kM1CurrentError = 0x001000;
constexpr uint32_t kErrorMask = 0x0000FFFF;
constexpr uint32_t kM1OverCurrentWarning = 0x010000;
constexpr uint32_t kMainVoltageLowWarning = 0x080000;

/// The older 16-bit map (manuals and libraries before firmware 4; e.g. the 2015 user manual,
/// the old `roboclaw.py` ReadError, which reads 2 bytes).
namespace legacy {
constexpr uint32_t kM1OverCurrentWarning = 0x0001;
constexpr uint32_t kM2OverCurrentWarning = 0x0002;
constexpr uint32_t kEStop = 0x0004;
constexpr uint32_t kTemperatureError = 0x0008;
constexpr uint32_t kTemperature2Error = 0x0010;
constexpr uint32_t kMainBatteryHighError = 0x0020;
constexpr uint32_t kLogicBatteryHighError = 0x0040;
constexpr uint32_t kLogicBatteryLowError = 0x0080;
constexpr uint32_t kM1DriverFault = 0x0100;
constexpr uint32_t kM2DriverFault = 0x0200;
constexpr uint32_t kMainBatteryHighWarning = 0x0400;
constexpr uint32_t kMainBatteryLowWarning = 0x0800;
constexpr uint32_t kTemperatureWarning = 0x1000;
constexpr uint32_t kTemperature2Warning = 0x2000;
constexpr uint32_t kM1Home = 0x4000;
constexpr uint32_t kM2Home = 0x8000;
/// The bits that stop the elbow: E-Stop, temperatures, battery errors, driver faults.
constexpr uint32_t kErrorMask = 0x03FC;
}  // namespace legacy

/// The error bits (those that make the elbow a fault) of a status word in `format`.
uint32_t error_bits(uint32_t bits, StatusFormat format);
/// Human-readable names of the set bits ("E-Stop, M1 Driver Fault Error"); bits without a name
/// are listed in hex ("0x00400000").
std::string describe(uint32_t bits, StatusFormat format = StatusFormat::kV4);
}  // namespace status

/// Firmware version from the command 21 text ("USB Roboclaw 2x7a v4.2.8" -> 4, 2, 8).
struct FirmwareVersion {
  int major = 0;
  int minor = 0;
  int patch = 0;
};
std::optional<FirmwareVersion> parse_firmware_version(const std::string& text);

/// Buffer argument of command 65: 1 cancels the running/buffered motion and starts at once.
constexpr uint8_t kExecuteImmediately = 1;
/// The drive's acknowledge byte for a write command.
constexpr uint8_t kAck = 0xFF;

/// Appends big-endian bytes.
void put_u32(std::vector<uint8_t>& out, uint32_t v);
inline void put_i32(std::vector<uint8_t>& out, int32_t v) {
  put_u32(out, static_cast<uint32_t>(v));
}
uint32_t get_u32(const uint8_t* p);

struct ClientStats {
  uint64_t transactions = 0;  ///< requests completed successfully
  uint64_t crc_errors = 0;    ///< replies whose CRC did not match (each retried)
  uint64_t timeouts = 0;      ///< attempts with a missing or short reply
  uint64_t retries = 0;       ///< attempts beyond the first
};

/// Reply of command 16.
struct EncoderM1 {
  int32_t count = 0;
  uint8_t status = 0;  ///< the drive's encoder status byte (underflow, direction, overflow)
};

/// Transactions on an open SerialPort. Every call takes a monotonic deadline that bounds it
/// whole, retries and the silence before them included; none blocks past it.
class Client {
 public:
  /// `baud` is used to estimate when the last byte has left the UART (8N1: 10 bits a byte).
  Client(SerialPort& port, uint8_t address, int max_attempts, int baud = 115200,
         int64_t resend_silence_ns = kResendSilenceNs)
      : port_(port),
        address_(address),
        max_attempts_(max_attempts < 1 ? 1 : max_attempts),
        byte_ns_(10'000'000'000LL / (baud > 0 ? baud : 115200)),
        silence_ns_(resend_silence_ns) {}

  /// A failed call's Status says why, with the reason of each failed attempt that led to it
  /// ("no reply to command 16 ... within the deadline; no time left to wait out ...").
  util::Expected<EncoderM1> read_encoder_m1(int64_t deadline_ns);
  /// Signed speed in encoder counts per second (the direction byte applied).
  util::Expected<int32_t> read_speed_m1(int64_t deadline_ns);
  util::Expected<uint32_t> read_status(StatusFormat format, int64_t deadline_ns);
  util::Expected<std::string> read_firmware_version(int64_t deadline_ns);

  util::Status set_serial_timeout(uint8_t tenths_s, int64_t deadline_ns);
  util::Status set_encoder_m1(int32_t count, int64_t deadline_ns);
  /// Open-loop duty, -32767..32767 (= -100 %..100 %); no encoder or PID needed.
  util::Status drive_m1_duty(int16_t duty, int64_t deadline_ns);
  util::Status drive_m1_speed(int32_t qpps, int64_t deadline_ns);
  util::Status drive_m1_speed_accel(uint32_t accel_qpps2, int32_t qpps, int64_t deadline_ns);
  util::Status drive_m1_position(uint32_t accel_qpps2, uint32_t speed_qpps, uint32_t deccel_qpps2,
                                 int32_t position, uint8_t buffer, int64_t deadline_ns);

  const ClientStats& stats() const { return stats_; }
  int max_attempts() const { return max_attempts_; }

 private:
  enum class Reply { kAck, kFixed, kTerminated };
  /// One request with retries: sends `request` and reads the reply of `kind` (`n` data bytes
  /// for kFixed), checking the ack / CRC. Before a retry the line is left quiet for the
  /// resend silence. `data` receives the reply's data bytes.
  util::Status transact(const std::vector<uint8_t>& request, Reply kind, size_t n,
                        std::vector<uint8_t>& data, int64_t deadline_ns);
  util::Status write_command(uint8_t command, const std::vector<uint8_t>& data,
                             int64_t deadline_ns);
  util::Status read_command(uint8_t command, size_t n, std::vector<uint8_t>& data,
                            int64_t deadline_ns);

  SerialPort& port_;
  uint8_t address_;
  int max_attempts_;
  int64_t byte_ns_;
  int64_t silence_ns_;
  int64_t last_activity_ns_ = 0;  ///< when the line last carried a byte (estimate)
  bool resync_ = false;  ///< the last attempt failed: leave the silence before the next request
  ClientStats stats_;
};

}  // namespace ceac::hw::roboclaw
