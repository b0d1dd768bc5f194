#include "roboclaw/roboclaw_client.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <thread>

#include "roboclaw/crc16.hpp"
#include "util/clock.hpp"

namespace ceac::hw::roboclaw {

namespace {
// The least an attempt is planned with: a request and a short reply at 115200 baud plus the
// drive's turnaround.
constexpr int64_t kMinAttemptNs = 2'000'000;
}  // namespace

namespace status {
namespace {
struct BitName {
  uint32_t bit;
  const char* name;
};
// Firmware 4.x (current user manual, "90 - Read Status").
constexpr BitName kV4Names[] = {{0x000001, "E-Stop"},
                                {0x000002, "Temperature Error"},
                                {0x000004, "Temperature 2 Error"},
                                {0x000008, "Main Voltage High Error"},
                                {0x000010, "Logic Voltage High Error"},
                                {0x000020, "Logic Voltage Low Error"},
                                {0x000040, "M1 Driver Fault Error"},
                                {0x000080, "M2 Driver Fault Error"},
                                {0x000100, "M1 Speed Error"},
                                {0x000200, "M2 Speed Error"},
                                {0x000400, "M1 Position Error"},
                                {0x000800, "M2 Position Error"},
                                {0x001000, "M1 Current Error"},
                                {0x002000, "M2 Current Error"},
                                {0x010000, "M1 Over Current Warning"},
                                {0x020000, "M2 Over Current Warning"},
                                {0x040000, "Main Voltage High Warning"},
                                {0x080000, "Main Voltage Low Warning"},
                                {0x100000, "Temperature Warning"},
                                {0x200000, "Temperature 2 Warning"},
                                {0x400000, "S4 Signal Triggered"},
                                {0x800000, "S5 Signal Triggered"},
                                {0x01000000, "Speed Error Limit Warning"},
                                {0x02000000, "Position Error Limit Warning"}};
// The older 16-bit map (firmware before 4.x).
constexpr BitName kLegacyNames[] = {{legacy::kM1OverCurrentWarning, "M1 Over Current Warning"},
                                    {legacy::kM2OverCurrentWarning, "M2 Over Current Warning"},
                                    {legacy::kEStop, "E-Stop"},
                                    {legacy::kTemperatureError, "Temperature Error"},
                                    {legacy::kTemperature2Error, "Temperature 2 Error"},
                                    {legacy::kMainBatteryHighError, "Main Battery High Error"},
                                    {legacy::kLogicBatteryHighError, "Logic Battery High Error"},
                                    {legacy::kLogicBatteryLowError, "Logic Battery Low Error"},
                                    {legacy::kM1DriverFault, "M1 Driver Fault"},
                                    {legacy::kM2DriverFault, "M2 Driver Fault"},
                                    {legacy::kMainBatteryHighWarning, "Main Battery High Warning"},
                                    {legacy::kMainBatteryLowWarning, "Main Battery Low Warning"},
                                    {legacy::kTemperatureWarning, "Temperature Warning"},
                                    {legacy::kTemperature2Warning, "Temperature 2 Warning"},
                                    {legacy::kM1Home, "M1 Home"},
                                    {legacy::kM2Home, "M2 Home"}};
}  // namespace

uint32_t error_bits(uint32_t bits, StatusFormat format) {
  return bits & (format == StatusFormat::kV4 ? kErrorMask : legacy::kErrorMask);
}

std::string describe(uint32_t bits, StatusFormat format) {
  std::string out;
  uint32_t named = 0;
  const auto add = [&](const BitName& n) {
    if (!(bits & n.bit)) return;
    out += (out.empty() ? "" : ", ") + std::string(n.name);
    named |= n.bit;
  };
  if (format == StatusFormat::kV4)
    for (const auto& n : kV4Names) add(n);
  else
    for (const auto& n : kLegacyNames) add(n);
  if (const uint32_t rest = bits & ~named) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%0*X", format == StatusFormat::kV4 ? 8 : 4,
                  static_cast<unsigned>(rest));
    out += (out.empty() ? "status bits " : ", status bits ") + std::string(hex);
  }
  return out;
}
}  // namespace status

std::optional<FirmwareVersion> parse_firmware_version(const std::string& text) {
  // The manual's example reply is "RoboClaw 10.2A v4.1.11"; the model name may itself contain
  // digits and dots, so take the last "v<digits>." in the text.
  for (size_t i = text.size(); i-- > 0;) {
    if ((text[i] != 'v' && text[i] != 'V') || i + 1 >= text.size() ||
        !std::isdigit(static_cast<unsigned char>(text[i + 1])))
      continue;
    FirmwareVersion v;
    int* parts[] = {&v.major, &v.minor, &v.patch};
    size_t p = i + 1;
    int k = 0;
    for (; k < 3 && p < text.size() && std::isdigit(static_cast<unsigned char>(text[p])); ++k) {
      int value = 0;
      while (p < text.size() && std::isdigit(static_cast<unsigned char>(text[p])) && value < 10000)
        value = value * 10 + (text[p++] - '0');
      *parts[k] = value;
      if (p < text.size() && text[p] == '.') ++p;
    }
    if (k >= 2) return v;
  }
  return std::nullopt;
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  out.push_back(static_cast<uint8_t>(v >> 24));
  out.push_back(static_cast<uint8_t>(v >> 16));
  out.push_back(static_cast<uint8_t>(v >> 8));
  out.push_back(static_cast<uint8_t>(v));
}

