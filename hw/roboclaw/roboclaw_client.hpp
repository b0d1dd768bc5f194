#pragma once
// The subset of the Basicmicro RoboClaw packet serial protocol the elbow needs, motor 1 only.
//
// Framing (user manual, "Packet Serial"): the host sends [address, command, data..., CRC16]
// for writes and [address, command] for reads. Writes are acknowledged by one 0xFF byte; reads
// answer [data..., CRC16] where the CRC covers address + command + data. Multi-byte values are
// big-endian. A packet with a bad CRC is silently dropped by the drive (no ack), so a missing
// reply and a corrupt reply are both handled by retrying within the caller's deadline.
#include <cstdint>
#include <string>
#include <vector>

#include "roboclaw/serial_port.hpp"

namespace ceac::hw::roboclaw {

/// Command numbers (user manual, packet serial command list).
enum Command : uint8_t {
  kSetSerialTimeout = 14,                 ///< [value: 1 byte, x100 ms; 0 = off] -> ack
  kReadEncoderM1 = 16,                    ///< -> [count: 4 signed, status: 1]
  kReadSpeedM1 = 18,                      ///< -> [speed qpps: 4, direction: 1 (1 = backwards)]
  kReadFirmwareVersion = 21,              ///< -> [text, '\n', 0]
  kDriveM1Speed = 35,                     ///< [speed qpps: 4 signed] -> ack
  kDriveM1SpeedAccel = 38,                ///< [accel: 4, speed: 4 signed] -> ack
  kDriveM1SpeedAccelDeccelPosition = 65,  ///< [accel, speed, deccel, position: 4 each, buffer: 1]
  kReadStatus = 90,                       ///< -> [status: 4] (firmware 4.x; 2 bytes on older ones)
};

/// Status bits of command 90 (firmware 4.x). Bits 0..15 are errors, 16..31 warnings.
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
/// Human-readable names of the set bits ("E-Stop, M1 Driver Fault").
std::string describe(uint32_t bits);
}  // namespace status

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

/// Transactions on an open SerialPort. Every call takes a monotonic deadline that bounds it
/// whole, retries included; none blocks past it.
class Client {
 public:
  Client(SerialPort& port, uint8_t address, int max_attempts)
      : port_(port), address_(address), max_attempts_(max_attempts < 1 ? 1 : max_attempts) {}

  bool read_encoder_m1(int32_t& count, uint8_t& status, int64_t deadline_ns);
  /// Signed speed in encoder counts per second (the direction byte applied).
  bool read_speed_m1(int32_t& qpps, int64_t deadline_ns);
  bool read_status(uint32_t& bits, int status_bytes, int64_t deadline_ns);
  bool read_firmware_version(std::string& text, int64_t deadline_ns);

  bool set_serial_timeout(uint8_t tenths_s, int64_t deadline_ns);
  bool drive_m1_speed(int32_t qpps, int64_t deadline_ns);
  bool drive_m1_speed_accel(uint32_t accel_qpps2, int32_t qpps, int64_t deadline_ns);
  bool drive_m1_position(uint32_t accel_qpps2, uint32_t speed_qpps, uint32_t deccel_qpps2,
                         int32_t position, uint8_t buffer, int64_t deadline_ns);

  const ClientStats& stats() const { return stats_; }
  /// Why the last failing call failed ("no reply to command 16 within the deadline", ...).
  const std::string& last_error() const { return last_error_; }

 private:
  /// Sends a write command with its CRC and waits for the 0xFF ack, retrying to the deadline.
  bool write_command(uint8_t command, const std::vector<uint8_t>& data, int64_t deadline_ns);
  /// Sends a read command and reads `n` data bytes + CRC, checking the CRC, with retries.
  bool read_command(uint8_t command, size_t n, std::vector<uint8_t>& data, int64_t deadline_ns);
  void fail(std::string why) { last_error_ = std::move(why); }

  SerialPort& port_;
  uint8_t address_;
  int max_attempts_;
  ClientStats stats_;
  std::string last_error_;
};

}  // namespace ceac::hw::roboclaw
