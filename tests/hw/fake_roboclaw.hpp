#pragma once
// A fake Basicmicro RoboClaw on a pseudo-terminal, for tests: the backend opens slave_path() as if
// it were the UART. It is written from the RoboClaw user manual ("Packet Serial", "Advanced
// Packet Serial", "Encoders", "Advanced Motor Control") and deliberately NOT from the driver's
// headers: its own CRC16 (table-driven) and its own byte packing, so that a mistake shared with
// the driver cannot pass. What it models, with the manual's words:
//  - framing: [address, command, data..., CRC16 (2 bytes, MSB first)]; reads send
//    [address, command] and receive [data..., CRC16], the CRC covering address, command and
//    data; multi-byte values are MSB first;
//  - "packet acknowledgement": a valid write is answered 0xFF; an invalid packet gets nothing;
//  - "packet timeout": a packet whose bytes are separated by more than 10 ms is discarded;
//  - "14 - set serial timeout" (x100 ms): when no byte arrives for that long both motors stop;
//  - "18 - read encoder speed M1": speed (4 bytes) + direction (0 forward, 1 backward); on
//    firmware 4.x the speed is signed, on the older firmware the magnitude;
//  - "90 - read status": 4 bytes with the 4.x bit map, 2 bytes with the older bit map;
//  - older firmware (3.x) has no command 14/15: such a packet is unknown and gets no ack.
// Motor 1 drives a simulated arm with two hard end stops: the encoder cannot pass them and a
// motor pushing against one stalls (encoder still, speed 0).
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "roboclaw/serial_port.hpp"  // only its test write observer

namespace ceac::test {

/// CRC-16/XMODEM (poly 0x1021, init 0, no reflection, no final XOR), table-driven: a different
/// implementation from the driver's bitwise loop on purpose.
class FakeCrc16 {
 public:
  FakeCrc16() {
    for (unsigned i = 0; i < 256; ++i) {
      unsigned c = i << 8;
      for (int b = 0; b < 8; ++b) c = (c & 0x8000u) ? ((c << 1) ^ 0x1021u) : (c << 1);
      table_[i] = static_cast<uint16_t>(c & 0xFFFFu);
    }
  }
  uint16_t operator()(const std::vector<uint8_t>& bytes) const {
    unsigned crc = 0;
    for (uint8_t b : bytes) crc = ((crc << 8) ^ table_[((crc >> 8) ^ b) & 0xFFu]) & 0xFFFFu;
    return static_cast<uint16_t>(crc);
  }

 private:
  std::array<uint16_t, 256> table_{};
};

class FakeRoboclaw;

/// Which fake listens on which pseudo-terminal: the backend's SerialPort reports each write
/// (time, bytes) here, so that the fake times the bytes as the drive's UART would, not by its
/// own read times, which a loaded machine makes late by milliseconds.
class FakeLineClock {
 public:
  static FakeLineClock& instance() {
    static FakeLineClock c;
    return c;
  }
  void add(const std::string& device, FakeRoboclaw* fake) {
    {
      std::lock_guard<std::mutex> lock(m_);
      fakes_[device] = fake;
    }
    // Installed once, outside m_, and never removed (this singleton outlives every port): the
    // port calls the observer under its own lock and the observer takes m_, so taking the
    // port's lock under m_ here was a lock-order inversion (ThreadSanitizer, make tsan).
    std::call_once(observer_installed_, [this] {
      hw::roboclaw::SerialPort::set_write_observer(
          [this](const std::string& d, int64_t t, const uint8_t*, size_t n) { wrote(d, t, n); });
    });
  }
  void remove(const std::string& device) {
    std::lock_guard<std::mutex> lock(m_);
    fakes_.erase(device);
  }

 private:
  void wrote(const std::string& device, int64_t t_ns, size_t n);
  std::mutex m_;
  std::map<std::string, FakeRoboclaw*> fakes_;
  std::once_flag observer_installed_;
};

class FakeRoboclaw {
 public:
  enum class Firmware { kV4, kLegacy };
  struct Arm {
    double stop_low_counts = -1e12;  ///< hard end stops (encoder counts)
    double stop_high_counts = 1e12;
    double duty_full_qpps = 1e6;  ///< speed at duty 32767 (command 32, open loop)
  };