uint32_t get_u32(const uint8_t* p) {
  return (static_cast<uint32_t>(p[0]) << 24) | (static_cast<uint32_t>(p[1]) << 16) |
         (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]);
}

util::Status Client::transact(const std::vector<uint8_t>& request, Reply kind, size_t n,
                              std::vector<uint8_t>& data, int64_t deadline_ns) {
  const uint8_t command = request[1];
  const std::string what = "command " + std::to_string(command);
  std::string why;  // the reason the last attempt failed
  const auto fail = [&why](std::string reason) { why = std::move(reason); };
  for (int attempt = 0; attempt < max_attempts_; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    if (attempt > 0 || resync_) {
      // The drive may hold part of the last failed attempt (of this request or of the previous
      // one): it drops it only after 10 ms of silence (manual, "Packet Timeout"). Bytes sent
      // earlier would be appended to it.
      const int64_t quiet_at = last_activity_ns_ + silence_ns_;
      if (quiet_at >= deadline_ns) {
        fail((attempt > 0 ? why + "; " : std::string("after a failed request: ")) +
             "no time left to wait out the drive's packet timeout (" +
             std::to_string(silence_ns_ / 1'000'000) + " ms of silence)");
        return util::error_status(why);
      }
      const int64_t wait = quiet_at - util::monotonic_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    }
    const int64_t now = util::monotonic_ns();
    if (now >= deadline_ns) break;
    // What is left, less the silences the later retries need, split over the attempts left;
    // attempts that would get less than kMinAttemptNs each are not planned.
    const int64_t left = deadline_ns - now;
    int64_t share = left;
    for (int k = max_attempts_ - attempt; k > 1; --k) {
      const int64_t s = (left - (k - 1) * silence_ns_) / k;
      if (s >= kMinAttemptNs) {
        share = s;
        break;
      }
    }
    const int64_t until = now + share;
    port_.flush_input();
    if (!port_.write_all(request.data(), request.size(), until)) {
      fail("cannot write " + what + " to " + port_.device());
      resync_ = true;
      return util::error_status(why);
    }
    // write() returns when the bytes are queued; the last one is on the line a little later.
    last_activity_ns_ = util::monotonic_ns() + static_cast<int64_t>(request.size()) * byte_ns_;
    const auto received = [&](size_t got) {
      if (got > 0) last_activity_ns_ = std::max(last_activity_ns_, util::monotonic_ns());
    };
    if (kind == Reply::kAck) {
      uint8_t ack = 0;
      const size_t got = port_.read_exact(&ack, 1, until);
      received(got);
      if (got != 1) {
        ++stats_.timeouts;
        fail("no acknowledge to " + what + " from " + port_.device() + " within the deadline");
        resync_ = true;
        continue;
      }
      if (ack != kAck) {
        // Out of sync (a late reply of an earlier request): flushed and retried.
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", ack);
        fail("unexpected byte " + std::string(hex) + " instead of the acknowledge to " + what);
        resync_ = true;
        continue;
      }
      data.clear();
      resync_ = false;
      ++stats_.transactions;
      return util::ok_status();
    }
    uint16_t crc = crc16(request.data(), 2);
    data.clear();
    bool complete = false;
    if (kind == Reply::kFixed) {
      data.assign(n, 0);
      const size_t got = port_.read_exact(data.data(), n, until);
      received(got);
      complete = got == n;
      if (!complete)
        fail((got == 0 ? "no reply"
                       : "short reply (" + std::to_string(got) + " of " + std::to_string(n + 2) +
                             " bytes)") +
             std::string(" to ") + what + " from " + port_.device() + " within the deadline");
    } else {
      // Text up to 48 bytes, terminated by 0 (command 21).
      for (int i = 0; i < 48; ++i) {
        uint8_t b = 0;
        const size_t got = port_.read_exact(&b, 1, until);
        received(got);
        if (got != 1) break;
        data.push_back(b);
        if (b == 0) {
          complete = true;
          break;
        }
      }
      if (!complete)
        fail("no complete firmware version reply from " + port_.device() +
             " within the deadline (is it in packet serial mode, at this baud and address?)");
    }
    uint8_t c[2] = {0, 0};
    if (complete) {
      const size_t got = port_.read_exact(c, 2, until);
      received(got);
      if (got != 2) {
        complete = false;
        fail("short reply (no CRC) to " + what + " from " + port_.device() +
             " within the deadline");
      }
    }
    if (!complete) {
      ++stats_.timeouts;
      resync_ = true;
      continue;
    }
    crc = crc16_update(crc, data.data(), data.size());
    if (static_cast<uint16_t>((c[0] << 8) | c[1]) != crc) {
      ++stats_.crc_errors;
      fail("CRC mismatch in the reply to " + what + " from " + port_.device());
      resync_ = true;
      continue;
    }
    resync_ = false;
    ++stats_.transactions;
    return util::ok_status();
  }
  // The deadline passed before (another) attempt: `why` holds the last attempt's reason, or
  // is empty when the call had no time for its first one.
  return util::error_status(
      why.empty() ? "the deadline passed before " + what + " was sent to " + port_.device() : why);
}

