#pragma once
// A fake RoboClaw on a pseudo-terminal, for tests: the backend opens slave_path() as if it were
// the UART. A thread on the master side parses the real packets (checking their CRC16), answers
// reads, acks writes and simulates motor 1: the encoder integrates the commanded speed, and a
// position move (command 65) stops at its target.
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "roboclaw/crc16.hpp"
#include "roboclaw/roboclaw_client.hpp"

namespace ceac::test {

class FakeRoboclaw {
 public:
  explicit FakeRoboclaw(uint8_t address = 0x80) : address_(address) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0)
      throw std::runtime_error("cannot create a pseudo-terminal");
    slave_path_ = ptsname(master_);
    // Hold the slave open (raw) so the master never sees EIO between client opens, and so no
    // line discipline (echo, CR/LF mapping) touches the binary packets.
    slave_hold_ = open(slave_path_.c_str(), O_RDWR | O_NOCTTY);
    termios tio{};
    tcgetattr(slave_hold_, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave_hold_, TCSANOW, &tio);
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
    last_ = std::chrono::steady_clock::now();
    thread_ = std::thread([this] { run(); });
  }
  ~FakeRoboclaw() {
    stop_ = true;
    thread_.join();
    close(slave_hold_);
    close(master_);
  }

  const std::string& slave_path() const { return slave_path_; }

  // --- fault injection -----------------------------------------------------------------
  /// Corrupts the CRC of the next `n` replies (reads) / drops the next `n` acks (writes).
  void corrupt_next(int n) { corrupt_ = n; }
  /// Stops answering anything (packets are still consumed).
  void set_silent(bool silent) { silent_ = silent; }
  void set_status(uint32_t bits) { status_ = bits; }

  // --- observation ---------------------------------------------------------------------
  int32_t encoder() {
    std::lock_guard<std::mutex> lock(m_);
    advance();
    return static_cast<int32_t>(std::lround(position_));
  }
  void set_encoder(int32_t counts) {
    std::lock_guard<std::mutex> lock(m_);
    advance();
    position_ = counts;
  }
  int32_t commanded_qpps() {
    std::lock_guard<std::mutex> lock(m_);
    return speed_;
  }
  bool position_move() {
    std::lock_guard<std::mutex> lock(m_);
    return has_target_;
  }
  int32_t target() {
    std::lock_guard<std::mutex> lock(m_);
    return target_;
  }
  int serial_timeout_tenths() const { return serial_timeout_; }
  int bad_crc_packets() const { return bad_crc_; }
  int packets() const { return packets_; }
  std::vector<uint8_t> commands() {
    std::lock_guard<std::mutex> lock(m_);
    return commands_;
  }

 private:
  // Data bytes after [address, command] of each write command this fake understands.
  static int write_length(uint8_t cmd) {
    switch (cmd) {
      case 14:
        return 1;
      case 35:
        return 4;
      case 38:
        return 8;
      case 65:
        return 17;
      default:
        return -1;
    }
  }
  static bool is_read(uint8_t cmd) { return cmd == 16 || cmd == 18 || cmd == 21 || cmd == 90; }

  void advance() {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    if (has_target_) {
      const double step = std::abs(speed_) * dt;
      const double d = target_ - position_;
      if (std::abs(d) <= step) {
        position_ = target_;
        speed_ = 0;
        has_target_ = false;
      } else {
        position_ += d > 0 ? step : -step;
      }
    } else {
      position_ += speed_ * dt;
    }
  }

  void reply(std::vector<uint8_t> bytes, bool with_crc, uint8_t cmd) {
    if (with_crc) {
      const uint8_t head[2] = {address_, cmd};
      uint16_t crc = roboclaw_crc(head, bytes);
      if (corrupt_ > 0) {
        --corrupt_;
        crc ^= 0x0001;
      }
      bytes.push_back(static_cast<uint8_t>(crc >> 8));
      bytes.push_back(static_cast<uint8_t>(crc));
    }
    (void)!::write(master_, bytes.data(), bytes.size());
  }
  static uint16_t roboclaw_crc(const uint8_t head[2], const std::vector<uint8_t>& data) {
    uint16_t crc = hw::roboclaw::crc16(head, 2);
    return hw::roboclaw::crc16_update(crc, data.data(), data.size());
  }

  void handle(const std::vector<uint8_t>& pkt) {
    ++packets_;
    const uint8_t cmd = pkt[1];
    std::lock_guard<std::mutex> lock(m_);
    commands_.push_back(cmd);
    advance();
    if (silent_) return;
    std::vector<uint8_t> out;
    if (is_read(cmd)) {
      switch (cmd) {
        case 16: {
          hw::roboclaw::put_i32(out, static_cast<int32_t>(std::lround(position_)));
          out.push_back(speed_ < 0 ? 0x02 : 0x00);
          break;
        }
        case 18: {
          // Firmware 4.x style: magnitude + direction byte (1 = backwards).
          hw::roboclaw::put_i32(out, std::abs(speed_));
          out.push_back(speed_ < 0 ? 1 : 0);
          break;
        }
        case 21: {
          const std::string v = "Fake RoboClaw 2x7A v4.2.8\n";
          out.assign(v.begin(), v.end());
          out.push_back(0);
          break;
        }
        case 90:
          hw::roboclaw::put_u32(out, status_);
          break;
      }
      reply(out, true, cmd);
      return;
    }
    // A write: check its CRC like the drive does; bad packets are dropped without an ack.
    const size_t n = pkt.size();
    const uint16_t got = static_cast<uint16_t>((pkt[n - 2] << 8) | pkt[n - 1]);
    if (hw::roboclaw::crc16(pkt.data(), n - 2) != got) {
      ++bad_crc_;
      return;
    }
    const uint8_t* d = pkt.data() + 2;
    switch (cmd) {
      case 14:
        serial_timeout_ = d[0];
        break;
      case 35:
        speed_ = static_cast<int32_t>(hw::roboclaw::get_u32(d));
        has_target_ = false;
        break;
      case 38:
        speed_ = static_cast<int32_t>(hw::roboclaw::get_u32(d + 4));
        has_target_ = false;
        break;
      case 65: {
        const auto speed = static_cast<int32_t>(hw::roboclaw::get_u32(d + 4));
        target_ = static_cast<int32_t>(hw::roboclaw::get_u32(d + 12));
        has_target_ = true;
        speed_ = target_ >= position_ ? speed : -speed;
        break;
      }
    }
    if (corrupt_ > 0) {
      --corrupt_;
      return;  // the ack is "lost"
    }
    reply({hw::roboclaw::kAck}, false, cmd);
  }

  void run() {
    std::vector<uint8_t> buf;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, 5) <= 0) continue;
      uint8_t tmp[256];
      const ssize_t r = ::read(master_, tmp, sizeof tmp);
      if (r <= 0) continue;
      buf.insert(buf.end(), tmp, tmp + r);
      // Parse every complete packet; resynchronise on garbage by dropping a byte.
      while (buf.size() >= 2) {
        if (buf[0] != address_) {
          buf.erase(buf.begin());
          continue;
        }
        const uint8_t cmd = buf[1];
        size_t len = 0;
        if (is_read(cmd)) {
          len = 2;
        } else if (write_length(cmd) >= 0) {
          len = 2 + static_cast<size_t>(write_length(cmd)) + 2;
        } else {
          buf.erase(buf.begin());
          continue;
        }
        if (buf.size() < len) break;
        std::vector<uint8_t> pkt(buf.begin(), buf.begin() + static_cast<long>(len));
        buf.erase(buf.begin(), buf.begin() + static_cast<long>(len));
        handle(pkt);
      }
    }
  }

  uint8_t address_;
  int master_ = -1;
  int slave_hold_ = -1;
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> corrupt_{0};
  std::atomic<bool> silent_{false};
  std::atomic<uint32_t> status_{0};
  std::atomic<int> serial_timeout_{-1};
  std::atomic<int> bad_crc_{0};
  std::atomic<int> packets_{0};

  std::mutex m_;
  std::chrono::steady_clock::time_point last_;
  double position_ = 0.0;
  int32_t speed_ = 0;
  bool has_target_ = false;
  int32_t target_ = 0;
  std::vector<uint8_t> commands_;
};

}  // namespace ceac::test