  explicit FakeRoboclaw(uint8_t address = 0x80, Firmware firmware = Firmware::kV4)
      : address_(address), firmware_(firmware) {
    version_ = firmware == Firmware::kV4 ? "USB Roboclaw 2x7a v4.2.8\n" : "RoboClaw 2x5A v3.1.6\n";
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0)
      throw std::runtime_error("cannot create a pseudo-terminal");
    char name[128] = {};
    if (ptsname_r(master_, name, sizeof name) != 0)
      throw std::runtime_error("cannot name the pseudo-terminal");
    slave_path_ = name;
    // Hold the slave open (raw) so the master never sees EIO between client opens, and so no
    // line discipline (echo, CR/LF mapping) touches the binary packets.
    slave_hold_ = open(slave_path_.c_str(), O_RDWR | O_NOCTTY);
    termios tio{};
    tcgetattr(slave_hold_, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave_hold_, TCSANOW, &tio);
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
    last_ = last_rx_ = Clock::now();
    FakeLineClock::instance().add(slave_path_, this);
    thread_ = std::thread([this] { run(); });
  }
  ~FakeRoboclaw() {
    FakeLineClock::instance().remove(slave_path_);
    stop_ = true;
    thread_.join();
    close(slave_hold_);
    close(master_);
  }

  const std::string& slave_path() const { return slave_path_; }
  /// From FakeLineClock: `n` bytes were written to this fake's line at monotonic `t_ns`.
  void wrote(int64_t t_ns, size_t n) {
    std::lock_guard<std::mutex> lock(line_m_);
    sent_.push_back({Clock::time_point(std::chrono::nanoseconds(t_ns)), n});
  }
  const FakeCrc16& crc() const { return crc_; }

  // --- set-up and fault injection ------------------------------------------------------
  void set_arm(const Arm& arm) {
    std::lock_guard<std::mutex> lock(m_);
    arm_ = arm;
  }
  void set_version(const std::string& text_with_newline) {
    std::lock_guard<std::mutex> lock(m_);
    version_ = text_with_newline;
  }
  /// A drive power cycle: the count restarts at 0 where the arm is (the stops stay where they
  /// are on the arm), the motor is stopped and the serial timeout is off.
  void power_cycle() {
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    recount(0);
    mode_ = Mode::kStopped;
    serial_timeout_ = -1;
  }
  /// Corrupts the CRC of the next `n` replies (reads) / drops the next `n` acks (writes).
  void corrupt_next(int n) { corrupt_ = n; }
  /// The last byte of each of the next `n` packets is lost on the line: the drive holds a
  /// partial packet until 10 ms of silence discard it.
  void lose_last_byte_of_next(int n) { lose_last_byte_ = n; }
  /// Stops answering anything (packets are still consumed).
  void set_silent(bool silent) { silent_ = silent; }
  /// Raw status word, in the firmware's own bit map and width.
  void set_status(uint32_t bits) { status_ = bits; }

  // --- observation ---------------------------------------------------------------------
  int32_t encoder() {
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    return static_cast<int32_t>(std::lround(position_));
  }
  /// Sets the count where the arm is (the end stops stay where they are on the arm).
  void set_encoder(int32_t counts) {
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    recount(counts);
  }
  /// The commanded speed of M1 (counts/s; 0 when stopped).
  int32_t commanded_qpps() {
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    return static_cast<int32_t>(std::lround(command_speed()));
  }
  bool position_move() {
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    return mode_ == Mode::kPosition;
  }
  int32_t target() {
    std::lock_guard<std::mutex> lock(m_);
    return target_;
  }
  int serial_timeout_tenths() const { return serial_timeout_; }
  int serial_timeout_stops() const { return serial_timeout_stops_; }
  int bad_crc_packets() const { return bad_crc_; }
  int discarded_partial_packets() const { return discarded_partial_; }
  int unknown_packets() const { return unknown_; }
  int packets() const { return packets_; }
  /// Commands of every complete, valid packet in order of arrival.
  std::vector<uint8_t> commands() {
    std::lock_guard<std::mutex> lock(m_);
    return commands_;
  }
  int count(uint8_t command) {
    std::lock_guard<std::mutex> lock(m_);
    return static_cast<int>(std::count(commands_.begin(), commands_.end(), command));
  }