util::Status Client::write_command(uint8_t command, const std::vector<uint8_t>& data,
                                   int64_t deadline_ns) {
  std::vector<uint8_t> packet;
  packet.reserve(data.size() + 4);
  packet.push_back(address_);
  packet.push_back(command);
  for (uint8_t b : data) packet.push_back(b);
  const uint16_t crc = crc16(packet.data(), packet.size());
  packet.push_back(static_cast<uint8_t>(crc >> 8));
  packet.push_back(static_cast<uint8_t>(crc));
  std::vector<uint8_t> none;
  return transact(packet, Reply::kAck, 0, none, deadline_ns);
}

util::Status Client::read_command(uint8_t command, size_t n, std::vector<uint8_t>& data,
                                  int64_t deadline_ns) {
  return transact({address_, command}, Reply::kFixed, n, data, deadline_ns);
}

util::Expected<EncoderM1> Client::read_encoder_m1(int64_t deadline_ns) {
  std::vector<uint8_t> d;
  if (auto s = read_command(kReadEncoderM1, 5, d, deadline_ns); !s.ok()) return s;
  EncoderM1 e;
  e.count = static_cast<int32_t>(get_u32(d.data()));
  e.status = d[4];
  return e;
}

util::Expected<int32_t> Client::read_speed_m1(int64_t deadline_ns) {
  std::vector<uint8_t> d;
  if (auto s = read_command(kReadSpeedM1, 5, d, deadline_ns); !s.ok()) return s;
  const int32_t raw = static_cast<int32_t>(get_u32(d.data()));
  // Older firmware reports the magnitude and the direction in the 5th byte; newer reports a
  // signed value and the same direction byte. Apply the byte only to a positive magnitude.
  return (d[4] == 1 && raw > 0) ? -raw : raw;
}

util::Expected<uint32_t> Client::read_status(StatusFormat format, int64_t deadline_ns) {
  std::vector<uint8_t> d;
  const size_t n = format == StatusFormat::kLegacy ? 2 : 4;
  if (auto s = read_command(kReadStatus, n, d, deadline_ns); !s.ok()) return s;
  return n == 2 ? static_cast<uint32_t>((d[0] << 8) | d[1]) : get_u32(d.data());
}

util::Expected<std::string> Client::read_firmware_version(int64_t deadline_ns) {
  std::vector<uint8_t> d;
  if (auto s = transact({address_, kReadFirmwareVersion}, Reply::kTerminated, 0, d, deadline_ns);
      !s.ok())
    return s;
  std::string text;
  for (uint8_t b : d)
    if (b != 0 && b != '\n') text.push_back(static_cast<char>(b));
  return text;
}

util::Status Client::set_serial_timeout(uint8_t tenths_s, int64_t deadline_ns) {
  return write_command(kSetSerialTimeout, {tenths_s}, deadline_ns);
}

util::Status Client::set_encoder_m1(int32_t count, int64_t deadline_ns) {
  std::vector<uint8_t> d;
  put_i32(d, count);
  return write_command(kSetEncoderM1, d, deadline_ns);
}

util::Status Client::drive_m1_duty(int16_t duty, int64_t deadline_ns) {
  const auto u = static_cast<uint16_t>(duty);
  return write_command(kDriveM1Duty, {static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u)},
                       deadline_ns);
}

util::Status Client::drive_m1_speed(int32_t qpps, int64_t deadline_ns) {
  std::vector<uint8_t> d;
  put_i32(d, qpps);
  return write_command(kDriveM1Speed, d, deadline_ns);
}

util::Status Client::drive_m1_speed_accel(uint32_t accel_qpps2, int32_t qpps, int64_t deadline_ns) {
  std::vector<uint8_t> d;
  put_u32(d, accel_qpps2);
  put_i32(d, qpps);
  return write_command(kDriveM1SpeedAccel, d, deadline_ns);
}

util::Status Client::drive_m1_position(uint32_t accel_qpps2, uint32_t speed_qpps,
                                       uint32_t deccel_qpps2, int32_t position, uint8_t buffer,
                                       int64_t deadline_ns) {
  std::vector<uint8_t> d;
  put_u32(d, accel_qpps2);
  put_u32(d, speed_qpps);
  put_u32(d, deccel_qpps2);
  put_i32(d, position);
  d.push_back(buffer);
  return write_command(kDriveM1SpeedAccelDeccelPosition, d, deadline_ns);
}

}  // namespace ceac::hw::roboclaw
