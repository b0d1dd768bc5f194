#pragma once
// A raw 8N1 POSIX serial port (termios) with deadline-bounded reads, for the RoboClaw UART.
// Works on a real tty (/dev/serial0, /dev/ttyAMA0, /dev/ttyACM0) and on a pseudo-terminal slave
// (tests), where the baud rate is accepted and ignored.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

namespace ceac::hw::roboclaw {

class SerialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens and configures `device` (raw, 8N1, no flow control). Throws SerialError naming the
  /// device and the reason (missing, permission, not a tty, unsupported baud).
  void open(const std::string& device, int baud);
  void close();
  bool is_open() const { return fd_ >= 0; }
  const std::string& device() const { return device_; }

  /// Discards bytes received but not read (stale or partial replies before a new request).
  void flush_input();
  /// Writes all bytes, waiting at most until `deadline_ns` (monotonic). false on error/timeout.
  bool write_all(const uint8_t* data, size_t n, int64_t deadline_ns);
  /// Reads exactly `n` bytes unless `deadline_ns` (monotonic) passes first. Returns bytes read.
  size_t read_exact(uint8_t* data, size_t n, int64_t deadline_ns);

  /// The termios speed constant for a baud rate, or throws SerialError for an unsupported one.
  static unsigned baud_constant(int baud);

  /// Test instrumentation: called by every write_all(), just before the bytes go to the kernel,
  /// with the device, the monotonic time and the bytes. A fake drive on a
  /// pseudo-terminal uses it to time the bytes as the wire would, since its own read times
  /// are late by however long a loaded machine takes to schedule it. Empty by default.
  using WriteObserver =
      std::function<void(const std::string& device, int64_t t_ns, const uint8_t*, size_t)>;
  static void set_write_observer(WriteObserver observer);

 private:
  int fd_ = -1;
  std::string device_;
};

}  // namespace ceac::hw::roboclaw