 private:
  using Clock = std::chrono::steady_clock;
  enum class Mode { kStopped, kSpeed, kDuty, kPosition };

  // Data bytes after [address, command] of the write commands (manual, command list), without
  // the CRC. Reads carry no data and no CRC.
  int write_length(uint8_t cmd) const {
    switch (cmd) {
      case 0:  // drive forward M1 (0..127)
      case 1:  // drive backwards M1
        return 1;
      case 14:  // set serial timeout (firmware 4.x)
        return firmware_ == Firmware::kV4 ? 1 : -1;
      case 22:  // set encoder 1 count
        return 4;
      case 32:  // drive M1 with signed duty cycle
        return 2;
      case 35:  // drive M1 with signed speed
        return 4;
      case 38:  // drive M1 with signed speed and acceleration
        return 8;
      case 65:  // drive M1 with signed speed, accel, deccel and position + buffer
        return 17;
      default:
        return -1;
    }
  }
  bool is_read(uint8_t cmd) const {
    return cmd == 16 || cmd == 18 || cmd == 21 || cmd == 90 ||
           (cmd == 15 && firmware_ == Firmware::kV4);
  }

  static void be32(std::vector<uint8_t>& out, uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(v >> shift));
  }
  static uint32_t be32(const uint8_t* p) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | p[i];
    return v;
  }
  static int32_t sbe32(const uint8_t* p) {
    const uint32_t u = be32(p);
    return u <= 0x7FFFFFFFu ? static_cast<int32_t>(u)
                            : -static_cast<int32_t>(~u) - 1;  // two's complement, spelled out
  }

  double command_speed() const {
    switch (mode_) {
      case Mode::kSpeed:
        return speed_;
      case Mode::kDuty:
        return duty_ / 32767.0 * arm_.duty_full_qpps;
      case Mode::kPosition:
        return target_ >= position_ ? std::abs(speed_) : -std::abs(speed_);
      default:
        return 0.0;
    }
  }

  // Integrates the arm up to `now`; the serial timeout stops it at its exact moment.
  void advance(Clock::time_point now) {
    if (serial_timeout_ > 0 && mode_ != Mode::kStopped) {
      const auto stop_at = last_rx_ + std::chrono::milliseconds(100 * serial_timeout_);
      if (stop_at <= now) {
        if (stop_at > last_) integrate(stop_at);
        mode_ = Mode::kStopped;
        ++serial_timeout_stops_;
      }
    }
    integrate(now);
  }
  void integrate(Clock::time_point now) {
    const double dt = std::chrono::duration<double>(now - last_).count();
    last_ = std::max(last_, now);
    if (dt <= 0.0) return;
    const double v = command_speed();
    double next = position_ + v * dt;
    if (mode_ == Mode::kPosition &&
        ((v > 0 && next >= target_) || (v < 0 && next <= target_) || v == 0.0)) {
      next = target_;
      mode_ = Mode::kStopped;  // the move ends at its target and holds there
    }
    next = std::clamp(next, arm_.stop_low_counts, arm_.stop_high_counts);
    measured_speed_ = (next - position_) / dt;
    position_ = next;
  }

  // A new count for where the arm is: the stops, fixed on the arm, get new counts too.
  void recount(double counts) {
    arm_.stop_low_counts += counts - position_;
    arm_.stop_high_counts += counts - position_;
    position_ = counts;
  }

  void send(const std::vector<uint8_t>& bytes) {
    (void)!::write(master_, bytes.data(), bytes.size());
  }
  void reply_with_crc(uint8_t cmd, std::vector<uint8_t> data) {
    std::vector<uint8_t> covered{address_, cmd};
    covered.insert(covered.end(), data.begin(), data.end());
    uint16_t c = crc_(covered);
    if (corrupt_ > 0) {
      --corrupt_;
      c ^= 0x0100;
    }
    data.push_back(static_cast<uint8_t>(c >> 8));
    data.push_back(static_cast<uint8_t>(c & 0xFF));
    send(data);
  }

  void handle(const std::vector<uint8_t>& pkt) {
    const uint8_t cmd = pkt[1];
    std::lock_guard<std::mutex> lock(m_);
    advance(Clock::now());
    if (!is_read(cmd)) {
      // A write: the CRC over everything before it, like the drive checks it.
      const std::vector<uint8_t> body(pkt.begin(), pkt.end() - 2);
      const uint16_t got = static_cast<uint16_t>((pkt[pkt.size() - 2] << 8) | pkt.back());
      if (crc_(body) != got) {
        ++bad_crc_;
        return;
      }
    }
    ++packets_;
    commands_.push_back(cmd);
    if (silent_) return;
    std::vector<uint8_t> out;
    const uint8_t* d = pkt.data() + 2;
    switch (cmd) {
      case 15:
        reply_with_crc(cmd, {static_cast<uint8_t>(std::max(0, serial_timeout_.load()))});
        return;
      case 16: {
        const auto count = static_cast<int64_t>(std::llround(position_));
        be32(out, static_cast<uint32_t>(static_cast<int32_t>(count)));
        out.push_back(measured_speed_ < 0 ? 0x02 : 0x00);  // bit 1: direction backwards
        reply_with_crc(cmd, out);
        return;
      }
      case 18: {
        const auto qpps = static_cast<int32_t>(std::lround(measured_speed_));
        const uint8_t backwards = qpps < 0 ? 1 : 0;
        if (firmware_ == Firmware::kV4)
          be32(out, static_cast<uint32_t>(qpps));  // signed
        else
          be32(out, static_cast<uint32_t>(qpps < 0 ? -qpps : qpps));  // magnitude
        out.push_back(backwards);
        reply_with_crc(cmd, out);
        return;
      }
      case 21:
        out.assign(version_.begin(), version_.end());
        out.push_back(0);
        reply_with_crc(cmd, out);
        return;
      case 90:
        if (firmware_ == Firmware::kV4) {
          be32(out, status_);
        } else {
          out.push_back(static_cast<uint8_t>((status_ >> 8) & 0xFF));
          out.push_back(static_cast<uint8_t>(status_ & 0xFF));
        }
        reply_with_crc(cmd, out);
        return;
      case 0:
      case 1:
        mode_ = Mode::kDuty;
        duty_ = (cmd == 0 ? 1 : -1) * std::min<int>(d[0], 127) * 32767.0 / 127.0;
        break;
      case 14:
        serial_timeout_ = d[0];
        break;
      case 22:
        recount(sbe32(d));
        break;
      case 32: {
        const auto raw = static_cast<uint16_t>((d[0] << 8) | d[1]);
        duty_ = raw <= 0x7FFF ? raw : static_cast<int>(raw) - 0x10000;
        mode_ = Mode::kDuty;
        break;
      }
      case 35:
        speed_ = sbe32(d);
        mode_ = speed_ == 0 ? Mode::kStopped : Mode::kSpeed;
        break;
      case 38:
        speed_ = sbe32(d + 4);
        mode_ = speed_ == 0 ? Mode::kStopped : Mode::kSpeed;
        break;
      case 65:
        speed_ = be32(d + 4);
        target_ = sbe32(d + 12);
        mode_ = Mode::kPosition;
        break;
    }
    if (corrupt_ > 0) {
      --corrupt_;
      return;  // the ack is "lost"
    }
    send({0xFF});
  }

  Clock::time_point sent_time(Clock::time_point fallback) {
    std::lock_guard<std::mutex> lock(line_m_);
    if (sent_.empty()) return fallback;
    const auto t = sent_.front().first;
    if (--sent_.front().second == 0) sent_.pop_front();
    return t;
  }

  // Expected size of the packet in `buf` (starting at an address byte), or 0 if unknown.
  size_t expected_size(const std::vector<uint8_t>& buf) const {
    if (buf.size() < 2) return 0;
    if (is_read(buf[1])) return 2;
    const int n = write_length(buf[1]);
    return n < 0 ? 0 : 2 + static_cast<size_t>(n) + 2;
  }

  void run() {
    std::vector<uint8_t> partial;
    Clock::time_point last_byte = Clock::now();
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      const int ready = poll(&p, 1, 1);
      const auto now = Clock::now();
      // The packet timeout: more than 10 ms of silence inside a packet discards it.
      int waiting = 0;  // bytes not read yet are judged by their own send time, below
      if (ready <= 0) ioctl(master_, FIONREAD, &waiting);
      if (!partial.empty() && ready <= 0 && waiting == 0 &&
          now - last_byte > std::chrono::milliseconds(10)) {
        ++discarded_partial_;
        if (expected_size(partial) == 0 && partial.size() >= 2) ++unknown_;
        partial.clear();
      }
      if (ready <= 0) continue;
      uint8_t tmp[256];
      const ssize_t r = ::read(master_, tmp, sizeof tmp);
      if (r <= 0) continue;
      {
        std::lock_guard<std::mutex> lock(m_);
        advance(now);
        last_rx_ = now;  // any byte feeds the serial timeout
      }
      for (ssize_t i = 0; i < r; ++i) {
        // When this byte was sent (the writer's time, if it reported it), else now. A gap of
        // more than 10 ms before it ends the packet held so far.
        const auto at = sent_time(now);
        if (!partial.empty() && at - last_byte > std::chrono::milliseconds(10)) {
          ++discarded_partial_;
          if (expected_size(partial) == 0 && partial.size() >= 2) ++unknown_;
          partial.clear();
        }
        last_byte = at;
        partial.push_back(tmp[i]);
        const size_t want = expected_size(partial);
        if (want == 0 || partial.size() < want) continue;
        // Complete. A lost last byte leaves the packet one short, waiting for more bytes.
        if (lose_last_byte_ > 0) {
          --lose_last_byte_;
          partial.pop_back();
          continue;
        }
        if (partial[0] == address_) handle(partial);  // another address: not for this drive
        partial.clear();
      }
    }
  }

  uint8_t address_;
  Firmware firmware_;
  FakeCrc16 crc_;
  int master_ = -1;
  int slave_hold_ = -1;
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> corrupt_{0};
  std::atomic<int> lose_last_byte_{0};
  std::atomic<bool> silent_{false};
  std::atomic<uint32_t> status_{0};
  std::atomic<int> serial_timeout_{-1};
  std::atomic<int> serial_timeout_stops_{0};
  std::atomic<int> bad_crc_{0};
  std::atomic<int> discarded_partial_{0};
  std::atomic<int> unknown_{0};
  std::atomic<int> packets_{0};

  std::mutex line_m_;
  std::deque<std::pair<Clock::time_point, size_t>> sent_;  // (write time, bytes left of it)
  std::mutex m_;
  std::string version_;
  Arm arm_;
  Clock::time_point last_;
  Clock::time_point last_rx_;
  double position_ = 0.0;
  double measured_speed_ = 0.0;
  Mode mode_ = Mode::kStopped;
  double speed_ = 0.0;
  double duty_ = 0.0;
  int32_t target_ = 0;
  std::vector<uint8_t> commands_;
};

inline void FakeLineClock::wrote(const std::string& device, int64_t t_ns, size_t n) {
  std::lock_guard<std::mutex> lock(m_);
  const auto it = fakes_.find(device);
  if (it != fakes_.end()) it->second->wrote(t_ns, n);
}

}  // namespace ceac::test
